"""Problem values that follow the parameters (ocp.core.quantity): one solver, a sweep of p."""

from __future__ import annotations

import dataclasses
import math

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
    State,
    Transcription,
)
from ocp.drive import drive
from ocp.verify import replay
from tmeasy_sym.errors import ParameterError


def _model():
    x, u, p = ca.SX.sym("x", 2), ca.SX.sym("u"), ca.SX.sym("p", 1)
    return ca.Function("di", [x, u, p], [ca.vertcat(x[1], u)], ["x", "u", "p"], ["xdot"])


def min_time(D: float = 4.0, control=None, **state_changes) -> OptimalControlProblem:
    """x'' = u, |u| <= 1, from rest to rest at the distance p[0] = D: T* = 2*sqrt(D)."""
    X, Tm, p = ca.SX.sym("X", 2), ca.SX.sym("T"), ca.SX.sym("p", 1)
    root = ca.Function("root_D", [p], [ca.sqrt(p[0])])
    s = {"name": "s", "scale": "D", "start": 0.0, "end": "D", **state_changes}
    return OptimalControlProblem(
        model=_model(),
        states=(State(**s), State(name="v", scale=root, start=0.0, end=0.0)),
        controls=(control or Control(name="u", lower=-1.0, upper=1.0),),
        parameters=("D",),
        values=(D,),
        end_time=EndTime(guess=5.0, lower=0.01, upper=100.0, scale=root),
        cost=Cost(mayer=ca.Function("T", [X, Tm, p], [Tm]), scale=4.0),
        name="min_time",
    )


def guess(T: float, D: float) -> Guess:
    t = np.linspace(0.0, T, 11)
    return Guess(t=t, x=np.vstack([D * t / T, np.full_like(t, D / T)]), u=np.zeros((1, 11)))


def test_one_solver_follows_the_distance_its_parameters_give():
    """T* = 2*sqrt(D) at D = 4, 9 and 0.25 from one built NLP.  With s scaled by D and v
    and T by sqrt(D) the scaled problem does not depend on D: the NLP's variables come
    out the same at every D."""
    solver = CoreSolver(min_time(), Transcription(nodes=20))
    scaled = []
    for D in (4.0, 9.0, 0.25):
        T = 2.0 * math.sqrt(D)
        sol = solver.solve(guess(1.25 * T, D), P=[D])
        assert sol.success, (D, sol.message)
        assert sol.end_time == pytest.approx(T, rel=1e-6)
        assert sol.state("s")[-1] == pytest.approx(D, rel=1e-9)
        assert replay(min_time(D), sol).end[0] == pytest.approx(D, rel=1e-5)
        scaled.append(sol.w)
    assert np.allclose(scaled[1], scaled[0], atol=1e-6)
    assert np.allclose(scaled[2], scaled[0], atol=1e-6)


def test_numbers_and_parameters_give_the_same_answer():
    """A problem of numbers only keeps its scales as the NLP's constants; at the default
    values it solves as the one whose scales follow p."""
    problem = min_time(scale=4.0, end=4.0)
    fixed = OptimalControlProblem(
        **{
            **{f: getattr(problem, f) for f in ("model", "controls", "parameters", "values")},
            "states": (problem.states[0], State(name="v", scale=2.0, start=0.0, end=0.0)),
            "end_time": EndTime(guess=5.0, lower=0.01, upper=100.0, scale=2.0),
            "cost": problem.cost,
        }
    )
    built = CoreSolver(fixed, Transcription(nodes=20))
    assert isinstance(built.scaled.state_scales(ca.SX.sym("p", 1)), ca.DM)
    a = built.solve(guess(5.0, 4.0))
    b = CoreSolver(min_time(), Transcription(nodes=20)).solve(guess(5.0, 4.0))
    assert a.success and b.success
    assert a.end_time == pytest.approx(b.end_time, rel=1e-9)
    assert a.iterations == b.iterations


