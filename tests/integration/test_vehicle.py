"""The two-track vehicle simulated with IDAS: four quarter cars, mirror symmetry,
the side-slope creep law, the filtered load transfer and the command line."""

from __future__ import annotations

import csv
import dataclasses
import json

import numpy as np
import pytest

from tmeasy_sym.cli.main import main
from tmeasy_sym.params.tires import load_tire
from tmeasy_sym.params.vehicles import load_vehicle
from tmeasy_sym.sim.vehicle_maneuvers import (
    hill_torques,
    maneuver,
    maneuver_inputs,
    run_maneuver,
)
from tmeasy_sym.sim.vehicle_simulation import simulate_vehicle


@pytest.fixture(scope="module")
def hmmwv_pair():
    return load_tire("hmmwv"), load_vehicle("hmmwv")


def test_straight_symmetric_stop_without_load_transfer_is_four_quarter_cars():
    """The paper's Fig. 5 program with four paper quarter cars (h = 0, a = b): the vehicle's
    X(t) is the quarter car's x(t) within 1e-5 m over the 100 s (IDAS reltol 1e-8 on
    ~33 m), and the paper's position at 10 s (32.615 m) within 2 mm."""
    vehicle = load_vehicle("paper")
    tire = load_tire(vehicle.tire)
    result, summary = run_maneuver("hill", tire=tire, vehicle=vehicle)
    assert summary["quarter_car_max_position_error_m"] < 1e-5
    assert summary["quarter_car_max_velocity_error_m_s"] < 1e-5
    assert summary["quarter_car_max_force_error_N"] < 0.05
    assert summary["position_m_at_10s"] == pytest.approx(32.615, abs=2e-3)
    assert np.abs(result.outputs["Y [m]"]).max() < 1e-9  # it stays on its line


def test_mu_split_left_right_swapped_gives_mirrored_trajectories(hmmwv_pair):
    tire, vehicle = hmmwv_pair
    runs = []
    for left, right in ((0.8, 0.2), (0.2, 0.8)):
        sc = maneuver("mu-split-abs", tire=tire, vehicle=vehicle, v0=12.0, mu_left=left,
                      mu_right=right)  # fmt: skip
        runs.append(simulate_vehicle(sc, tire=tire, vehicle=vehicle))
    a, b = runs
    n = min(a.t.size, b.t.size)
    assert abs(a.t.size - b.t.size) <= 1
    for name, sign in (("X [m]", 1), ("Y [m]", -1), ("psi [rad]", -1), ("vy [m/s]", -1)):
        scale = np.abs(a.outputs[name][:n]).max()
        assert scale > 0
        np.testing.assert_allclose(b.outputs[name][:n], sign * a.outputs[name][:n],
                                   atol=1e-5 * scale)  # fmt: skip
    np.testing.assert_allclose(b.outputs["TB_fr [N m]"][:n], a.outputs["TB_fl [N m]"][:n],
                               atol=1e-3 * vehicle.TBmax)  # fmt: skip
    assert np.abs(a.outputs["psi [rad]"]).max() > 1e-3  # mu-split does yaw the vehicle


def test_side_slope_creep_follows_the_closed_form_and_scales_with_vN(hmmwv_pair):
    """Creep of the parked HMMWV on 15 deg: the simulation against the steady
    stand-still equations (eqs. 20, 21 at Omega = 0, vehicle_summary's closed
    form) within 0.5 %, and twice vN gives twice the creep within 1 %."""
    tire, vehicle = hmmwv_pair
    creep = {}
    for vN in (tire.vN, 2 * tire.vN):
        t = dataclasses.replace(tire, vN=vN)
        _, summary = run_maneuver("side-slope", tire=t, vehicle=vehicle, duration=30.0)
        assert summary["relative_error_closed_form"] == pytest.approx(0.0, abs=5e-3)
        creep[vN] = summary["lateral_creep_velocity_mm_s"]
    assert creep[tire.vN] > 0  # downhill
    assert creep[2 * tire.vN] / creep[tire.vN] == pytest.approx(2.0, rel=1e-2)


def test_filtered_load_transfer_agrees_with_the_dae(hmmwv_pair):
    """tau_load = 10 ms lags the load transfer: the stop differs by less than 0.1 m."""
    tire, vehicle = hmmwv_pair
    distances = []
    for filtered in (0.0, 1.0):
        _, s = run_maneuver("mu-split-abs", tire=tire, vehicle=vehicle, v0=15.0,
                            load_transfer_filtered=filtered)  # fmt: skip
        distances.append(s["stopping_distance_m"])
    assert distances[0] == pytest.approx(distances[1], abs=0.1)


def test_braking_in_a_curve_stops_near_the_arc(hmmwv_pair):
    """The curve: the driver holds the 100 m arc within 1 m; the stop from 15 m/s on
    mu = 1 takes at least the friction-limited distance v0^2/(2*g) and less than twice it."""
    tire, vehicle = hmmwv_pair
    _, s = run_maneuver("curve", tire=tire, vehicle=vehicle)
    assert s["stopped"] and s["max_lateral_offset_m"] < 1.0
    bound = 15.0**2 / (2 * 9.81)
    assert bound < s["stopping_distance_m"] < 2 * bound


