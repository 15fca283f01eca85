"""Closed-loop braking (ocp.control, ``tmeasy abs``) on the paper tire: the NMPC against the
open-loop optimum and the slip controller, the hold at the end, the command line.

At a coarser setting than the defaults (N = 5 over 0.04 s, from 15 m/s): a smaller kernel
compiles in seconds; the defaults' table is in the NMPC's docs (issue 27)."""

from __future__ import annotations

import json
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

import tmeasy_sym as tm
import tmeasy_sym.cli.main as cli
from ocp.control import NmpcOptions, run_abs
from ocp.control.formulation import Model, kernel_layout
from ocp.control.loop import scenario_values
from ocp.control.options import EstimatorOptions
from ocp.problems.braking.baselines import slip_controller
from ocp.problems.braking.problem import BrakingProblem
from ocp.problems.braking.road import mu_jump
from ocp.problems.braking.robust import solve_braking
from tmeasy_sym.errors import SimulationError
from tmeasy_sym.params.sets import paper_quarter_car
from tmeasy_sym.params.tires import load_tire

COARSE = NmpcOptions(nodes=5, horizon_s=0.04)
V0 = 15.0


def _compare(problem, tire, car):
    run = run_abs(problem, tire=tire, car=car, options=COARSE)
    best = solve_braking(problem, tire=tire, car=car).stopping_distance_m
    slip = slip_controller(problem, tire=tire, car=car).stopping_distance_m
    return run, best, slip


def test_uniform_road_within_2_percent_of_the_optimum_and_held():
    tire, car = replace(load_tire("paper"), mu=0.5), paper_quarter_car()
    run, best, slip = _compare(BrakingProblem(v0=V0, slope_deg=0.0, TBmax=2000.0), tire, car)
    assert run.stopping_distance_m <= 1.02 * best
    assert run.stopping_distance_m <= slip
    assert run.held and run.hold_drift_m < 0.05
    assert run.outputs["mu estimate [-]"][-1] == pytest.approx(0.5, abs=0.02)


def test_friction_jump_learned_and_beats_the_slip_controller():
    tire, car = load_tire("paper"), paper_quarter_car()
    problem = BrakingProblem(
        v0=V0, slope_deg=0.0, TBmax=2000.0, friction=mu_jump("5:1.0,0.5", tire)
    )
    run, best, slip = _compare(problem, tire, car)
    assert run.stopping_distance_m <= 1.03 * best
    assert run.stopping_distance_m <= slip
    assert run.outputs["mu estimate [-]"][-1] == pytest.approx(0.5, abs=0.02)
    assert run.wheel_lock_time_s < 0.1


def test_no_sample_to_sample_cycle_after_a_friction_drop():
    """After the drop 1.0 -> 0.3 the brake holds the slip at its bound, smoothly: without
    the trust term (NmpcOptions.weight_trust) the capacity cycled by about 400 N m from
    one sample to the next here, and the mean slip lay short of the bound."""
    tire, car = load_tire("paper"), paper_quarter_car()
    problem = BrakingProblem(
        v0=V0, slope_deg=0.0, TBmax=2000.0, friction=mu_jump("5:1.0,0.3", tire)
    )
    run, best, slip = _compare(problem, tire, car)
    assert run.stopping_distance_m <= 1.02 * best
    assert run.stopping_distance_m <= slip
    out = run.outputs
    after = (out["x [m]"] > 7.0) & (out["v [m/s]"] > 3.0)
    assert np.count_nonzero(after) > 500
    assert np.mean(np.abs(np.diff(out["capacity [N m]"][after]))) < 5.0
    layout = kernel_layout(tire)
    par = ca.SX.sym("par", layout.size)
    peak = ca.Function("peak", [par], [Model(tire, par).peak(0.3)[0]])
    sM = float(peak(layout.pack(scenario=scenario_values(problem, tire, car, 0.0), tire=tire,
                                car=car)))  # fmt: skip
    bound = -(1 - COARSE.slip_margin) * sM  # the normalized slip bound on mu = 0.3
    assert np.mean(out["sxN [-]"][after]) == pytest.approx(bound, rel=0.01)