def test_a_fixed_end_time_from_the_parameters():
    """Max distance in T = p[0] from rest: T^2/2, one solver for T = 2 and 3."""
    X, Tm, p = ca.SX.sym("X", 2), ca.SX.sym("T"), ca.SX.sym("p", 1)
    square = ca.Function("T2", [p], [p[0] ** 2])
    problem = OptimalControlProblem(
        model=_model(),
        states=(State(name="s", scale=square, start=0.0), State(name="v", scale="T", start=0.0)),
        controls=(Control(name="u", lower=-1.0, upper=1.0),),
        parameters=("T",),
        values=(2.0,),
        end_time=EndTime(value="T"),
        cost=Cost(mayer=ca.Function("d", [X, Tm, p], [-X[0] / p[0] ** 2])),
        name="max_distance",
    )
    solver = CoreSolver(problem, Transcription(nodes=20))
    for T in (2.0, 3.0):
        t = np.linspace(0.0, T, 5)
        sol = solver.solve(Guess(t=t, x=np.vstack([t**2 / 2, t]), u=np.ones((1, 5))), P=[T])
        assert sol.success, sol.message
        assert sol.end_time == T
        # u at its bound, which IPOPT relaxes by 1e-8
        assert sol.state("s")[-1] == pytest.approx(T**2 / 2, rel=1e-6)


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: min_time(scale="d"), r"s\.scale.*must name a parameter"),
        (lambda: min_time(scale=[1.0]), r"s\.scale.*a number, the name of a parameter"),
        (lambda: min_time(scale="1x"), r"s\.scale.*identifier"),
        (lambda: min_time(lower=math.nan), r"s\.lower.*real number"),
        (lambda: min_time(end=math.inf), r"s\.end.*finite"),
        (
            lambda: min_time(scale=ca.Function("f", [ca.SX.sym("p", 2)], [1.0])),
            r"s\.scale.*input must be p \(1 entries\)",
        ),
        (lambda: min_time(D=-1.0), r"s\.scale.*> 0 at the default values"),
        (lambda: min_time(lower="D", upper=0.0), r"s\.lower.*<= upper.*default values"),
    ],
)
def test_bad_quantities_name_field_value_and_rule(make, match):
    with pytest.raises(ParameterError, match=match):
        make()


def test_a_solve_checks_its_parameters_against_the_rules():
    solver = CoreSolver(min_time(), Transcription(nodes=10))
    with pytest.raises(ParameterError, match=r"s\.scale.*> 0 at the solve's parameters"):
        solver.solve(guess(5.0, 4.0), P=[0.0])


def _amax_problem(rate=None, start=None) -> OptimalControlProblem:
    """x'' = u, |u| <= a = p[0], 4 m from rest to rest: T* = 2*sqrt(4/a)."""
    X, Tm, p = ca.SX.sym("X", 2), ca.SX.sym("T"), ca.SX.sym("p", 1)
    minus = ca.Function("minus_a", [p], [-p[0]])
    return OptimalControlProblem(
        model=_model(),
        states=(
            State(name="s", scale=4.0, start=0.0, end=4.0),
            State(
                name="v", scale=ca.Function("v", [p], [ca.sqrt(4.0 * p[0])]), start=0.0, end=0.0
            ),
        ),
        controls=(Control(name="u", lower=minus, upper="a", rate=rate, start=start),),
        parameters=("a",),
        values=(1.0,),
        end_time=EndTime(
            guess=5.0, lower=0.01, upper=100.0, scale=ca.Function("t", [p], [ca.sqrt(4.0 / p[0])])
        ),
        cost=Cost(mayer=ca.Function("T", [X, Tm, p], [Tm]), scale=4.0),
        name="min_time_a",
    )


def test_control_bounds_follow_the_parameters():
    """|u| <= a from the parameters: T* = 4/sqrt(a) at a = 1 and 4, one solver; the scaled
    control (u/a) is the same bang-bang at both."""
    solver = CoreSolver(_amax_problem(), Transcription(nodes=20))
    scaled = []
    for a in (1.0, 4.0):
        T = 4.0 / math.sqrt(a)
        sol = solver.solve(guess(1.25 * T, 4.0), P=[a])
        assert sol.success, sol.message
        assert sol.end_time == pytest.approx(T, rel=1e-6)
        assert np.abs(sol.rates).max() == pytest.approx(a, rel=1e-6)
        scaled.append(sol.w)
    assert np.allclose(scaled[1], scaled[0], atol=1e-6)


