"""A mesh placed in a state (Transcription.placed) and windowed path constraints.

The problem: a point mass s'' = a, |a| <= A, from rest at s = 0 to s = D in
minimum time, with a speed limit v <= vs on the stretch [S1, S2] only.  Its
optimum is bang-bang: full throttle to the peak speed vp, full brake to vs
at S1 (vp^2 = (2*A*S1 + vs^2)/2, the switch at s = vp^2/(2*A)), vs through
the stretch, full throttle to D.  Where the switch is a mesh point, Radau
integrates the piecewise-constant control exactly (v linear, s quadratic in
t), so the NLP's optimum is the closed form to IPOPT's tolerance (its barrier
leaves ~2e-8 relative).
"""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np
import pytest

from ocp.core import (
    Constraint,
    Control,
    CoreSolver,
    Cost,
    EndTime,
    Guess,
    OptimalControlProblem,
    SlipVariable,
    State,
    Transcription,
)
from ocp.verify import replay
from tests.unit.test_ocp_core_dae import docs_example
from tmeasy_sym.errors import ParameterError

A, S1, S2, D = 2.0, 20.0, 30.0, 45.0


def zone_problem(window=(S1, S2), **changes) -> OptimalControlProblem:
    """The point mass with the speed limit p[0] on ``window`` (None: everywhere)."""
    x, u, p = ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("p", 1)
    model = ca.Function("point", [x, u, p], [ca.vertcat(x[1], u[0])], ["x", "u", "p"], ["xdot"])
    limit = ca.Function("over", [x, u, p], [x[1] - p[0]])
    T = ca.SX.sym("T")
    fields = dict(
        model=model,
        states=(
            State(name="s", scale=D, start=0.0, end=D),
            State(name="v", scale=10.0, lower=0.0, upper=math.inf, start=0.0),
        ),
        controls=(Control(name="a", lower=-A, upper=A),),
        parameters=("vs",),
        values=(4.0,),
        end_time=EndTime(guess=15.0, scale=10.0),
        cost=Cost(mayer=ca.Function("J", [x, T, p], [T])),
        path=(
            Constraint(function=limit, lower=-math.inf, upper=0.0, name="limit", window=window),
        ),
        name="zone",
    )
    fields.update(changes)
    return OptimalControlProblem(**fields)


def closed_form(vs: float) -> float:
    """The minimum time [s] with the limit vs on [S1, S2]."""
    vp = math.sqrt((2 * A * S1 + vs**2) / 2)
    rest = (-vs + math.sqrt(vs**2 + 2 * A * (D - S2))) / A
    return vp / A + (vp - vs) / A + (S2 - S1) / vs + rest


def guess(T: float = 15.0) -> Guess:
    t = np.linspace(0.0, T, 40)
    return Guess(t=t, x=np.vstack([D * t / T, np.full(t.size, D / T)]), u=np.zeros((1, t.size)))


MESH = Transcription.placed("s", np.linspace(0.0, D, 91))  # every 0.5 m: both switches on it


@pytest.fixture(scope="module")
def zone_solver() -> CoreSolver:
    return CoreSolver(zone_problem(), MESH)


@pytest.mark.parametrize("vs", [4.0, 6.0])  # switches at s = 12 and 14.5 m, mesh points
def test_placed_mesh_meets_the_closed_form(zone_solver, vs):
    sol = zone_solver.solve(guess(), P=[vs])
    assert sol.success, sol.message
    assert sol.end_time == pytest.approx(closed_form(vs), rel=1e-7)
    s, v = sol.state("s"), sol.state("v")
    # the nodes sit at the mesh points, at the times of the closed form while accelerating
    nodes = np.r_[0, np.arange(zone_solver.transcription.degree, s.size, 3)]
    assert np.allclose(s[nodes], MESH.mesh_points, atol=1e-9)
    early = np.asarray(MESH.mesh_points) <= 10.0
    assert np.allclose(sol.mesh[early], np.sqrt(2 * np.asarray(MESH.mesh_points)[early] / A))
    inside = (s >= S1 - 1e-9) & (s <= S2 + 1e-9)
    assert v[inside].max() <= vs + 1e-7  # the limit holds on the stretch
    vp = math.sqrt((2 * A * S1 + vs**2) / 2)
    assert v[s <= S1].max() == pytest.approx(vp, rel=1e-7)  # not before it
    rep = replay(zone_solver.problem, sol)
    assert abs(rep.end[0] - D) < 1e-5 and rep.defect < 1e-6


def test_the_docs_example_is_the_closed_form():
    """docs/own_ocp.md, "A mesh placed in a state", on the public names."""
    ns = docs_example("A mesh placed in a state")
    sol = ns["solution"]
    assert sol.success and sol.end_time == pytest.approx(closed_form(4.0), rel=1e-7)
    assert sol.mesh[2] == pytest.approx(1.0, rel=1e-7)  # 1 m after 1 s of 2 m/s^2


