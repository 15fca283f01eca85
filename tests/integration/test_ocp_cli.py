"""The ``tmeasy braking`` command, through its own parser (entry point not needed)."""

from __future__ import annotations

import argparse
import json

import pytest

from ocp.problems.braking.cli import register
from ocp.problems.braking.problem import BrakingProblem
from tmeasy_sym.cli.main import _jsonable, common_parser
from tmeasy_sym.errors import ParameterError

KEYS = {
    "success",
    "status",
    "stopping_distance_m",
    "stopping_time_s",
    "lower_bound_m",
    "locked_wheel_distance_m",
    "slip_controller_distance_m",
    "iterations",
    "solve_time_s",
    "nodes",
    "message",
    "limit",
    "replay_distance_m",
    "replay_error",
    "replay_defect",
    "start",
    "answer",
    "mu_jump",
    "attempts",
    "time_budget_s",
    "best_so_far",
    "skipped_starts",
}


def parse(argv):
    parser = argparse.ArgumentParser(prog="tmeasy")
    sub = parser.add_subparsers(dest="command", required=True)
    register(sub, common_parser())
    return parser.parse_args(argv)


def test_json_summary_has_the_documented_keys(capsys):
    args = parse(["braking", "--v0", "20", "--slope-deg", "0", "--json"])
    summary = args.func(args)
    assert capsys.readouterr().out == ""  # --json: the core prints the JSON
    assert set(summary) == KEYS
    json.dumps(_jsonable(summary))
    # every start is listed with its time, and solve_time_s is their sum
    attempts = summary["attempts"]
    assert attempts and all(a["time_s"] > 0 and a["nodes"] > 0 for a in attempts)
    assert {"start", "status", "iterations"} <= set(attempts[-1])
    assert summary["solve_time_s"] == pytest.approx(sum(a["time_s"] for a in attempts))
    assert summary["success"] and summary["status"] == "Solve_Succeeded"
    # default N: 1.5 intervals per tau_x = 1/sqrt(cx/m) = 1/sqrt(180000/400) = 0.0471 s
    # over the stop v0/a = 20/8 = 2.5 s: 79.6 -> 80 (a multiple of 10)
    assert summary["nodes"] == 80
    assert summary["limit"] == "grip"
    assert abs(summary["replay_distance_m"] / summary["stopping_distance_m"] - 1) < 1e-3
    assert summary["lower_bound_m"] == pytest.approx(25.0)
    assert (
        summary["lower_bound_m"]
        < summary["stopping_distance_m"]
        < summary["slip_controller_distance_m"]
        < summary["locked_wheel_distance_m"]
    )


def test_human_summary_and_plot(tmp_path, capsys):
    png = tmp_path / "braking.png"
    args = parse(
        ["braking", "--v0", "15", "--slope-deg", "-5", "--nodes", "40", "--plot", str(png)]
    )
    summary = args.func(args)
    out = capsys.readouterr().out
    assert "optimal stopping distance" in out and "locked wheel" in out
    assert summary["nodes"] == 40
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_set_changes_tire_car_and_problem_values():
    base = parse(["braking", "--v0", "20", "--json"])
    args = parse(
        [
            "braking",
            "--v0",
            "20",
            "--json",
            "--set",
            "FxM=3600",
            "--set",
            "m=380",
            "--set",
            "TBmax=2500",
        ]
    )
    from ocp.problems.braking.cli import build_case

    problem, tire, car = build_case(args)
    assert (tire.FxM, car.m, problem.TBmax) == (3600.0, 380.0, 2500.0)
    summary = args.func(args)
    assert summary["lower_bound_m"] < base.func(base)["lower_bound_m"]


def test_unknown_set_name_is_an_error():
    args = parse(["braking", "--v0", "20", "--set", "grip=1"])
    with pytest.raises(ParameterError, match="grip"):
        args.func(args)


def run_main(argv, capsys):
    from tmeasy_sym.cli.main import main

    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize(
    ("argv", "word"),
    [
        (["--v0", "20", "--tbmax", "100", "--slope-deg", "-20"], "brake capacity"),
        (["--v0", "20", "--slope-deg", "-60"], "grip"),
        (["--v0", "20", "--rate", "1"], "rate"),
    ],
)
def test_a_car_that_cannot_stop_is_refused_with_exit_2(argv, word, capsys):
    code, out, err = run_main(["braking", *argv], capsys)
    assert code == 2 and out == ""
    assert err.startswith("tmeasy braking: cannot stop: " + word)
    assert len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("v0", ["1e6", "1e-6"])
def test_speeds_outside_a_braking_maneuver_are_refused_at_once(v0, capsys):
    import time

    start = time.perf_counter()
    code, _, err = run_main(["braking", "--v0", v0], capsys)
    assert code == 2 and "v0" in err and "[0.1, 100] m/s" in err
    assert time.perf_counter() - start < 5.0  # no integration: refused by the rule


def test_a_solver_failure_raises_and_exits_3_with_the_json_first(capsys):
    argv = ["braking", "--v0", "20", "--json", "--set", "TBmax=2000"]
    import ocp.problems.braking.robust as robust

    args = parse(argv)
    original = robust.MAX_REFINEMENTS
    # an iteration limit of 1 cannot converge: every start fails
    from ocp.problems.braking import cli as ocp_cli
    from tmeasy_sym.errors import SolverError

    real = ocp_cli.SolverOptions
    robust.MAX_REFINEMENTS = 0  # one mesh is enough to see the failure
    ocp_cli.SolverOptions = lambda **kw: real(max_iter=1, **kw)
    try:
        with pytest.raises(SolverError):
            args.func(args)
        printed = json.loads(capsys.readouterr().out)
        assert printed["success"] is False and printed["status"] != "Solve_Succeeded"
        assert set(printed) == KEYS | {"version", "wall_time_s"}  # as every --json
        code, _, err = run_main(argv, capsys)
        assert code == 3 and err.startswith("tmeasy braking: ")
    finally:
        ocp_cli.SolverOptions = real
        robust.MAX_REFINEMENTS = original


def test_human_output_never_says_optimal_for_an_unsolved_problem():
    from ocp.problems.braking.cli import human_summary

    summary = {
        "success": False,
        "status": "Maximum_Iterations_Exceeded",
        "message": "IPOPT: Maximum_Iterations_Exceeded",
        "iterations": 500,
        "solve_time_s": 1.0,
        "nodes": 60,
        "stopping_distance_m": 65.0,
        "stopping_time_s": 6.0,
        "lower_bound_m": 64.6,
        "limit": "grip",
        "replay_distance_m": 66.0,
        "replay_defect": 1e-3,
        "locked_wheel_distance_m": 70.0,
        "slip_controller_distance_m": None,
    }
    text = human_summary(summary, BrakingProblem(v0=20.0, slope_deg=-30.0))
    assert "optimal" not in text and "NOT SOLVED" in text and "did not stop" in text