def test_cli_vehicle_json_plot_csv_and_errors(capsys, tmp_path):
    plot, table = tmp_path / "v.png", tmp_path / "v.csv"
    argv = ["vehicle", "--maneuver", "mu-split-abs", "--set", "v0=8", "--set", "mu_left=0.7",
            "--plot", str(plot), "--csv", str(table), "--json"]  # fmt: skip
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1
    summary = json.loads(out)
    assert summary["version"] and summary["stopped"] and summary["tire"] == "hmmwv"
    inputs = summary["inputs"]  # the friction values and the speed it ran with
    assert (inputs["mu_left"], inputs["mu_right"], inputs["v0_m_s"]) == (0.7, 0.2, 8.0)
    mu = load_tire("hmmwv").mu
    assert inputs["road_mu_left"] == pytest.approx(0.7 * mu) and inputs["tire_mu"] == mu
    (phase,) = inputs["phases"]
    assert phase["abs"] and phase["driver"] and phase["until_stop"]
    assert inputs["control"]["s_target_fl"] < inputs["control"]["s_target_fr"] < 0
    assert plot.stat().st_size > 0
    with table.open() as handle:
        header = next(csv.reader(handle))
    assert header[0] == "t [s]" and "Fz_fl [N]" in header
    assert main(["vehicle", "--maneuver", "curve", "--set", "nonsense=1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "nonsense" in err
    assert main(["vehicle", "--maneuver", "hill", "--vehicle", "nowhere"]) == 2
    assert main(["vehicle", "--maneuver", "side-slope", "--set", "beta_deg=75"]) == 2


def test_every_maneuver_names_the_inputs_that_define_it(hmmwv_pair):
    tire, vehicle = hmmwv_pair
    hill = maneuver_inputs(maneuver("hill", tire=tire, vehicle=vehicle, alpha_deg=10.0), tire)
    assert hill["alpha_deg"] == 10.0 and hill["v0_m_s"] == 0.0
    assert [p["label"] for p in hill["phases"]] == ["roll back", "drive", "brake and hold",
                                                    "release"]  # fmt: skip
    TD, TBmax = hill_torques(tire, vehicle, 10.0)
    assert hill["phases"][1]["TD_Nm"] == [TD, TD] and hill["phases"][2]["TBmax_Nm"][0] == TBmax
    side = maneuver_inputs(maneuver("side-slope", tire=tire, vehicle=vehicle), tire)
    assert side["beta_deg"] == 15.0 and side["phases"][0]["TBmax_Nm"] == [vehicle.TBmax] * 2
    options = {"v0": 12.0, "radius": 80.0, "mu_right": 0.5}
    curve = maneuver_inputs(maneuver("curve", tire=tire, vehicle=vehicle, **options), tire)
    assert (curve["v0_m_s"], curve["radius_m"], curve["path"]) == (12.0, 80.0, "circle")
    assert curve["yaw_rate0_deg_s"] == pytest.approx(np.degrees(12.0 / 80.0))
    assert curve["mu_right"] == 0.5 and curve["road_mu_right"] == pytest.approx(0.5 * tire.mu)
    assert curve["phases"][0]["speed_m_s"] == 12.0 and curve["phases"][0]["driver"]
    assert curve["phases"][1]["abs"] and curve["control"]["k_v"] > 0
    json.dumps(curve, allow_nan=False)


def test_an_idas_failure_raises_or_is_reported(hmmwv_pair):
    from tmeasy_sym.errors import SimulationError
    from tmeasy_sym.sim.scenario import IntegratorOptions

    tire, vehicle = hmmwv_pair
    sc = maneuver("mu-split-abs", tire=tire, vehicle=vehicle, v0=10.0)
    starved = IntegratorOptions(max_num_steps=3)
    with pytest.raises(SimulationError, match="IDAS failed in 'brake'"):
        simulate_vehicle(sc, tire=tire, vehicle=vehicle, options=starved)
    result = simulate_vehicle(sc, tire=tire, vehicle=vehicle, options=starved, throw=False)
    assert not result.success and result.status == "failed" and result.t.size == 1


def test_cli_exits_3_when_idas_fails(monkeypatch, capsys):
    """A failed integration is a solver failure (exit 3, one line), not a user error."""
    from tmeasy_sym.cli import vehicle as cli_vehicle
    from tmeasy_sym.errors import SimulationError

    def failing(*args, **kwargs):
        raise SimulationError("IDAS failed in 'brake' at t = 0 s: IDA_ERR_FAIL")

    monkeypatch.setattr(cli_vehicle, "run_maneuver", failing)
    assert main(["vehicle", "--maneuver", "mu-split-abs"]) == 3
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "solver failed" in err
