"""``tmeasy lane-change``: the ISO 3888-2 double lane change of the HMMWV (its OCP).

The default mesh (about 100 intervals, from an answer on about 50; refined
once where the replay asks for it) serves the tests, through the command line.

The command is found through its entry point (pyproject.toml), as every
``tmeasy`` command of ``ocp``.
"""

from __future__ import annotations

import io
import json
import math
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pytest

import tmeasy_sym as tm
import tmeasy_sym.cli.main as cli_main
from ocp.problems.lane_change.course import body_of, iso3888_2, x_range
from ocp.problems.lane_change.nlp import centre_path
from tmeasy_sym.params.tires import load_tire
from tmeasy_sym.params.vehicles import load_vehicle

NODES = "100"
KEYS = ("success", "status", "entry_speed_m_s", "time_s", "max_lateral_acceleration_m_s2",
        "max_slip_angle_deg", "iterations", "solve_time_s", "wall_time_s",
        "replay_max_gate_violation_m", "version")  # fmt: skip


def run(capsys, *argv) -> tuple[int, dict | None, str]:
    """Exit status, JSON object (or None) and stderr of ``tmeasy lane-change ARGV``
    (argparse's own errors exit 2 through SystemExit)."""
    try:
        code = cli_main.main(["lane-change", *argv])
    except SystemExit as exit_:
        code = exit_.code
    captured = capsys.readouterr()
    data = json.loads(captured.out) if captured.out.strip() else None
    return code, data, captured.err


@pytest.fixture(scope="module")
def setup():
    tire, vehicle = load_tire("hmmwv"), load_vehicle("hmmwv")
    return tire, vehicle, body_of(vehicle, tire)


@pytest.fixture(scope="module")
def maximum(tmp_path_factory):
    """The largest entry speed, through the command line (JSON and plot)."""
    plot = tmp_path_factory.mktemp("lane") / "lane_change.png"
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = cli_main.main(["lane-change", "--nodes", NODES, "--json", "--plot", str(plot)])
    return code, json.loads(out.getvalue()), err.getvalue(), plot


def peak_acceleration(tire, vehicle) -> float:
    """4*max(FxM, FyM)(m g/4)/m [m/s^2]: TMeasy's peak forces are concave in the load,
    so no split of the weight over the four wheels gives more."""
    Fz = vehicle.m * vehicle.g / 4.0
    peaks = [tire.characteristic_at(axis, Fz)[1] for axis in ("x", "y")]
    return 4.0 * max(peaks) * tire.mu / tire.mu0 / vehicle.m


def test_the_largest_entry_speed_passes_the_gates_in_the_replay(maximum):
    code, data, err, plot = maximum
    assert code == 0, err
    for key in KEYS:
        assert key in data, key
    # the keys every --json has (tests/integration/test_cli_json.py leaves them to this test)
    assert data["version"] == tm.__version__ and 0 < data["wall_time_s"] < 600
    assert data["success"] and data["status"] == "Solve_Succeeded", data["message"]
    # the discrete answer keeps the whole body inside the lanes (exact measure) ...
    assert data["max_gate_violation_m"] <= 1e-6
    # ... and so does its IDAS replay, within 1 cm
    assert 0.0 <= data["replay_max_gate_violation_m"] <= 0.01
    assert data["replay_time_s"] == pytest.approx(data["time_s"], rel=2e-3)
    assert data["iterations"] <= 400
    assert plot.stat().st_size > 10_000


def test_the_largest_entry_speed_is_physically_plausible(maximum, setup):
    tire, vehicle, body = setup
    data = maximum[1]
    v0, a = data["entry_speed_m_s"], peak_acceleration(tire, vehicle)
    course = iso3888_2(body.width)
    l1, l3, _ = course.lanes
    # upper bound, a point mass with |ax|, |ay| <= a: the centre of gravity starts straight
    # at Y <= (lane 1's left edge) - w/2 and must be at Y >= lane 3's right edge once the
    # whole body is in lane 3 (CG at X = 25.5 + rear), D = 1 + w/2 sideways over L; the
    # longest time over L is braking all the way, t_L = (v0 - sqrt(v0^2 - 2 a L))/a, and
    # D <= a t_L^2/2 needs t_L >= sqrt(2 D/a), which bounds v0:
    L = l3.x_start + body.rear - x_range(course, body)[0]
    D = l3.y_right - (l1.y_left - 0.5 * body.width)
    t_min = math.sqrt(2.0 * D / a)
    upper = (2 * a * L + (a * t_min) ** 2) / (2 * a * t_min)  # t_L(upper) = t_min
    assert v0 < upper
    # the lateral acceleration is within the friction limit
    assert data["max_lateral_acceleration_m_s2"] <= a
    # lower estimate: the centre path through the lanes' centres at half the friction limit
    X = np.linspace(0.0, 61.0, 2001)
    _, dY, d2Y = centre_path(course, X)
    kappa = max(abs(d2Y) / (1 + dY**2) ** 1.5)
    assert v0 > math.sqrt(0.5 * a / kappa)
    # and it is no crawl: the time from X = 0 to 61 m
    assert data["time_s"] < 61.0 / 5.0