def test_a_rate_limit_from_the_parameters():
    """A rate-limited u with its rate and its bounds from p: |du/dt| <= 10*a."""
    rate = ca.Function("rate", [p := ca.SX.sym("p", 1)], [10.0 * p[0]])
    solver = CoreSolver(_amax_problem(rate=rate, start=0.0), Transcription(nodes=30))
    for a in (1.0, 4.0):
        sol = solver.solve(guess(5.0 / math.sqrt(a), 4.0), P=[a])
        assert sol.success, sol.message
        assert np.abs(sol.rates).max() <= 10.0 * a * (1 + 1e-6)
        assert np.abs(sol.control("u")).max() <= a * (1 + 1e-6)
        assert sol.end_time > 4.0 / math.sqrt(a)  # the ramps cost time


def test_control_quantities_are_checked_at_each_solve():
    """u >= D - 5 from the parameters: fine at D = 4, above the upper bound 1 at D = 9."""
    lower = ca.Function("lower", [p := ca.SX.sym("p", 1)], [p[0] - 5.0])
    solver = CoreSolver(min_time(control=Control(name="u", lower=lower, upper=1.0)))
    assert solver.solve(guess(5.0, 4.0)).success
    with pytest.raises(ParameterError, match=r"u\.lower = 4.*finite and < upper.*solve's"):
        solver.solve(guess(5.0, 4.0), P=[9.0])


def test_a_start_outside_the_bounds_at_p_is_refused():
    problem = _amax_problem(rate=5.0, start=0.5)
    solver = CoreSolver(problem, Transcription(nodes=10))
    with pytest.raises(ParameterError, match=r"u\.start.*must lie in \[-0\.25, 0\.25\]"):
        solver.solve(guess(5.0, 4.0), P=[0.25])


def test_the_scale_of_a_control_that_follows_p_needs_p():
    """Without a scale of its own, a control whose bound follows p has the bound's
    magnitude at p as its scale; a given scale (a number or a name) is used instead."""
    control = _amax_problem().controls[0]
    assert control.scale is None and control.follows
    assert float(control.scale_at(("a",), ca.DM([3.0]))) == 3.0
    fixed = dataclasses.replace(control, scale=0.5)
    assert not fixed.follows and fixed.scale_at(("a",), ca.DM([3.0])) == 0.5
    named = dataclasses.replace(control, scale="a")
    assert named.follows and float(named.scale_at(("a",), ca.DM([2.0]))) == 2.0


def test_drive_sweeps_the_parameters_on_the_solvers_it_built():
    """drive(P=..., solvers=...): each mesh's NLP built once for the whole sweep."""
    problem, solvers = min_time(), {}
    meshes = [Transcription(nodes=10), Transcription(nodes=20)]
    built = None
    for D in (4.0, 9.0):

        def assess(sol, rep, D=D):
            return sol.end_time, abs(float(rep.end[0]) - D) / D

        T = 2.0 * math.sqrt(D)
        result = drive(
            problem,
            starts={"linear": guess(1.25 * T, D)},
            meshes=meshes,
            assess=assess,
            tolerance=1e-3,
            P=[D],
            solvers=solvers,
        )
        assert result.success, result.message
        assert result.value == pytest.approx(T, rel=1e-6)
        assert result.solution.P.tolist() == [D]
        if built is None:
            built = {tr: id(s) for tr, s in solvers.items()}
        assert {tr: id(s) for tr, s in solvers.items()} == built
    other = {meshes[0]: CoreSolver(min_time(scale=4.0), meshes[0])}
    with pytest.raises(ParameterError, match=r"solvers.*this problem"):
        drive(problem, starts={"linear": guess(5.0, 4.0)}, meshes=meshes[:1],
              assess=lambda sol, rep: (sol.end_time, 0.0), solvers=other)  # fmt: skip