def test_noisy_measurements_on_the_hmmwv_tire_do_not_lock_the_wheel():
    """Noise of 2 % of each state's scale, the hmmwv tire (which keeps 59 % of its force
    when locked) on mu = 0.3: within 5 % of the optimum and the wheel not locked for long.
    With the estimator of before (mu_walk = 2, no jump test, no force floor) the estimate
    followed the noise, and the stop was 1.117 times the optimum, the wheel locked for
    2.1 s."""
    tire, car = replace(load_tire("hmmwv"), mu=0.3), paper_quarter_car()
    problem = BrakingProblem(v0=V0, slope_deg=0.0, TBmax=2000.0)
    run = run_abs(problem, tire=tire, car=car, options=COARSE, noise=0.02)
    best = solve_braking(problem, tire=tire, car=car).stopping_distance_m
    assert run.stopping_distance_m <= 1.05 * best
    assert run.wheel_lock_time_s < 0.3 and run.held


def test_a_rise_of_the_road_under_noise_is_followed():
    """The road rises 0.3 -> 1.0 at 5 m, noise 0.02: each sample's innovation is about one
    standard deviation off, which the single-sample test does not see; the drift test
    (``EstimatorOptions.jump_window``) does, and the stop is within 3 % of the optimum.
    Without it the estimate stayed near 0.3 for most of the stop (1.335 times the optimum
    here; 1.09 to 1.61 over the seeds 0 to 5 on both tires)."""
    tire, car = load_tire("paper"), paper_quarter_car()
    problem = BrakingProblem(
        v0=V0, slope_deg=0.0, TBmax=2000.0, friction=mu_jump("5:0.3,1.0", tire)
    )
    best = solve_braking(problem, tire=tire, car=car).stopping_distance_m
    ratio = {}
    for window in (EstimatorOptions().jump_window, 0):
        est = EstimatorOptions(jump_window=window)
        run = run_abs(problem, tire=tire, car=car, options=COARSE, estimator=est, noise=0.02)
        ratio[window] = run.stopping_distance_m / best
    assert ratio[25] <= 1.03
    assert ratio[0] > 1.1


@pytest.fixture
def tmeasy():
    """``main``, which finds ``abs`` through its entry point (pyproject.toml)."""
    return cli.main


KEYS = {
    *("success", "status", "stopping_distance_m", "open_loop_optimum_m", "slip_controller_m"),
    *("ratio_to_optimum", "median_step_us", "max_step_us", "sample_time_s", "horizon_s"),
    *("nodes", "mu_estimate_final", "wheel_lock_time_s", "version"),
}


def test_command_json_on_a_slope_holds(tmeasy, capsys, tmp_path):
    plot = tmp_path / "abs.png"
    argv = ["abs", "--v0", "10", "--slope-deg", "10", "--nodes", "5", "--horizon-s", "0.04",
            "--json", "--plot", str(plot)]  # fmt: skip
    assert tmeasy(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) >= KEYS and out["success"] and out["held"]
    # the keys every --json has (tests/integration/test_cli_json.py leaves them to this test)
    assert out["version"] == tm.__version__ and 0 < out["wall_time_s"] < 600
    assert out["ratio_to_optimum"] <= 1.03 and out["nodes"] == 5
    assert out["sample_time_s"] == 0.002 and plot.stat().st_size > 10_000


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--noise", "0.5"], "--noise = 0.5: must be in [0, 0.2]"),
        (["--sample-ms", "0"], "--sample-ms"),
        (["--mu-jump", "x"], "mu_jump"),
        (["--plot", "abs.nope"], "--plot"),
    ],
)
def test_user_errors_exit_2_with_one_line(tmeasy, capsys, argv, message):
    assert tmeasy(["abs", "--v0", "10", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err and "Traceback" not in err


def test_a_car_that_does_not_stop_exits_3(tmeasy, capsys, monkeypatch):
    import ocp.control.cli as abs_cli

    def no_stop(*args, **kwargs):
        raise SimulationError("nmpc: the car did not stop within 9 s")

    monkeypatch.setattr(abs_cli, "run_abs", no_stop)
    assert tmeasy(["abs", "--v0", "5"]) == 3
    assert "did not stop" in capsys.readouterr().err