def test_a_two_percent_faster_fixed_entry_is_infeasible(maximum, capsys):
    v0 = 1.02 * maximum[1]["entry_speed_m_s"]
    # on a coarse mesh (about 44 intervals from about 30: 107 IPOPT iterations in all,
    # 235 on --nodes 50): 2 % is four times the largest entry speed's change with the mesh
    # (22.340 m/s there, 22.222 m/s on the default mesh)
    code, data, err = run(capsys, "--objective", "min-time", "--v0", f"{v0:.6f}",
                          "--nodes", "30", "--json")  # fmt: skip
    assert code == 3, err
    assert data["status"] == "Infeasible_Entry_Speed" and not data["success"]
    assert f"{v0:g}" in data["message"] and data["entry_speed_m_s"] < v0
    # the message names the largest entry speed on that mesh, within the mesh's change
    largest = float(data["message"].split("largest entry speed of this course, ")[1].split()[0])
    assert largest == pytest.approx(maximum[1]["entry_speed_m_s"], rel=1e-2)
    for key in KEYS:
        assert key in data, key
    assert err.count("\n") == 1 and "Infeasible_Entry_Speed" in err and "Traceback" not in err


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--objective", "min-time"], "--v0"),
        (["--v0", "15"], "--v0"),
        (["--objective", "min-time", "--v0", "-3"], "--v0"),
        (["--objective", "min-time", "--v0", "nan"], "--v0"),
        (["--nodes", "3"], "--nodes"),
        (["--time-budget", "0"], "--time-budget"),
        (["--set", "gate_margin=-1"], "gate_margin"),
        (["--vehicle", "no-such-vehicle"], "no-such-vehicle"),
        (["--objective", "fastest"], "--objective"),
    ],
)
def test_user_errors_exit_2_with_one_line(capsys, argv, words):
    code, _, err = run(capsys, *argv)
    assert code == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err and words in err, err


def test_a_time_budget_too_short_exits_3_naming_the_status(capsys):
    code, data, err = run(capsys, "--time-budget", "0.5", "--nodes", "40", "--json")
    assert code == 3, err
    assert data["status"] == "Time_Budget" and not data["success"]
    assert err.count("\n") == 1 and "Time_Budget" in err and "Traceback" not in err
    assert data["time_budget_s"] == 0.5 and data["entry_speed_m_s"] is None
    # the search's attempts: the one the budget stopped (or never began) is the last
    assert data["attempts"] and data["attempts"][-1]["status"] == "Time_Budget"
    assert data["iterations"] == sum(a["iterations"] for a in data["attempts"])


def test_the_search_lists_its_attempts_and_its_budget(maximum):
    data = maximum[1]
    from ocp.problems.lane_change.cli import DEFAULT_TIME_BUDGET

    assert data["time_budget_s"] == DEFAULT_TIME_BUDGET
    # the mesh continuation: about 50 intervals from the centre path, then about 100 from
    # that answer (replayed, within 1 cm: no refined mesh)
    starts = [a["start"] for a in data["attempts"]]
    assert starts == ["centre path", "coarse mesh"], data["attempts"]
    assert all(a["status"] == "Solve_Succeeded" for a in data["attempts"])
    assert data["attempts"][-1]["nodes"] == data["nodes"]
    assert data["attempts"][-1]["entry_speed_m_s"] == data["entry_speed_m_s"]
    assert data["iterations"] == sum(a["iterations"] for a in data["attempts"])
    # the centre path with the default options, the coarse answer (near feasible on the
    # finer mesh) with the polish options
    from ocp.problems.lane_change.solve import POLISH_VIOLATION

    assert [a["options"] for a in data["attempts"]] == ["default", "polish"]
    assert 0.0 < data["attempts"][1]["start_violation"] <= POLISH_VIOLATION


def test_a_start_far_from_feasible_gets_the_default_options(setup, monkeypatch):
    """Where the start from an answer violates the constraints by more than
    POLISH_VIOLATION, the finer mesh is solved with the default options."""
    import ocp.problems.lane_change.solve as lane_solve

    tire, vehicle, _ = setup
    problem = lane_solve.LaneChangeProblem(objective="max-entry-speed")
    monkeypatch.setattr(lane_solve, "POLISH_VIOLATION", 0.0)
    # (not replayed: on so coarse a mesh the replay would ask for a finer one)
    result = lane_solve.solve_lane_change(problem, tire=tire, vehicle=vehicle, nodes=40,
                                          replay_controls=False)  # fmt: skip
    assert result.status == "Solve_Succeeded", result.message
    assert [a["start"] for a in result.attempts] == ["centre path", "coarse mesh"]
    assert [a["options"] for a in result.attempts] == ["default", "default"]
    assert result.attempts[1]["start_violation"] > 0.0
