"""The standing start on the core: targets against the point-mass bound, the replay, the driver."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import tmeasy_sym as tm
from ocp.core import CoreSolver, Transcription
from ocp.core.limits import TIME_BUDGET
from ocp.drive import BASELINE, drive
from ocp.problems.launch import (
    ImpossibleLaunchError,
    LaunchProblem,
    launch_bound,
    launch_ocp,
    solve_launch,
)
from ocp.problems.launch.cli import human_summary
from ocp.problems.launch.formulation import guess, roll_back, transcription
from ocp.verify import replay
from tests.unit.test_ocp_core import double_integrator, linear_guess
from tmeasy_sym.errors import ParameterError

CAR = tm.paper_quarter_car()


@pytest.fixture(scope="module")
def paper_flat():
    return solve_launch(LaunchProblem(time=2.0, TDmax=1500.0), tire=tm.load_tire("paper"), car=CAR)


def test_bound_is_the_grip_or_the_torque_point_mass():
    tire = tm.load_tire("paper")
    b = launch_bound(LaunchProblem(time=2.0), tire, CAR)
    assert b.limit == "grip" and b.acceleration == pytest.approx(3200.0 / 400.0)
    assert b.distance_m == pytest.approx(16.0)
    weak = launch_bound(LaunchProblem(distance=10.0, TDmax=500.0, slope_deg=5.0), tire, CAR)
    a = (500.0 / 0.3 - 400 * 9.81 * math.sin(math.radians(5))) / (400 + 1.2 / 0.09)
    assert weak.limit == "torque" and weak.acceleration == pytest.approx(a)
    assert weak.time_s == pytest.approx(math.sqrt(2 * 10.0 / a))
    # FxM is load dependent (hmmwv): the grip at m*g*cos(alpha), with mu/mu0
    hmmwv = tm.load_tire("hmmwv")
    slick = dataclasses.replace(hmmwv, mu=0.4)
    ratio = launch_bound(LaunchProblem(time=2.0, slope_deg=-10), slick, CAR).a_grip
    full = launch_bound(LaunchProblem(time=2.0, slope_deg=-10), hmmwv, CAR).a_grip
    g_sin = 9.81 * math.sin(math.radians(-10))
    assert ratio + g_sin == pytest.approx(0.5 * (full + g_sin))


def test_paper_flat_two_seconds_near_the_bound_in_few_iterations(paper_flat):
    """The issue's case: 15.38 m in 1395 iterations before; 0.9868 of the bound here.

    The tire's force build-up from rest costs the 1.3 % (ocp.problems.launch).
    """
    r = paper_flat
    assert r.success and r.drive.answer == "nlp"
    assert r.distance_m / r.bound.distance_m > 0.985
    assert r.drive.solution.iterations <= 60
    assert r.replay_error < 1e-3 and r.replay_tracking is None  # the open loop confirms it
    assert r.distance_m > max(r.baselines.values())
    # the wheel spins up first, then holds the peak slip
    sxN, t = r.trajectory["sxN"], r.t
    assert sxN[(t > 0.01) & (t < 0.04)].min() > 0.5
    assert np.allclose(sxN[t > 1.0], 0.1, atol=2e-3)


@pytest.mark.parametrize(
    ("tire", "slope", "ratio"),
    [("paper", 10.0, 0.98), ("paper", -10.0, 0.985), ("hmmwv", 0.0, 0.935)],
)
def test_other_tires_and_slopes(tire, slope, ratio):
    """Measured ratios (paper +10: 0.9846, -10: 0.9884; hmmwv flat: 0.9418)."""
    r = solve_launch(LaunchProblem(time=2.0, slope_deg=slope), tire=tm.load_tire(tire), car=CAR)
    assert r.success and r.drive.solution.iterations <= 80
    assert r.distance_m / r.bound.distance_m > ratio


def test_the_last_mesh_tries_the_other_starts_after_an_unconfirmed_answer():
    """hmmwv, 3000 N m: the grip start's answers at N = 40 and 80 replay 25-33 % off (the
    spin-up on another branch); the rolling start at N = 80 is confirmed (17.760 m)."""
    r = solve_launch(LaunchProblem(time=2.0, TDmax=3000.0), tire=tm.load_tire("hmmwv"), car=CAR)
    assert r.success and r.replay_error < 1e-3
    last = [a for a in r.drive.attempts if a.nodes == 80]
    assert len(last) >= 2 and not last[0].adequate and last[-1].adequate
    assert r.distance_m / r.bound.distance_m > 0.94


def test_a_wheel_held_at_its_peak_is_replayed_following_its_planned_speed():
    """hmmwv, +10 deg, 5000 N m: the answer holds sxN at sxM/hx, where a driven wheel under
    a constant torque is not stable (beyond the peak it runs away); the open loop leaves
    the plan on every mesh (N = 80: 8.9 %) while the defects stay below 1e-3.  On the last
    mesh the replay that follows the plan's wheel speed (gain Theta*20 1/s) confirms it,
    TD moved from the plan by about 1 N m, and the mesh's other starts (none of which the
    open loop confirms) are tried before it is the answer."""
    problem = LaunchProblem(time=2.0, TDmax=5000.0, slope_deg=10.0)
    tire = tm.load_tire("hmmwv")
    r = solve_launch(problem, tire=tire, car=CAR)
    assert r.success and r.replay_error < 1e-3
    tracked = [a for a in r.drive.attempts if a.tracked]
    assert len(tracked) == 1 and tracked[0].nodes == 80 and tracked[0].adequate
    assert r.distance_m == tracked[0].value
    assert not any(a.adequate for a in r.drive.attempts if not a.tracked)
    assert r.replay_tracking["gain"] == pytest.approx(CAR.Theta * 20.0)
    assert 0.0 < r.replay_tracking["max_correction"] < 5.0
    core, _ = launch_ocp(problem, tire, CAR)
    open_loop = replay(core, r.drive.solution)
    assert abs(open_loop.end[0] - r.distance_m) > 0.01 * r.distance_m
    assert open_loop.defect < 1e-3
    summary = r.summary()
    assert summary["replay_tracking"] == r.replay_tracking
    assert "follows the plan's wheel speed" in human_summary(summary, problem)


@pytest.mark.parametrize("goal", [{"time": 2.0}, {"distance": 16.0}])
def test_a_slow_torque_ramp_uphill_lets_the_wheel_roll_back(goal):
    """Paper tire, +10 deg, 5000 N m/s: from the released brake the patch spins the free
    wheel backwards until TD reaches the holding torque (about 3.5 rad/s); with the fixed
    roll-back allowance of 0.42 rad/s both goals ended Infeasible_Problem_Detected."""
    problem = LaunchProblem(TDmax=1500.0, rate=5000.0, slope_deg=10.0, **goal)
    r = solve_launch(problem, tire=tm.load_tire("paper"), car=CAR)
    assert r.success and r.replay_error < 1e-3 and r.replay_tracking is None
    assert r.trajectory["Omega"].min() < -0.42  # it did roll back beyond the old allowance
    assert r.trajectory["TD"][0] == 0.0


def test_a_rate_limited_launch_held_at_the_peak_is_replayed_following_its_wheel_speed():
    """hmmwv, +20 deg, 2000 N m/s: three starts at N = 80 agree (6.1414 m) but the open
    loop leaves the peak after about 1.2 s (5.6 % short); the tracked replay, its
    correction added to the rate-limited TD, confirms it with TD moved by about 0.2 N m."""
    problem = LaunchProblem(time=2.0, TDmax=1500.0, rate=2000.0, slope_deg=20.0)
    r = solve_launch(problem, tire=tm.load_tire("hmmwv"), car=CAR)
    assert r.success and r.replay_error < 1e-3
    assert 0.0 < r.replay_tracking["max_correction"] < 2.0


def test_the_roll_back_allowance_grows_only_uphill_with_a_rate_limit():
    v_max = 10.0
    base = roll_back(LaunchProblem(time=2.0), CAR, v_max)
    assert base == pytest.approx(0.01 * v_max / CAR.r)
    assert roll_back(LaunchProblem(time=2.0, slope_deg=10.0), CAR, v_max) == base
    assert roll_back(LaunchProblem(time=2.0, slope_deg=-10.0, rate=5000.0), CAR, v_max) == base
    hold = CAR.r * CAR.m * CAR.g * math.sin(math.radians(10.0))
    slow = roll_back(LaunchProblem(time=2.0, slope_deg=10.0, rate=5000.0), CAR, v_max)
    assert slow == pytest.approx(base + hold**2 / (5000.0 * CAR.Theta))
    assert roll_back(LaunchProblem(time=2.0, slope_deg=10.0, rate=20_000.0), CAR, v_max) < slow


def test_minimum_time_to_a_distance():
    r = solve_launch(LaunchProblem(distance=16.0), tire=tm.load_tire("paper"), car=CAR)
    assert r.success and r.bound.time_s == pytest.approx(2.0)
    assert 1.0 < r.time_s / r.bound.time_s < 1.01
    assert r.replay_distance_m == pytest.approx(16.0, rel=1e-3)
    summary = r.summary()
    assert {"time_s", "bound_s"} <= set(summary) and "distance_m" not in summary


def test_rate_limit_ramps_the_torque():
    r = solve_launch(LaunchProblem(time=2.0, rate=20_000.0), tire=tm.load_tire("paper"), car=CAR)
    TD, t = r.trajectory["TD"], r.t
    assert TD[0] == 0.0
    assert np.max(np.abs(np.diff(TD) / np.diff(t))) <= 20_000.0 * (1 + 1e-6)
    assert 0.95 < r.distance_m / r.bound.distance_m < 0.98  # measured 0.9624


def test_replay_is_independent_of_the_nlp(paper_flat):
    core, _ = launch_ocp(paper_flat.problem, tm.load_tire("paper"), CAR)
    sol = paper_flat.drive.solution
    rep = replay(core, sol)
    assert rep.defect < 1e-2 and abs(rep.end[0] - sol.state("x")[-1]) < 1e-3
    worse = dataclasses.replace(sol, rates=sol.rates * 0.9)
    assert replay(core, worse).end[0] < rep.end[0] - 0.1


def test_impossible_slope_is_refused_before_solving():
    slick = dataclasses.replace(tm.load_tire("paper"), mu=0.2, mu0=1.0)
    with pytest.raises(ImpossibleLaunchError, match=r"slope_deg = 30.*cannot start"):
        solve_launch(LaunchProblem(time=2.0, slope_deg=30.0), tire=slick, car=CAR)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({}, "give exactly one"),
        ({"time": 2.0, "distance": 3.0}, "give exactly one"),
        ({"time": 0.0}, "time = 0.0"),
        ({"time": 2.0, "TDmax": -1.0}, "TDmax = -1.0"),
        ({"time": 2.0, "slope_deg": 50.0}, r"slope_deg = 50.0: must lie in \(-45, 45\)"),
        ({"time": 2.0, "rate": 0.0}, "rate = 0.0"),
    ],
)
def test_bad_problems_name_field_value_and_rule(kw, match):
    with pytest.raises(ParameterError, match=match):
        LaunchProblem(**kw)


def test_budget_gives_the_best_adequate_answer_so_far():
    """An unbeatable baseline keeps the driver searching until the budget ends."""
    problem = double_integrator("time", D=4.0)
    meshes = [Transcription(nodes=n) for n in range(20, 400, 4)]
    result = drive(
        problem,
        starts={"linear": linear_guess(5.0, 4.0)},
        meshes=meshes,
        assess=lambda s, r: (s.end_time, abs(r.end[0] - 4.0) / 4.0),
        baselines={"oracle": 1.0},
        time_budget=1.0,
    )
    assert result.status == TIME_BUDGET and not result.success and result.best_so_far
    assert result.value == pytest.approx(4.0, rel=1e-6)
    assert 1.0 <= result.wall_time_s < 4.0 and len(result.attempts) >= 2
    # with few meshes the search ends, and the baseline is the answer, named
    done = drive(
        problem,
        starts={"linear": linear_guess(5.0, 4.0)},
        meshes=meshes[:2],
        assess=lambda s, r: (s.end_time, 0.0),
        baselines={"oracle": 1.0},
    )
    assert done.status == BASELINE and done.answer == "oracle" and done.value == 1.0


def test_never_worse_than_a_baseline_tries_the_next_start():
    tire = tm.load_tire("paper")
    lp = LaunchProblem(time=2.0)
    core, bound = launch_ocp(lp, tire, CAR)
    starts = {k: guess(lp, tire, CAR, bound, k) for k in ("grip", "rolling")}
    result = drive(
        core,
        starts=starts,
        meshes=[transcription(40)],
        maximize=True,
        assess=lambda s, r: (float(s.state("x")[-1]), 0.0),
        baselines={"better": 15.9},
    )
    assert [a.start for a in result.attempts] == ["grip", "rolling"]
    assert result.answer == "better"


def test_solver_is_built_once_and_resolved_for_new_parameters():
    tire = tm.load_tire("paper")
    lp = LaunchProblem(time=2.0)
    core, bound = launch_ocp(lp, tire, CAR)
    solver = CoreSolver(core, transcription(40))
    first = solver.solve(guess(lp, tire, CAR, bound))
    P = core.parameter_vector(mu=0.9)  # mu/mu0 = 0.9: FxM and sxM scale by 0.9
    second = solver.solve(first, P=P)
    assert second.success
    assert second.state("x")[-1] == pytest.approx(0.9 * first.state("x")[-1], rel=0.01)


def test_ipopt_derivative_checker_accepts_the_structured_derivatives(tmp_path):
    """First and second derivatives of the launch NLP (rate limit, free slip) against IPOPT's
    finite differences at the grip start (the second ones to 1e-3: one entry of size 3e-5
    differs by 5e-4 relative, the differences' own error)."""
    from ocp.core import SolverOptions

    tire = tm.load_tire("paper")
    lp = LaunchProblem(time=2.0, rate=20_000.0)
    core, bound = launch_ocp(lp, tire, CAR)
    log = tmp_path / "ipopt.txt"
    options = SolverOptions(
        jit=False,
        derivative_test="second-order",
        max_iter=0,
        output_file=str(log),
        ipopt=(("derivative_test_tol", 1e-3),),
    )
    CoreSolver(core, Transcription(nodes=8), options).solve(guess(lp, tire, CAR, bound))
    text = log.read_text()
    assert "Starting derivative checker for second derivatives" in text
    assert "No errors detected by derivative checker" in text
