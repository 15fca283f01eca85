"""ocp.problems.launch.tire_bound: the launch's bound with the tire's force build-up.

The relaxed problem (the wheel speed free) bounds every launch of the quarter
car from above at any drive torque; its dynamic programme must lie above the
confirmed answers of the OCP and close to them where the torque no longer
limits the spin-up, below the point-mass bound, and move with the tire the
way the physics says (a stiffer patch, less damping, a characteristic
without fall-off all build the force faster).
"""

from __future__ import annotations

import dataclasses
import json

import pytest

import tmeasy_sym as tm
from ocp.problems.launch import (
    BoundGrid,
    LaunchProblem,
    solve_launch,
    tire_dynamics_bound,
)
from tmeasy_sym.cli.main import main
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.sets import paper_quarter_car

CAR = paper_quarter_car()
FLAT = LaunchProblem(time=2.0, TDmax=1500.0)


@pytest.fixture(scope="module")
def paper_bound():
    return tire_dynamics_bound(FLAT, tm.load_tire("paper"), CAR)


def test_the_bound_lies_between_the_answer_and_the_point_mass(paper_bound):
    r = solve_launch(FLAT, tire=tm.load_tire("paper"), car=CAR)
    assert r.success
    b = paper_bound
    assert b.point_mass_m == pytest.approx(16.0) and b.time_s is None
    assert r.distance_m < b.distance_m < 16.0  # measured 15.789 < 15.905 < 16
    # on the table the acceleration never passes the grip's: a_ref is a_grip itself
    assert b.a_ref == pytest.approx(r.bound.a_grip, rel=1e-12)
    assert 0.05 < b.loss_m < 0.2 and b.horizon_s == 0.5


def test_the_bound_is_close_where_the_torque_does_not_limit_the_spin_up(paper_bound):
    """TDmax 20000 N m: the OCP's answer replayed by IDAS, 15.898 m, the bound 15.906 m
    (the same for any torque); at 1500 N m the spin-up is torque-limited and the answer
    0.117 m lower."""
    r = solve_launch(
        dataclasses.replace(FLAT, TDmax=20_000.0), tire=tm.load_tire("paper"), car=CAR
    )
    assert r.success and r.replay_error < 1e-3
    assert r.replay_distance_m <= paper_bound.distance_m < r.replay_distance_m + 0.02


def test_hmmwv_tire_cannot_come_within_five_percent_of_the_point_mass():
    tire = tm.load_tire("hmmwv")
    b = tire_dynamics_bound(FLAT, tire, CAR)
    r = solve_launch(FLAT, tire=tire, car=CAR)
    assert r.success
    assert r.distance_m < b.distance_m < 0.95 * b.point_mass_m  # 17.711 < 17.80 < 17.87


@pytest.mark.parametrize(
    ("change", "direction"),
    [({"cx": 720_000.0}, -1), ({"dx": 6000.0}, +1), ({"FxS": 3200.0}, -1)],
)
def test_the_loss_follows_the_patch(paper_bound, change, direction):
    """Measured: cx x4 0.039 m, dx x4 0.122 m, FxS = FxM 0.037 m, against 0.095 m."""
    b = tire_dynamics_bound(FLAT, dataclasses.replace(tm.load_tire("paper"), **change), CAR)
    assert direction * (b.loss_m - paper_bound.loss_m) > 0.02


def test_minimum_time_bound():
    problem = LaunchProblem(distance=16.0)
    b = tire_dynamics_bound(problem, tm.load_tire("paper"), CAR)
    r = solve_launch(problem, tire=tm.load_tire("paper"), car=CAR)
    assert b.distance_m is None and b.point_mass_s == pytest.approx(2.0)
    assert 2.0 < b.time_s < r.time_s  # measured 2.0059 < 2.0133
    # the fixed point: the bound's own distance at its time is the goal
    assert 0.5 * b.a_ref * b.time_s**2 - b.loss_m == pytest.approx(16.0, abs=1e-3)


def test_a_short_torque_limited_launch_keeps_the_point_mass_time():
    """0.5 m at 300 N m: the torque's point mass (0.643 s) is the tighter bound; the
    programme's window (0.5 s) outlasts the first iterate of T (0.354 s), which counts
    the loss only up to T (no negative weights, no warning)."""
    problem = LaunchProblem(distance=0.5, TDmax=300.0)
    b = tire_dynamics_bound(problem, tm.load_tire("paper"), CAR)
    assert b.time_s == b.point_mass_s and b.loss_m > 0.0 and b.horizon_s == 0.5


@pytest.mark.parametrize(
    ("kw", "field"),
    [({"step": 0.2}, "step"), ({"slips": 2}, "slips"), ({"horizon": -1.0}, "horizon")],
)
def test_bad_grids_name_the_field(kw, field):
    with pytest.raises(ParameterError, match=field):
        BoundGrid(**kw)


def test_bad_problem_is_refused():
    with pytest.raises(ParameterError, match="problem"):
        tire_dynamics_bound({"time": 2.0}, tm.load_tire("paper"), CAR)


def test_command_line_reports_the_bound(capsys):
    assert main(["launch", "--time", "2", "--tire-bound", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["distance_m"] < out["tire_bound_m"] < out["bound_m"]
