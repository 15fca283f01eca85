"""Algebraic states in the core (an index-1 DAE model): known optima, the ODE form, checks."""

from __future__ import annotations

import contextlib
import io
import math
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from ocp.core import (
    Control,
    CoreSolver,
    Cost,
    EndTime,
    Guess,
    OptimalControlProblem,
    SlipVariable,
    SolverOptions,
    State,
    Transcription,
    model_function,
)
from ocp.verify import replay
from tmeasy_sym.errors import ParameterError

#: Mass [kg], drag coefficient [N s^2/m^2], largest force [N] of the point mass with drag.
M, C, F_MAX = 1.0, 0.5, 1.0


def drag_model(dae: bool) -> ca.Function:
    """s' = v, v' = a with m*a = F - c*v^2: as an ODE, or with a as an algebraic state."""
    x, u, p = ca.SX.sym("x", 2), ca.SX.sym("u"), ca.SX.sym("p", 2)
    m, c = p[0], p[1]
    if not dae:
        ode = ca.vertcat(x[1], (u - c * x[1] ** 2) / m)
        return ca.Function("drag", [x, u, p], [ode], ["x", "u", "p"], ["xdot"])
    z = ca.SX.sym("z")
    ode, alg = ca.vertcat(x[1], z), z - (u - c * x[1] ** 2) / m  # alg in the unit of a
    return ca.Function("drag", [x, z, u, p], [ode, alg], ["x", "z", "u", "p"], ["xdot", "alg"])


def drag_problem(dae: bool, T: float = 2.0, **changes) -> OptimalControlProblem:
    """The largest distance in T from rest with |F| <= F_MAX."""
    X, Tm, p = ca.SX.sym("X", 2), ca.SX.sym("T"), ca.SX.sym("p", 2)
    fields = dict(
        model=drag_model(dae),
        states=(
            State(name="s", scale=T**2, start=0.0, unit="m"),
            State(name="v", scale=T, start=0.0, unit="m/s"),
        ),
        controls=(Control(name="F", lower=-F_MAX, upper=F_MAX, unit="N"),),
        parameters=("m", "c"),
        values=(M, C),
        end_time=EndTime(value=T),
        cost=Cost(mayer=ca.Function("d", [X, Tm, p], [-X[0]]), scale=T**2 / 2),
        algebraic=(State(name="a", scale=1.0, unit="m/s^2"),) if dae else (),
        name="drag_dae" if dae else "drag",
    )
    fields.update(changes)
    return OptimalControlProblem(**fields)


def closed_form(t):
    """Full force from rest: v = vt*tanh(k t), s = (m/c)*ln(cosh(k t)), k = sqrt(F c)/m."""
    k, vt = math.sqrt(F_MAX * C) / M, math.sqrt(F_MAX / C)
    return (M / C) * np.log(np.cosh(k * t)), vt * np.tanh(k * t)


def rest_guess(T: float, dae: bool) -> Guess:
    t = np.linspace(0.0, T, 11)
    x = np.vstack([0.25 * t**2, 0.5 * t])
    return Guess(t=t, x=x, u=np.zeros((1, 11)), z=np.full((1, 11), 0.5) if dae else None)


def test_dae_point_mass_with_drag_reaches_the_closed_form():
    """The DAE's optimum is full force throughout; s(T), v(T) and a(t) as in closed form."""
    problem = drag_problem(dae=True)
    sol = CoreSolver(problem, Transcription(nodes=20)).solve(rest_guess(2.0, True))
    assert sol.success, sol.message
    s, v = closed_form(sol.t)
    assert sol.state("s")[-1] == pytest.approx(s[-1], rel=1e-7)
    assert np.allclose(sol.state("v"), v, atol=1e-7)
    # the algebraic state at every point, t = 0 included (the start's consistency rows)
    assert np.allclose(sol.state("a"), (F_MAX - C * v**2) / M, atol=1e-7)
    assert sol.z.shape == (1, sol.t.size) and sol.algebraic_names == ("a",)
    assert np.allclose(sol.control("F"), F_MAX, atol=1e-6)


def test_dae_and_ode_forms_give_one_optimum():
    """The same physics written with and without the algebraic state: the same answer."""
    guess = {dae: rest_guess(2.0, dae) for dae in (False, True)}
    sols = {
        dae: CoreSolver(drag_problem(dae), Transcription(nodes=12)).solve(guess[dae])
        for dae in (False, True)
    }
    assert all(s.success for s in sols.values())
    assert sols[True].state("s")[-1] == pytest.approx(sols[False].state("s")[-1], rel=1e-9)
    assert np.allclose(sols[True].x, sols[False].x, atol=1e-8)
    # the ODE's solution has no algebraic rows
    assert sols[False].z.shape == (0, sols[False].t.size)


