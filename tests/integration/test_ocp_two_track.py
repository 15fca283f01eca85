"""The two-track vehicle's minimum-distance stop (ocp.problems.two_track_braking,
tmeasy braking --vehicle).

Small mesh (N = 30) at 20 m/s on the HMMWV: one NLP build serves every case.  The
answers are replayed with IDAS (the mesh check) but not refined (``refine=False``):
the 11 s stop on 0.2 is too long for 30 intervals, and the check says so.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from ocp.problems.two_track_braking.cli import TIME_BUDGET
from ocp.problems.two_track_braking.problem import (
    OffLaneStartError,
    VehicleBrakingProblem,
    lower_bound,
)
from ocp.problems.two_track_braking.solve import (
    _case,
    check_start_in_lane,
    solve_vehicle_braking,
    vehicle_transcription,
)
from tmeasy_sym.cli.main import main
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.tires import load_tire
from tmeasy_sym.params.vehicles import load_vehicle

N, V0 = 30, 20.0
CASES = {"uniform 0.8": (0.8, 0.8), "uniform 0.2": (0.2, 0.2), "split": (0.8, 0.2),
         "mirrored": (0.2, 0.8)}  # fmt: skip


@pytest.fixture(scope="module")
def setup():
    return load_tire("hmmwv"), load_vehicle("hmmwv")


@pytest.fixture(scope="module")
def stops(setup):
    tire, vehicle = setup
    out = {}
    for name, (left, right) in CASES.items():
        problem = VehicleBrakingProblem(v0=V0, mu_left=left, mu_right=right)
        out[name] = solve_vehicle_braking(
            problem,
            tire=tire,
            vehicle=vehicle,
            transcription=vehicle_transcription(N),
            refine=False,
        )
    return out


def test_uniform_stop_is_not_worse_than_abs_nor_better_than_the_bound(stops):
    for name in ("uniform 0.8", "uniform 0.2"):
        r = stops[name]
        assert r.success or r.status == "Mesh_Inadequate", r.message
        assert r.abs_distance_m is not None
        assert r.stopping_distance_m <= r.abs_distance_m * (1 + 1e-4)
        # the point-mass bound: v0^2/(2*a), a = sum of the four peak forces at the static loads / m
        assert r.stopping_distance_m >= r.lower_bound_m
        # straight and symmetric: the car stays on the lane's centre line
        assert r.max_lateral_offset_m < 1e-3


def test_the_replay_checks_the_mesh(stops):
    # uniform 0.8: a 2.8 s stop on 30 intervals, the replay within the tolerance 1e-3
    good = stops["uniform 0.8"]
    assert good.success and good.mesh_check["adequate"], good.message
    assert good.replay_relative_error == pytest.approx(
        abs(good.replay_distance_m / good.stopping_distance_m - 1)
    )
    assert good.replay_relative_error <= 1e-3
    # uniform 0.2: an 11 s stop on 30 intervals of ~0.37 s: the replayed car stops more
    # than 0.1 % (measured 1.5 %) later, and the answer is not passed as a success
    coarse = stops["uniform 0.2"]
    assert coarse.status == "Mesh_Inadequate" and not coarse.success
    assert coarse.replay_relative_error > 1e-3
    assert "the replayed distance" in coarse.message and coarse.mesh_check["nodes"] == [N]
    # mu-split: the replayed car keeps the lane within the stated tolerance
    split = stops["split"]
    assert split.mesh_check["adequate"], split.message
    assert split.replay_max_lateral_offset_m <= 0.5 * 3.5 + 0.05


def test_distances_are_along_the_centre_line_and_path_lengths_are_longer(stops):
    for r in stops.values():
        # along the straight lane's centre line: X at the stop (the start at X = 0)
        assert r.stopping_distance_m == pytest.approx(r.outputs["X [m]"][-1], rel=1e-12)
        # a path is never shorter than its projection on the line
        assert r.path_length_m >= r.stopping_distance_m * (1 - 1e-9)
        assert r.abs_path_length_m >= r.abs_distance_m * (1 - 1e-9)
    # straight along the line (no offset): the path length equals the distance (Radau
    # quadrature of vx against the collocated X, to the solver's tolerance)
    r = stops["uniform 0.8"]
    assert r.path_length_m == pytest.approx(r.stopping_distance_m, rel=1e-6)


def test_the_stop_ends_at_rest_with_every_wheel_stopped(stops):
    out = stops["split"].outputs
    for name in ("vx [m/s]", "vy [m/s]", "r [rad/s]", *(f"Omega_{w} [rad/s]" for w in
                                                       ("fl", "fr", "rl", "rr"))):  # fmt: skip
        assert abs(out[name][-1]) < 1e-6, name
    assert np.all(out["vx [m/s]"] >= -1e-9)
    torques = np.array([out[f"TB_{w} [N m]"] for w in ("fl", "fr", "rl", "rr")])
    assert np.all(torques <= 1e-6) and np.all(torques >= -4000.0 - 1e-6)  # hmmwv TBmax 4000 N m


def test_mu_split_lies_between_the_uniform_optima_and_keeps_the_lane(stops):
    r = stops["split"]
    assert r.success, r.message
    low, high = stops["uniform 0.8"], stops["uniform 0.2"]
    assert low.stopping_distance_m < r.stopping_distance_m < high.stopping_distance_m
    assert r.max_lateral_offset_m <= 0.5 * 3.5 + 1e-6  # the default lane, 3.5 m
    assert r.stopping_distance_m <= r.abs_distance_m


def test_swapping_the_sides_mirrors_the_path(stops):
    a, b = stops["split"], stops["mirrored"]
    assert b.success, b.message
    assert b.stopping_distance_m == pytest.approx(a.stopping_distance_m, rel=1e-9)
    ya = np.interp(np.linspace(0, 1, 50), a.t / a.t[-1], a.outputs["Y [m]"])
    yb = np.interp(np.linspace(0, 1, 50), b.t / b.t[-1], b.outputs["Y [m]"])
    np.testing.assert_allclose(yb, -ya, atol=1e-4)
    assert a.outputs["X [m]"][-1] == pytest.approx(b.outputs["X [m]"][-1], rel=1e-6)


def test_lower_bound_is_the_point_mass_stop_at_the_static_peak_forces(setup):
    tire, vehicle = setup
    problem = VehicleBrakingProblem(v0=V0, mu_left=0.8, mu_right=0.2)
    loads = vehicle.static_loads()
    # by hand: left wheels (fl, rl) on 0.8, right (fr, rr) on 0.2; FxM(Fz)*mu/mu0 each
    force = sum(
        k * tire.characteristic_at("x", Fz)[1] * tire.mu / tire.mu0
        for k, Fz in zip((0.8, 0.2, 0.8, 0.2), loads, strict=True)
    )
    assert lower_bound(problem, tire, vehicle) == pytest.approx(V0**2 / (2 * force / vehicle.m))


def test_json_has_the_documented_keys(capsys, monkeypatch):
    code = main(["braking", "--vehicle", "two-track", "--v0", "20", "--mu-split", "0.8,0.8",
                 "--nodes", str(N), "--json"])  # fmt: skip
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    for key in ("success", "status", "message", "stopping_distance_m", "stopping_time_s",
                "lower_bound_m", "abs_distance_m", "max_lateral_offset_m", "iterations",
                "solve_time_s", "nodes", "path_length_m", "abs_path_length_m",
                "replay_distance_m", "replay_relative_error", "mesh", "attempts",
                "time_budget_s", "best_so_far"):  # fmt: skip
        assert key in data, key
    assert data["time_budget_s"] == TIME_BUDGET and data["best_so_far"] is False
    assert sum(a["iterations"] for a in data["attempts"]) == data["iterations"]
    assert sum(a["time_s"] for a in data["attempts"]) == pytest.approx(data["solve_time_s"])
    assert data["success"] is True and data["nodes"] == N
    assert data["mesh"]["adequate"] is True and data["mesh"]["nodes"] == [N]


@pytest.mark.parametrize(
    "argv",
    [
        ["--vehicle", "two-track", "--v0", "20", "--mu-split", "0.8"],
        ["--vehicle", "two-track", "--v0", "20", "--mu-split", "0.8,-1"],
        ["--vehicle", "two-track", "--v0", "20", "--lane", "0"],
        ["--vehicle", "two-track", "--v0", "20", "--slope-deg", "5"],
        ["--v0", "20", "--mu-split", "0.8,0.2"],
    ],
)
def test_user_errors_exit_2_with_one_line(capsys, argv):
    assert main(["braking", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert err and "\n" not in err


def test_problem_refuses_bad_values():
    with pytest.raises(ParameterError, match="curve_radius"):
        VehicleBrakingProblem(curve_radius=-5.0)
    with pytest.raises(ParameterError, match="v0"):
        VehicleBrakingProblem(v0=0.0)


def test_the_curve_stop_is_shorter_than_abs_and_keeps_the_lane_from_the_arc(setup):
    tire, vehicle = setup
    radius, lane, v0 = 100.0, 3.5, 15.0
    problem = VehicleBrakingProblem(v0=v0, curve_radius=radius, lane_width=lane)
    r = solve_vehicle_braking(
        problem, tire=tire, vehicle=vehicle, transcription=vehicle_transcription(N)
    )
    assert r.success, r.message
    assert r.mesh_check["adequate"] and r.mesh_check["nodes"] == [N]
    out = r.outputs
    X, Y = out["X [m]"], out["Y [m]"]
    # a left curve about (0, R): the offset from the arc and the arc length by hand
    e = radius - np.hypot(X, radius - Y)
    assert np.abs(e).max() <= 0.5 * lane + 1e-6
    assert r.max_lateral_offset_m == pytest.approx(np.abs(e).max(), abs=1e-9)
    arc = radius * (np.arctan2(X[-1], radius - Y[-1]) - np.arctan2(X[0], radius - Y[0]))
    assert r.stopping_distance_m == pytest.approx(arc, rel=1e-9)
    # the ABS run, measured the same way (along the arc), is not shorter
    assert r.abs_distance_m is not None
    assert r.stopping_distance_m <= r.abs_distance_m * (1 + 1e-4)
    # the point-mass bound v0^2/(2a) limits the path's length (the speed falls at most
    # at a = sum of the peak forces at the static loads / m)
    assert r.path_length_m >= r.lower_bound_m
    assert r.lower_bound_m == pytest.approx(lower_bound(problem, tire, vehicle))
    for name in ("vx [m/s]", "vy [m/s]", "r [rad/s]"):
        assert abs(out[name][-1]) < 1e-6, name


def test_a_budget_spent_before_the_first_start_gives_no_answer(setup):
    """The budget counts from the call (the ABS run included): spent before any start."""
    tire, vehicle = setup
    problem = VehicleBrakingProblem(v0=V0, mu_left=0.8, mu_right=0.8)
    r = solve_vehicle_braking(
        problem, tire=tire, vehicle=vehicle, transcription=vehicle_transcription(N),
        time_budget=1e-3,
    )  # fmt: skip
    assert r.status == "Time_Budget" and not r.success
    assert r.best_so_far is False and r.time_budget_s == 1e-3
    assert np.isnan(r.stopping_distance_m) and r.start is None and r.t.size == 0
    assert [a.get("not_run") for a in r.attempts] == [True]
    assert r.attempts[0]["status"] == "Time_Budget" and r.iterations == 0
    assert "before any adequate answer" in r.message
    assert r.abs_distance_m is not None and r.lower_bound_m > 0


def test_a_run_the_budget_stops_is_the_last_attempt(setup, monkeypatch):
    """A budget with 1 ms left at every start: the first IPOPT run is stopped (its
    StopRule), recorded with the status Time_Budget, and the search ends there."""
    import ocp.problems.two_track_braking.solve as tts

    class Tight(tts.Budget):
        def left(self):
            return 1e-3

    monkeypatch.setattr(tts, "Budget", Tight)
    tire, vehicle = setup
    problem = VehicleBrakingProblem(v0=V0, mu_left=0.8, mu_right=0.8)
    r = solve_vehicle_braking(
        problem, tire=tire, vehicle=vehicle, transcription=vehicle_transcription(N),
        time_budget=1.0,
    )  # fmt: skip
    assert r.status == "Time_Budget" and not r.success and r.best_so_far is False
    assert [a["status"] for a in r.attempts] == ["Time_Budget"]
    assert r.attempts[0]["start"] == "slip controller" and not r.attempts[0].get("not_run")
    assert r.iterations == r.attempts[0]["iterations"] < 10
    assert r.solve_time_s == pytest.approx(r.attempts[0]["time_s"])


def test_past_the_budget_the_command_exits_3_with_the_budget_keys(capsys):
    code = main(["braking", "--vehicle", "two-track", "--v0", "20", "--mu-split", "0.8,0.8",
                 "--nodes", str(N), "--time-budget", "0.001", "--json"])  # fmt: skip
    out = capsys.readouterr()
    assert code == 3 and out.err.startswith("tmeasy braking: solver failed: Time_Budget: ")
    data = json.loads(out.out)
    assert data["status"] == "Time_Budget" and data["success"] is False
    assert data["time_budget_s"] == 0.001 and data["best_so_far"] is False
    assert data["stopping_distance_m"] is None
    assert data["attempts"][-1]["not_run"] is True


def test_the_human_summary_of_a_stop_without_an_answer(capsys):
    code = main(["braking", "--vehicle", "two-track", "--v0", "20", "--mu-split", "0.8,0.8",
                 "--nodes", str(N), "--time-budget", "0.001"])  # fmt: skip
    out = capsys.readouterr()
    assert code == 3 and "Time_Budget, no answer" in out.out


def test_the_stop_on_the_core_is_the_same_nlp(setup, stops):
    """ocp.problems.two_track_braking.on_core: the mu-split stop (20 m/s, 0.8/0.2, N = 30)
    written as a core problem (four slip variables on the corner speeds, the lane a path
    constraint, the steering scaled by 0.1 rad) stays at the stop's own optimum when
    started there, and its IDAS replay agrees with it."""
    from types import SimpleNamespace

    from ocp.core import CoreSolver
    from ocp.problems.two_track_braking.on_core import (
        abs_guess,
        core_transcription,
        vehicle_braking_ocp,
    )
    from ocp.verify import replay

    tire, vehicle = setup
    own = stops["split"]
    problem = VehicleBrakingProblem(v0=V0, mu_left=0.8, mu_right=0.2)
    core = CoreSolver(
        vehicle_braking_ocp(problem, tire, vehicle), core_transcription(vehicle_transcription(N))
    )
    P = _case(problem, tire, vehicle).P
    start = abs_guess(SimpleNamespace(t=own.t, outputs=own.outputs), 0.0, own.stopping_time_s)
    sol = core.solve(start, P=P)
    assert sol.success, sol.message
    assert sol.state("X")[-1] - P[3] == pytest.approx(own.stopping_distance_m, rel=1e-8)
    assert sol.end_time == pytest.approx(own.stopping_time_s, rel=1e-6)
    np.testing.assert_allclose(sol.control("delta"), own.outputs["delta [rad]"], atol=1e-5)
    assert np.abs(sol.state("Y")).max() <= 0.5 * 3.5 + 1e-9  # the lane, at every point
    rep = replay(core.problem, sol)
    assert rep.end[0] == pytest.approx(own.replay_distance_m, rel=1e-4)


def test_a_curve_whose_start_left_the_lane_is_refused_before_solving(setup, capsys):
    """HMMWV, 20 m/s on a 60 m curve: the slip-controller run the stop starts from is
    4.4 m off the centre line at the brake onset, outside the 3.5 m lane, so no control
    keeps the lane: refused (exit 2, one line), where the search spent its 60 s budget."""
    tire, vehicle = setup
    problem = VehicleBrakingProblem(v0=20.0, curve_radius=60.0)
    with pytest.raises(OffLaneStartError, match=r"curve_radius = 60\.0.*4\.39 m off"):
        solve_vehicle_braking(problem, tire=tire, vehicle=vehicle)
    argv = ["braking", "--vehicle", "two-track", "--v0", "20", "--curve-radius", "60"]
    assert main([*argv, "--json"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "outside the lane (|e| <= W/2 = 1.75 m)" in err
    # a wider lane holds that start: the check passes it on to the search
    wide = VehicleBrakingProblem(v0=20.0, curve_radius=60.0, lane_width=10.0)
    check_start_in_lane(_case(wide, tire, vehicle))
