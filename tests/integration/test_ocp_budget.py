"""The braking search's time budget (``time_budget``, ``tmeasy braking --time-budget``)."""

from __future__ import annotations

import json
import math
import time
from dataclasses import replace

import numpy as np
import pytest

from ocp.core.options import SolverOptions, TranscriptionOptions
from ocp.drive.driver import BASELINE_TOLERANCE
from ocp.problems.braking.problem import BrakingProblem
from ocp.problems.braking.robust import solve_braking
from ocp.problems.braking.solve import BrakingSolver
from ocp.verify.replay import MESH_TOLERANCE
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire

#: A case whose search took many starts on four meshes (issue 24: 31 to 74 s; now three,
#: N = 40, 80 and 320), with an adequate answer on the first mesh (N = 40) after three
#: starts (about 1 s).
SLOW = ["--v0", "5.708", "--slope-deg", "-7.514", "--set", "vN=0.0352", "--set", "m=429.44"]


@pytest.fixture(scope="module")
def slow_case():
    tire = replace(paper_tire(), vN=0.0352)
    car = replace(paper_quarter_car(), m=429.44)
    return BrakingProblem(v0=5.708, slope_deg=-7.514), tire, car


def run_main(argv, capsys):
    from tmeasy_sym.cli.main import main

    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_the_iteration_cap_stops_where_ipopts_own_limit_does():
    """The callback's cap gives IPOPT's own iterate after as many iterations."""
    tire, car = paper_tire(), paper_quarter_car()
    problem = BrakingProblem(v0=20.0)
    t = TranscriptionOptions(nodes=40)
    capped = BrakingSolver(tire, transcription=t, solver=SolverOptions(throw=False))
    own = BrakingSolver(tire, transcription=t, solver=SolverOptions(throw=False, max_iter=7))
    a = capped.solve(problem, tire=tire, car=car, max_iter=7)
    b = own.solve(problem, tire=tire, car=car)
    assert a.status == b.status == "Maximum_Iterations_Exceeded"
    assert a.iterations == b.iterations == 7
    np.testing.assert_array_equal(a.nlp.x, b.nlp.x)
    # without limits the same solver converges as before (the rule only counts)
    full = capped.solve(problem, tire=tire, car=car)
    assert full.status == "Solve_Succeeded" and full.iterations > 7


def test_a_solve_stops_at_its_wall_time_limit():
    tire, car = paper_tire(), paper_quarter_car()
    bs = BrakingSolver(tire, transcription=TranscriptionOptions(nodes=320))
    result = bs.solve(BrakingProblem(v0=5.0), tire=tire, car=car, max_wall_time=0.05)
    assert result.status == "Time_Budget" and not result.success
    # stopped at the first iteration past the limit (a converged solve takes ~65)
    assert result.iterations < 20 and result.solve_time_s < 0.05 + 0.5


def test_past_the_budget_the_best_adequate_answer_so_far_is_kept(slow_case):
    problem, tire, car = slow_case
    # the adequate answer of N = 40 comes after about 1 s; the five solves on N = 80 and
    # 320 that follow take longer than the rest of the budget
    budget = 3.0
    started = time.perf_counter()
    result = solve_braking(
        problem, tire=tire, car=car, solver=SolverOptions(throw=False), time_budget=budget
    )
    elapsed = time.perf_counter() - started
    assert result.status == "Time_Budget" and not result.success
    # within the budget and one solve's overshoot (an iteration, a replay, a solver build)
    assert budget <= elapsed < budget + 1.5
    assert result.stats["best_so_far"] is True and result.stats["time_budget_s"] == budget
    attempts = result.stats["attempts"]
    assert attempts[-1]["status"] == "Time_Budget"
    assert all(a["status"] != "Time_Budget" for a in attempts[:-1])
    assert result.solve_time_s == pytest.approx(sum(a["time_s"] for a in attempts))
    # the answer is adequate: one of the starts, no worse than the baselines, replayed
    assert any(
        a["start"] == result.stats["start"] and a.get("distance_m") == result.stopping_distance_m
        for a in attempts
    )
    best_baseline = min(d for d in result.baselines.values() if d is not None)
    assert result.stopping_distance_m <= best_baseline * (1 + BASELINE_TOLERANCE)
    assert result.replay_error <= MESH_TOLERANCE
    assert "best adequate answer so far" in result.message


def test_a_tiny_budget_exits_3_with_time_budget_and_the_attempts(capsys):
    budget = 0.5
    started = time.perf_counter()
    code, out, err = run_main(["braking", *SLOW, "--time-budget", str(budget), "--json"], capsys)
    elapsed = time.perf_counter() - started
    assert code == 3 and err.startswith("tmeasy braking: solver failed: Time_Budget: ")
    summary = json.loads(out)
    assert summary["status"] == "Time_Budget" and summary["success"] is False
    assert summary["time_budget_s"] == budget
    attempts = summary["attempts"]
    assert attempts and attempts[-1]["status"] == "Time_Budget"
    # without an adequate answer there is no distance; with one it is marked
    if summary["best_so_far"]:
        assert summary["stopping_distance_m"] > 0
    else:
        assert summary["stopping_distance_m"] is None
    # the command (imports, parsing and baselines included) ends within a solve's overshoot
    assert elapsed < budget + 2.0