@pytest.mark.parametrize("derivatives", ["structured", "expanded"])
def test_a_rate_limited_control_beside_an_algebraic_state(derivatives):
    """The rated control's value is a transcribed state too, before the algebraic rows:
    with |dF/dt| <= 4 N/s from F(0) = 0 both forms give one optimum again."""
    options = SolverOptions(jit=False, derivatives=derivatives)
    rated = (Control(name="F", lower=-F_MAX, upper=F_MAX, rate=4.0, start=0.0),)
    sols = [
        CoreSolver(drag_problem(dae, controls=rated), Transcription(nodes=16), options).solve(
            rest_guess(2.0, dae)
        )
        for dae in (False, True)
    ]
    assert all(s.success for s in sols)
    assert sols[1].state("s")[-1] == pytest.approx(sols[0].state("s")[-1], rel=1e-9)
    assert sols[1].state("s")[-1] < closed_form(np.array([2.0]))[0][0]  # the ramp costs
    F = sols[1].control("F")
    assert np.allclose(sols[1].state("a"), (F - C * sols[1].state("v") ** 2) / M, atol=1e-7)


def test_dae_replay_integrates_the_algebraic_state_with_idas():
    problem = drag_problem(dae=True)
    sol = CoreSolver(problem, Transcription(nodes=20)).solve(rest_guess(2.0, True))
    rep = replay(problem, sol)
    s, _ = closed_form(np.array([2.0]))
    assert rep.end[0] == pytest.approx(s[0], rel=1e-7)
    assert rep.defect < 1e-6
    # the open loop's algebraic state, t = 0 included: a = (F - c v^2)/m on the closed form
    _, v = closed_form(rep.t)
    assert rep.z.shape == (1, rep.t.size)
    assert np.allclose(rep.z[0], (F_MAX - C * v**2) / M, atol=1e-6)
    ode = drag_problem(dae=False)
    rep_ode = replay(ode, CoreSolver(ode, Transcription(nodes=4)).solve(rest_guess(2.0, False)))
    assert rep_ode.z.shape == (0, rep_ode.t.size)


def test_an_algebraic_bound_binds():
    """a <= 0.3 m/s^2 at the collocation points: the force backs off to hold it (F = m*a
    + c*v^2 <= 0.48 N, within F_MAX).  With F constant on an interval, a falls along it
    as the drag grows, so v(T) falls short of 0.3*T by a first-order mesh error: half
    as much on twice the mesh."""
    problem = drag_problem(dae=True, algebraic=(State(name="a", scale=1.0, upper=0.3),))
    short = []
    for nodes in (20, 40):
        sol = CoreSolver(problem, Transcription(nodes=nodes)).solve(rest_guess(2.0, True))
        assert sol.success, sol.message
        assert np.max(sol.state("a")) == pytest.approx(0.3, abs=1e-6)  # active, and kept
        short.append(0.3 * 2.0 - sol.state("v")[-1])
    assert 0 < short[1] < 5e-3
    assert short[0] / short[1] == pytest.approx(2.0, rel=0.05)


def test_model_function_maps_a_dae():
    """A named Function with a z input and an alg output becomes (x, z, u, p)."""
    x, z, F, pm = ca.SX.sym("state", 2), ca.SX.sym("acc"), ca.SX.sym("F"), ca.SX.sym("pm", 2)
    f = ca.Function(
        "named",
        [x, z, F, pm],
        [ca.vertcat(x[1], z), z - (F - pm[1] * x[1] ** 2) / pm[0], x[1] * F],
        ["state", "acc", "F", "pm"],
        ["ode", "res", "power"],
    )
    model, names = model_function(
        f,
        state="state",
        algebraic="acc",
        derivative="ode",
        residual="res",
        controls=["F"],
        parameters={"pm": ["m", "c"]},
        outputs=["power"],
    )
    assert names == ("m", "c")
    assert model.name_in() == ["x", "z", "u", "p"]
    assert model.name_out() == ["xdot", "alg", "power"]
    problem = drag_problem(dae=True, model=model)
    assert problem.outputs == ("power",)
    sol = CoreSolver(problem, Transcription(nodes=12)).solve(rest_guess(2.0, True))
    assert sol.state("s")[-1] == pytest.approx(closed_form(np.array([2.0]))[0][0], rel=1e-6)
    with pytest.raises(ParameterError, match="algebraic and residual go together"):
        model_function(f, state="state", algebraic="acc", derivative="ode", controls=["F"],
                       parameters={"pm": ["m", "c"]})  # fmt: skip