def test_a_window_is_where_the_constraint_holds():
    """Without the window the limit holds everywhere: accelerate to vs, then cruise."""
    sol = CoreSolver(zone_problem(window=None), MESH).solve(guess())
    vs = 4.0
    assert sol.end_time == pytest.approx(vs / A + (D - vs**2 / (2 * A)) / vs, rel=1e-7)


def test_the_end_time_bounds_hold_on_a_placed_mesh():
    """The end time, the sum of the free durations, kept within EndTime's bounds."""
    late = zone_problem(end_time=EndTime(guess=15.0, lower=12.0, scale=10.0))
    sol = CoreSolver(late, MESH).solve(guess())
    assert sol.success and sol.end_time == pytest.approx(12.0, rel=1e-7)
    early = zone_problem(end_time=EndTime(guess=9.0, upper=9.0, scale=10.0))
    assert not CoreSolver(early, MESH).solve(guess()).success  # 9.79 s is the least


def test_a_lagrange_time_cost_is_the_mayer_one():
    x, u, p = ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("p", 1)
    one = ca.Function("L", [x, u, p], [1.0 + 0 * x[0]])
    sol = CoreSolver(zone_problem(cost=Cost(lagrange=one)), MESH).solve(guess())
    assert sol.end_time == pytest.approx(closed_form(4.0), rel=1e-7)


def test_a_windowed_lagrange_cost_times_its_stretch_only():
    """The time to 20 m alone (lagrange 1 on the window (0, 20)): full throttle, then full
    brake to the limit at 20 m, as in the closed form; what follows is free."""
    x, u, p = ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("p", 1)
    one = ca.Function("L", [x, u, p], [1.0 + 0 * x[0]])
    cost = Cost(lagrange=one, window=(0.0, S1))
    sol = CoreSolver(zone_problem(cost=cost), MESH).solve(guess())
    vp, vs = math.sqrt((2 * A * S1 + 16.0) / 2), 4.0
    assert sol.success and sol.cost == pytest.approx(vp / A + (vp - vs) / A, rel=1e-7)
    assert sol.mesh[40] == pytest.approx(sol.cost, rel=1e-9)  # the node at 20 m


def test_an_initial_cost_term_frees_the_entry_speed():
    """The largest entry speed that still meets the limit at 20 m: v0^2 = vs^2 + 2*A*S1."""
    x, p, T = ca.SX.sym("x", 2), ca.SX.sym("p", 1), ca.SX.sym("T")
    pr = zone_problem()
    free = dataclasses.replace(pr.states[1], start=None, upper=20.0)
    cost = Cost(
        initial=ca.Function("v0", [x, p], [-x[1]]), mayer=ca.Function("t", [x, T, p], [1e-3 * T])
    )
    sol = CoreSolver(dataclasses.replace(pr, states=(pr.states[0], free), cost=cost), MESH).solve(
        guess()
    )
    assert sol.success and sol.state("v")[0] == pytest.approx(
        math.sqrt(16.0 + 2 * A * S1), rel=1e-7
    )


def test_pace_bounds_hold_on_every_interval():
    """pace = (12 s, inf): no interval faster than the whole run in 12 s (3.75 m/s on
    average over each), so the limited stretch no longer binds."""
    mesh = Transcription.placed("s", MESH.mesh_points, pace=(12.0, math.inf))
    sol = CoreSolver(zone_problem(), mesh).solve(guess())
    assert sol.success, sol.message
    paces = np.diff(sol.mesh) / np.diff(mesh.mesh())
    assert paces.min() >= 12.0 - 1e-6 and sol.end_time > 12.0
    assert sol.state("v")[1:].max() < 4.0  # below the limit everywhere


def test_placed_transcription_refusals():
    with pytest.raises(ParameterError, match="mesh_points"):
        Transcription.placed("s", [0.0, 2.0, 1.0])
    with pytest.raises(ParameterError, match="mesh_points"):
        Transcription.placed("s", [0.0, 1.0])
    with pytest.raises(ParameterError, match="nodes"):
        Transcription(mesh_state="s", mesh_points=(0.0, 1.0, 2.0))
    with pytest.raises(ParameterError, match="mesh_points"):
        Transcription(mesh_state="s")
    with pytest.raises(ParameterError, match="grading"):
        dataclasses.replace(MESH, grading=5.0)
    with pytest.raises(ParameterError, match="pace"):
        Transcription.placed("s", [0.0, 1.0, 2.0], pace=(2.0, 1.0))
    with pytest.raises(ParameterError, match=r"pace.*placed"):
        Transcription(pace=(0.0, 1.0))


