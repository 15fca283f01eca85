"""``tmeasy launch`` through the real command line (exit codes, one line on stderr, JSON)."""

from __future__ import annotations

import json

import pytest

import tmeasy_sym.cli.main as cli

KEYS = {
    *("success", "status", "message", "iterations", "solve_time_s", "wall_time_s"),
    *("attempts", "replay_distance_m", "replay_error", "version", "nodes", "limit"),
    *("answer", "best_so_far", "baselines"),
}


@pytest.fixture
def tmeasy():
    """``main``, which finds ``launch`` through its entry point (pyproject.toml)."""
    return cli.main


def test_json_has_the_documented_keys(tmeasy, capsys):
    assert tmeasy(["launch", "--time", "2", "--tdmax", "1500", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert KEYS | {"distance_m", "bound_m"} <= set(out)
    assert out["success"] and out["bound_m"] == pytest.approx(16.0)
    assert out["distance_m"] / out["bound_m"] > 0.985 and out["iterations"] <= 60
    assert out["attempts"][0]["start"] == "grip"


def test_distance_variant_and_plot(tmeasy, capsys, tmp_path):
    plot = tmp_path / "launch.png"
    code = tmeasy(["launch", "--distance", "16", "--json", "--plot", str(plot)])
    assert code == 0 and plot.stat().st_size > 10_000
    out = json.loads(capsys.readouterr().out)
    assert {"time_s", "bound_s"} <= set(out) and "distance_m" not in out


def test_human_summary(tmeasy, capsys):
    assert tmeasy(["launch", "--time", "2", "--set", "mu=0.8"]) == 0
    text = capsys.readouterr().out
    assert "of the point-mass bound 12.8000 m" in text and "replayed with IDAS" in text


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--time", "-1"], "time = -1.0: must lie in"),
        (["--time", "nan"], "--time = nan: must be finite"),
        (["--time", "2", "--tdmax", "0"], "TDmax = 0.0"),
        (["--time", "2", "--set", "nonsense=1"], "nonsense"),
        (["--time", "2", "--tire", "no-such-tire"], "no-such-tire"),
        (["--time", "2", "--nodes", "1"], "--nodes = 1"),
        (["--time", "2", "--time-budget", "0"], "--time-budget = 0.0"),
        (["--time", "2", "--plot", "out.txt"], "--plot"),
        (["--time", "2", "--set", "mu=0.05", "--slope-deg", "30"], "cannot start up"),
    ],
)
def test_user_errors_exit_2_with_one_line(tmeasy, capsys, argv, message):
    assert tmeasy(["launch", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and "Traceback" not in err


def test_both_goals_are_refused(tmeasy, capsys):
    with pytest.raises(SystemExit) as stop:
        tmeasy(["launch", "--time", "2", "--distance", "3"])
    assert stop.value.code == 2


def test_time_budget_exits_3_with_the_summary(tmeasy, capsys):
    assert tmeasy(["launch", "--time", "2", "--time-budget", "0.01", "--json"]) == 3
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    assert out["status"] == "Time_Budget" and out["success"] is False
    assert "solver failed: Time_Budget" in captured.err and captured.err.count("\n") == 1


def test_help_has_a_summary_outputs_and_examples(tmeasy, capsys):
    with pytest.raises(SystemExit) as stop:
        tmeasy(["launch", "--help"])
    assert stop.value.code == 0
    text = capsys.readouterr().out
    assert "standing start" in text and "tmeasy launch --time 2 --tdmax 1500" in text
    for key in ("distance_m or time_s", "bound_m or bound_s", "replay_error", "attempts"):
        assert key in text