@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf"])
def test_a_bad_time_budget_exits_2_with_one_line(value, capsys):
    started = time.perf_counter()
    code, out, err = run_main(["braking", "--v0", "20", "--time-budget", value], capsys)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1
    assert "--time-budget" in err and value in err and "> 0 and finite" in err
    assert time.perf_counter() - started < 5.0  # refused before any simulation


def test_a_time_budget_that_is_no_number_exits_2(capsys):
    with pytest.raises(SystemExit) as exit_info:
        run_main(["braking", "--v0", "20", "--time-budget", "soon"], capsys)
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and "--time-budget" in err and "soon" in err


@pytest.mark.parametrize("value", [0.0, -2.0, math.inf, math.nan, "30", True])
def test_the_library_refuses_a_bad_time_budget_before_solving(value, slow_case):
    problem, tire, car = slow_case
    with pytest.raises(ParameterError, match="time_budget"):
        solve_braking(problem, tire=tire, car=car, time_budget=value)


@pytest.mark.parametrize("value", ["0", "inf"])
def test_the_two_track_stop_refuses_a_bad_time_budget(value, capsys):
    """The two-track stop has the quarter car's budget (tests/integration/test_ocp_two_track.py
    runs it); a bad value is refused before any simulation."""
    argv = ["braking", "--vehicle", "two-track", "--v0", "20", "--time-budget", value]
    started = time.perf_counter()
    code, out, err = run_main(argv, capsys)
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert "--time-budget" in err and "> 0 and finite" in err
    assert time.perf_counter() - started < 5.0


def test_a_start_far_worse_on_a_mesh_is_not_tried_on_the_next():
    from ocp.problems.braking.robust import FAR_WORSE, _hopeless

    ok = "Solve_Succeeded"
    attempts = [
        {"start": "slip_controller", "nodes": 40, "status": ok, "distance_m": 3.5},  # coarse
        {"start": "previous mesh", "nodes": 80, "status": ok, "distance_m": 2.7},
        {"start": "locked wheel", "nodes": 80, "status": ok, "distance_m": 2.7 * 1.2},
        {"start": "slip_controller", "nodes": 80, "status": ok, "distance_m": 2.7 * 1.06},
        {"start": "linear", "nodes": 80, "status": ok, "distance_m": 2.7 * (1 + FAR_WORSE)},
        {"start": "lifted", "nodes": 80, "status": "Maximum_Iterations_Exceeded",
         "distance_m": 9.0},
    ]  # fmt: skip
    # the failed start is tried again, the one at the margin too, the coarse mesh ignored
    assert _hopeless(attempts, 80) == {"locked wheel", "slip controller"}
    assert _hopeless(attempts[-1:], 80) == frozenset()


def test_the_slow_case_keeps_its_answer_without_the_hopeless_start(slow_case):
    """Issue 24's case: the same answer as before (2.789860700878949 m at N = 320)."""
    problem, tire, car = slow_case
    result = solve_braking(problem, tire=tire, car=car)
    assert result.success and result.nodes == 320
    assert result.stopping_distance_m == pytest.approx(2.789860700878949, rel=1e-6)
    assert result.stats["start"] == "locked wheel, slip bound lifted"
    # "locked wheel" took 500 iterations at N = 320 (and ended 10 % longer at N = 160,
    # which the search now leaves out: the replay failed by 5.0e-2 at N = 80, and
    # ocp.problems.braking.robust.mesh_factor goes to N = 320 at once); on N = 80 two
    # starts agree (ocp.problems.braking.robust._agrees), on N = 320 the chain's own start
    # (the slip controller's) made afresh and the previous mesh's agree, and only the kept
    # adequate answer's start follows them
    assert result.stats["skipped_starts"] == [{"start": "locked wheel", "nodes": 320}]
    ran = [(a["start"], a["nodes"]) for a in result.stats["attempts"]]
    assert ("locked wheel", 320) not in ran
    assert sorted({n for _, n in ran}) == [40, 80, 320]
    assert ran[3:] == [
        ("previous mesh", 80),
        ("slip controller", 80),
        ("slip controller", 320),
        ("previous mesh", 320),
        ("locked wheel, slip bound lifted", 320),
    ]


def test_a_long_stop_gets_the_mesh_its_rule_asks_for():
    """20 m/s on -20 deg, mu 0.5, TBmax 3000 N m: a 31 s stop, for which the default mesh's
    rule (1.5 intervals per relaxation time) asks 987 intervals.  Clipped to 320 (the cap
    before), the slip controller's and the locked wheel's starts ran to IPOPT's iteration
    limit and the search ended at its 30 s budget with no adequate answer; at 640 the
    first start converges."""
    from ocp.problems.braking.replay import default_nodes

    tire, car = replace(paper_tire(), mu=0.5), paper_quarter_car()
    problem = BrakingProblem(v0=20.0, slope_deg=-20.0, TBmax=3000.0)
    assert default_nodes(problem, tire, car) == 640
    result = solve_braking(problem, tire=tire, car=car, solver=SolverOptions(throw=False))
    assert result.success and result.nodes == 640
    assert len(result.stats["attempts"]) == 1
    assert result.stopping_distance_m == pytest.approx(310.8297, rel=1e-5)
