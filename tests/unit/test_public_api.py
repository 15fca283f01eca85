"""The public face: ``import tmeasy_sym as tm``, ``python -m tmeasy_sym``, load_car."""

from __future__ import annotations

import subprocess
import sys
from importlib.metadata import version
from pathlib import Path

import numpy as np
import pytest

import tmeasy_sym as tm
from tmeasy_sym.model.vertical_car import VerticalCarParameters


@pytest.mark.parametrize("name", tm.__all__)
def test_every_public_name_resolves(name):
    assert getattr(tm, name) is not None
    assert name in dir(tm)


def test_unknown_attribute_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no_such_thing"):
        _ = tm.no_such_thing


def test_version_is_the_installed_distributions():
    assert tm.__version__ == version("tmeasy-sym")


def test_python_dash_m_runs_the_cli():
    done = subprocess.run(
        [sys.executable, "-m", "tmeasy_sym", "--help"], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    assert "hill" in done.stdout and "forces" in done.stdout


def test_load_car_by_name():
    car = tm.load_car("paper")
    assert isinstance(car, tm.QuarterCarParameters)
    # The paper's car (Rill & Hirschberg 2009, section 4): 400 kg, 1.2 kg m^2, 0.3 m.
    assert (car.m, car.Theta, car.r) == (400.0, 1.2, 0.3)
    assert car == tm.paper_quarter_car()
    assert isinstance(tm.load_car("paper-vertical"), VerticalCarParameters)


def test_load_car_unknown_name_lists_the_known_ones():
    with pytest.raises(tm.ParameterError, match="known: paper, paper-vertical"):
        tm.load_car("hmmwv")


def test_guess_tire_is_the_engineers_guess():
    from tmeasy_sym.params.guess import guess_tire

    assert tm.guess_tire is guess_tire
    tire = tm.guess_tire("205/55 R16 91V")
    assert isinstance(tire, tm.TireParameters) and tire.name == "205/55 R16 91V"
    assert tire.FzN == 615 * 9.81 / 2  # half the load of load index 91


def test_parameter_names_give_the_order_of_the_tire_vector():
    tire = tm.load_tire("paper")
    names = tm.parameter_names(tire)
    np.testing.assert_array_equal(tm.tire_vector(tire), [getattr(tire, n) for n in names])
    F = tm.steady_force_function(tire)
    assert F.size1_in(3) == len(names)


def test_parameter_names_give_the_order_of_the_car_vector():
    car = tm.paper_quarter_car()
    names = tm.parameter_names(car)
    assert names == tm.parameter_names(type(car)) == ("m", "Theta", "r", "g", "dN")
    np.testing.assert_array_equal(tm.car_vector(car), [getattr(car, n) for n in names])
    assert tm.quarter_car_function(tm.paper_tire()).size1_in(5) == len(names)
    with pytest.raises(tm.ParameterError, match="parameters = 'str'"):
        tm.parameter_names("paper")


def test_parameter_names_give_the_order_of_the_vehicle_vector():
    """A two-track vehicle's names are those of p_vehicle (not its name, source, tire)."""
    vehicle = tm.load_vehicle("hmmwv")
    names = tm.parameter_names(vehicle)
    assert names == tm.parameter_names(type(vehicle))
    assert not {"name", "source", "tire"} & set(names)
    np.testing.assert_array_equal(tm.vehicle_vector(vehicle), [getattr(vehicle, n) for n in names])
    f = tm.two_track_function(tm.load_tire("hmmwv"), brake="torque")
    assert f.numel_in("p_vehicle") == len(names)


def test_the_readme_workflow_through_the_face_only():
    tire, car = tm.paper_tire(), tm.paper_quarter_car()
    F = tm.quarter_car_function(tire)
    assert F.name_in() == ["state", "TD", "TBmax", "alpha", "p_tire", "p_car"]
    tm.check_holdable(tire, car, alpha_deg=15.0, TBmax=2000.0)
    assert isinstance(tm.ParameterLayout.group("g", ("a",)), tm.ParameterLayout)


def test_the_readme_python_example_runs():
    pytest.importorskip("pandas")
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    code = readme.split("```python\n", 1)[1].split("```", 1)[0]
    assert "import tmeasy_sym as tm" in code
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)
    # The example's creep figure: about 0.58 mm/s, as its comment says.
    summary = namespace["tm"].hill_summary(namespace["result"], namespace["car"])
    assert summary["creep_velocity_mm_s"] == pytest.approx(0.58, abs=0.01)
    assert namespace["record"]["version"] == tm.__version__
    # the vehicle's side-slope creep: about 1.70 mm/s, as the closed form (docs/model/vehicle.md)
    creep = namespace["summary"]["lateral_creep_velocity_mm_s"]
    closed = namespace["summary"]["closed_form_creep_velocity_mm_s"]
    assert creep == pytest.approx(closed, rel=1e-3)
    assert creep == pytest.approx(1.70, abs=0.01)