def test_model_function_maps_the_entries_of_a_vector_control_input():
    """controls={"u": [...]}: a name makes an entry a control, a number holds it there."""
    x, u, pm = ca.SX.sym("state", 2), ca.SX.sym("u", 3), ca.SX.sym("pm")
    f = ca.Function("vec", [x, u, pm], [ca.vertcat(x[1], u[0] + 10 * u[1] + 100 * u[2])],
                    ["state", "u", "pm"], ["ode"])  # fmt: skip
    model, names = model_function(
        f, state="state", derivative="ode", controls={"u": ["F", 0.25, "G"]},
        parameters={"pm": ["m"]},
    )  # fmt: skip
    assert names == ("m",) and model.numel_in(1) == 2
    xdot = np.array(model([0.0, 1.0], [2.0, 3.0], [1.0])).ravel()
    np.testing.assert_allclose(xdot, [1.0, 2.0 + 2.5 + 300.0])
    args = dict(state="state", derivative="ode", parameters={"pm": ["m"]})
    with pytest.raises(ParameterError, match=r"controls\['u'\].*3 entries"):
        model_function(f, controls={"u": ["F", 0.0]}, **args)
    with pytest.raises(ParameterError, match="a control's name or a number"):
        model_function(f, controls={"u": ["F", None, "G"]}, **args)
    with pytest.raises(ParameterError, match="must be finite"):
        model_function(f, controls={"u": ["F", math.inf, "G"]}, **args)
    with pytest.raises(ParameterError, match="control names must be distinct"):
        model_function(f, controls={"u": ["F", 0.0, "F"]}, **args)
    with pytest.raises(ParameterError, match="name a vector input's entries"):
        model_function(f, controls=["u"], **args)


def test_bad_dae_descriptions_name_the_field():
    with pytest.raises(ParameterError, match=r"model.*\(x, z, u, p\)"):
        drag_problem(dae=False, algebraic=(State(name="a"),))  # an ODE model given z
    with pytest.raises(ParameterError, match=r"model.*\(x, u, p\)"):
        drag_problem(dae=True, algebraic=())  # a DAE model without its algebraic states
    with pytest.raises(ParameterError, match=r"a\.start"):
        drag_problem(dae=True, algebraic=(State(name="a", start=0.0),))
    with pytest.raises(ParameterError, match=r"a\.end"):
        drag_problem(dae=True, algebraic=(State(name="a", end=0.0),))
    with pytest.raises(ParameterError, match="must be distinct"):
        drag_problem(dae=True, algebraic=(State(name="v"),))
    with pytest.raises(ParameterError, match=r"a\.scale"):
        drag_problem(dae=True, algebraic=(State(name="a", scale="m"),), values=(-1.0, C))
    slip = SlipVariable(wheel="v", speed="v", radius=0.3, vN=0.1, hx=1.0, peak_slip=0.1)
    with pytest.raises(ParameterError, match=r"slip\.speed.*no slip's wheel"):
        drag_problem(dae=True, slip=slip)
    solver = CoreSolver(drag_problem(dae=True), Transcription(nodes=4))
    bad = Guess(t=np.array([0.0, 2.0]), x=np.zeros((2, 2)), u=np.zeros((1, 2)),
                z=np.zeros((2, 2)))  # fmt: skip
    with pytest.raises(ParameterError, match=r"guess\.z"):
        solver.solve(bad)
    ode = CoreSolver(drag_problem(dae=False), Transcription(nodes=4))
    with pytest.raises(ParameterError, match="has no algebraic states"):
        ode.solve(rest_guess(2.0, dae=True))  # a z for a model without one


def docs_example(heading: str = "A model with algebraic states") -> dict:
    """Run the first code block of the section ``heading`` of docs/own_ocp.md (default the
    two-track example, "A model with algebraic states")."""
    page = (Path(__file__).resolve().parents[2] / "docs" / "own_ocp.md").read_text()
    section = page.split(f"### {heading}\n", 1)[1]
    code = section.split("```python\n", 1)[1].split("```", 1)[0]
    namespace: dict = {}
    with contextlib.redirect_stdout(io.StringIO()):
        exec(compile(code, "docs/own_ocp.md", "exec"), namespace)
    return namespace


def test_the_two_track_dae_on_the_core_is_the_simulated_vehicle():
    """tmeasy_sym's two-track vehicle (its load transfer a DAE: z = (ax, ay)) in an OCP of
    one's own, the docs' example: the most lateral offset in 1 s from 20 m/s, steering
    only (|delta| <= 0.05 rad, no torques).  The optimum steers fully throughout, and its
    Y(T) is that of IDAS simulating the same DAE with the steer held; the replay agrees."""
    ns = docs_example()
    sol, problem, model = ns["solution"], ns["problem"], ns["model"]
    assert sol.success, sol.message
    assert np.allclose(sol.control("delta"), 0.05, atol=1e-6)
    x, z = ca.SX.sym("x", model.numel_in(0)), ca.SX.sym("z", 2)
    delta, p = ca.SX.sym("delta"), ca.SX.sym("p", model.numel_in(3))
    ode, alg = model(x, z, delta, p)
    dae = {"x": x, "z": z, "p": ca.vertcat(delta, p), "ode": ode, "alg": alg}
    held = ca.integrator("held", "idas", dae, 0.0, ns["T"], {"reltol": 1e-10, "abstol": 1e-10})
    P = np.r_[0.05, problem.values]
    Y_held = float(held(x0=ns["start"], z0=[0.0, 0.0], p=P)["xf"][1])
    assert sol.state("Y")[-1] == pytest.approx(Y_held, rel=1e-5)
    assert sol.state("ay")[-1] > 3.0  # the vehicle turns: its algebraic lateral acceleration
    rep = replay(problem, sol)
    assert rep.end[1] == pytest.approx(Y_held, rel=1e-5)
    assert rep.defect < 1e-2
