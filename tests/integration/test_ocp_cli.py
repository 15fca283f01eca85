"""The ``tmeasy braking`` command, through its own parser (entry point not needed)."""

from __future__ import annotations

import argparse
import json

import pytest

from ocp.cli import register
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
    assert summary["success"] and summary["status"] == "Solve_Succeeded"
    assert summary["nodes"] == 60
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
    from ocp.cli import build_case

    problem, tire, car = build_case(args)
    assert (tire.FxM, car.m, problem.TBmax) == (3600.0, 380.0, 2500.0)
    summary = args.func(args)
    assert summary["lower_bound_m"] < base.func(base)["lower_bound_m"]


def test_unknown_set_name_is_an_error():
    args = parse(["braking", "--v0", "20", "--set", "grip=1"])
    with pytest.raises(ParameterError, match="grip"):
        args.func(args)
