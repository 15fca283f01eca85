"""TwoTrackParameters: validation, the HMMWV values against Chrono's files, TOML, --set."""

from __future__ import annotations

import dataclasses
import math

import pytest

from tmeasy_sym.errors import ParameterError, ParameterFileError
from tmeasy_sym.params.io_vehicle import read_vehicle_toml, write_vehicle_toml
from tmeasy_sym.params.overrides import apply_overrides
from tmeasy_sym.params.sets import paper_quarter_car
from tmeasy_sym.params.tires import load_tire
from tmeasy_sym.params.vehicles import (
    TwoTrackParameters,
    four_quarter_cars,
    load_vehicle,
    vehicle_layout,
    vehicle_vector,
)


def test_hmmwv_values_follow_from_chronos_files():
    """Recomputed from the numbers of Chrono's HMMWV files (sets/hmmwv_vehicle.toml cites
    them): chassis 2086.52 kg at x = 0.056, z = 0.523; per corner spindle, upright,
    arms, rim 18.8 kg and tire 37.6 kg; axles at +-1.688965 m; wheel centres z = -0.026."""
    v = load_vehicle("hmmwv")
    front = 14.705 + 19.45 + 5.813 + 23.965 + 18.8 + 37.6
    rear = 15.91 + 27.27 + 5.45 + 16.36 + 18.8 + 37.6
    m = 2086.52 + 2 * front + 2 * rear
    x_cg = (2086.52 * 0.056 + 2 * (front - rear) * 1.688965) / m
    z_cg = (2086.52 * 0.523 - 2 * (front + rear) * 0.026) / m
    rS = 0.4699 - m * 9.81 / 4 / 411121.0
    assert v.m == pytest.approx(m, rel=1e-9)
    assert v.a == pytest.approx(1.688965 - x_cg, abs=1e-6)
    assert v.b == pytest.approx(1.688965 + x_cg, abs=1e-6)
    assert v.wheelbase == pytest.approx(3.378, abs=1e-3)  # "Wheelbase" of the vehicle file
    assert v.rS == pytest.approx(rS, abs=1e-6)
    assert v.rD == pytest.approx(0.375 * 0.4699 + 0.625 * rS, abs=1e-6)
    assert v.h == pytest.approx(z_cg + 0.026 + rS, abs=1e-6)
    assert v.Theta == pytest.approx(6.69 + 0.6243 + 0.07352, rel=1e-9)
    assert v.delta_max == pytest.approx(math.radians(30.23), abs=1e-6)
    assert v.TBmax == 4000.0 and v.tire == "hmmwv"
    load_tire(v.tire)  # the tire set it names exists


def test_four_quarter_cars_carry_the_quarter_car_load():
    car = paper_quarter_car()
    v = four_quarter_cars(car)
    loads = v.static_loads(math.radians(15))
    for Fz in loads:
        assert Fz == pytest.approx(car.m * car.g * math.cos(math.radians(15)), rel=1e-12)
    assert v.rD == v.rS == car.r and v.h == 0.0


@pytest.mark.parametrize(
    "field, value",
    [("m", -1.0), ("h", -0.1), ("roll_front", 1.2), ("rD", 0.0), ("delta_max", 2.0),
     ("TBmax", float("nan"))],
)  # fmt: skip
def test_bad_values_are_refused_by_name(field, value):
    with pytest.raises(ParameterError, match=field):
        dataclasses.replace(load_vehicle("hmmwv"), **{field: value})


def test_toml_round_trip(tmp_path):
    v = dataclasses.replace(load_vehicle("hmmwv"), h=0.123456789012345, name="changed")
    path = tmp_path / "v.toml"
    write_vehicle_toml(v, path, comment="a test")
    assert read_vehicle_toml(path) == v
    assert load_vehicle(str(path)) == v


def test_toml_errors_name_the_key(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('format = "tmeasy-sym vehicle"\nversion = 1\n[vehicle]\nmass = 3.0\n')
    with pytest.raises(ParameterFileError, match="mass"):
        read_vehicle_toml(path)
    path.write_text('format = "tmeasy-sym vehicle"\nversion = 1\n[vehicle]\nm = "heavy"\n')
    with pytest.raises(ParameterFileError, match="expected a number"):
        read_vehicle_toml(path)
    with pytest.raises(ParameterError, match="built-in vehicle"):
        load_vehicle("no-such-vehicle")


def test_layout_holds_the_numeric_fields():
    v = load_vehicle("hmmwv")
    layout = vehicle_layout()
    assert "name" not in layout.names and "tire" not in layout.names
    assert vehicle_vector(v)[layout.index("Iz")] == v.Iz
    assert layout.names == TwoTrackParameters.model_names()


def test_set_routes_to_tire_vehicle_and_maneuver(hmmwv):
    tire, vehicle, options = apply_overrides(
        {"cx": "2e5", "h": "0.5", "v0": "12"},
        tire=hmmwv,
        car=load_vehicle("hmmwv"),
        scenario_names=("v0",),
    )
    assert tire.cx == 2e5 and vehicle.h == 0.5 and options == {"v0": 12.0}
    with pytest.raises(ParameterError, match="known"):
        apply_overrides({"bogus": "1"}, tire=hmmwv, car=vehicle)