def test_placed_problem_refusals():
    with pytest.raises(ParameterError, match=r"end_time.value"):
        CoreSolver(zone_problem(end_time=EndTime(value=10.0)), MESH)
    with pytest.raises(ParameterError, match="mesh_state"):
        CoreSolver(zone_problem(), Transcription.placed("x", np.linspace(0, D, 10)))
    pr = zone_problem()
    wrong_start = dataclasses.replace(pr.states[0], start=1.0)
    with pytest.raises(ParameterError, match=r"s.start"):
        CoreSolver(dataclasses.replace(pr, states=(wrong_start, pr.states[1])), MESH)
    short = dataclasses.replace(pr.states[0], upper=40.0)
    with pytest.raises(ParameterError, match=r"s.lower/upper"):
        CoreSolver(dataclasses.replace(pr, states=(short, pr.states[1])), MESH)
    with pytest.raises(ParameterError, match=r"limit.window.*mesh points"):
        CoreSolver(zone_problem(window=(S1 + 0.25, S2)), MESH)
    with pytest.raises(ParameterError, match=r"limit.window.*placed"):
        CoreSolver(zone_problem(), Transcription(nodes=30))
    with pytest.raises(ParameterError, match=r"limit.window"):
        zone_problem(window=(S2, S1))
    one = ca.Function("L", [ca.SX.sym("x", 2), ca.SX.sym("u"), ca.SX.sym("p")], [1.0])
    with pytest.raises(ParameterError, match=r"cost.window.*placed"):
        CoreSolver(
            zone_problem(window=None, cost=Cost(lagrange=one, window=(0.0, 1.0))), Transcription()
        )
    with pytest.raises(ParameterError, match=r"cost.window.*mesh points"):
        CoreSolver(zone_problem(cost=Cost(lagrange=one, window=(0.0, 1.2))), MESH)
    with pytest.raises(ParameterError, match=r"cost.window.*lagrange"):
        Cost(mayer=ca.Function("m", [ca.SX.sym("x", 2), ca.SX.sym("T"), ca.SX.sym("p")], [0]),
             window=(0.0, 1.0))  # fmt: skip
    end = Constraint(function=ca.Function("e", [ca.SX.sym("x", 2), ca.SX.sym("p")], [0]))
    with pytest.raises(ParameterError, match="only a path constraint"):
        zone_problem(end=(dataclasses.replace(end, window=(0.0, 1.0)),))
    with pytest.raises(ParameterError, match=r"slip.rolling_start.*variable"):
        SlipVariable(rolling_start=True, variable=False)
    with pytest.raises(ParameterError, match=r"slip.locked_speed"):
        SlipVariable(locked_speed=-1.0)
    with pytest.raises(ParameterError, match=r"slip.locked_speed.*variable"):
        SlipVariable(locked_speed=1.0, variable=False)
    with pytest.raises(ParameterError, match=r"slip.rolling_start.*fixed"):
        zone_problem(
            states=(*pr.states, State(name="w", scale=10.0, start=0.0)),
            model=ca.Function(
                "pw",
                [x := ca.SX.sym("x", 3), u := ca.SX.sym("u"), _p := ca.SX.sym("p")],
                [ca.vertcat(x[1], u, u)],
            ),
            slip=SlipVariable(wheel="w", speed="v", radius=0.3, vN=0.1, hx=1.0, peak_slip=0.1,
                              margin=None, rolling_start=True),
        )  # fmt: skip
    with pytest.raises(ParameterError, match=r"slip.margin"):
        wheel = zone_problem(
            states=(*pr.states, State(name="w", scale=10.0)),
            model=ca.Function(
                "pw",
                [x := ca.SX.sym("x", 3), u := ca.SX.sym("u"), _p := ca.SX.sym("p")],
                [ca.vertcat(x[1], u, u)],
            ),
            slip=SlipVariable(
                wheel="w", speed="v", radius=0.3, vN=0.1, hx=1.0, peak_slip=0.1, margin=0.1
            ),
        )
        CoreSolver(wheel, MESH)


def test_placed_guess_refusals(zone_solver):
    t = np.linspace(0.0, 10.0, 20)
    back = Guess(t=t, x=np.vstack([D - D * t / 10, np.ones(20)]), u=np.zeros((1, 20)))
    with pytest.raises(ParameterError, match=r"guess.x\[s\].*increase"):
        zone_solver.solve(back)
    short = Guess(t=t, x=np.vstack([30 * t / 10, np.ones(20)]), u=np.zeros((1, 20)))
    with pytest.raises(ParameterError, match=r"guess.x\[s\].*span"):
        zone_solver.solve(short)
