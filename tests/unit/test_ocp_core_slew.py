"""Control(slew=...): the steps of a piecewise-constant control limited by its slew rate.

The most distance in T = 2 s from rest, s'' = a, |a| <= 1, a from 0 at a slew
rate J: the optimum steps a up as fast as allowed, a_k = min(1, J*h*(k + 1)) on a
uniform mesh of width h (each step J*h), then holds it; its distance is the sum
over the intervals of the exact motion under the piecewise-constant a.
"""

from __future__ import annotations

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
from tmeasy_sym.errors import ParameterError

T, N = 2.0, 20


def problem(slew, start=0.0) -> OptimalControlProblem:
    x, u, p = ca.SX.sym("x", 2), ca.SX.sym("u"), ca.SX.sym("p")
    model = ca.Function("di", [x, u, p], [ca.vertcat(x[1], u)], ["x", "u", "p"], ["xdot"])
    Tm = ca.SX.sym("T")
    return OptimalControlProblem(
        model=model,
        states=(State(name="s", scale=2.0, start=0.0), State(name="v", scale=2.0, start=0.0)),
        controls=(Control(name="a", lower=-1.0, upper=1.0, slew=slew, start=start),),
        parameters=("J",),
        values=(2.0,),
        end_time=EndTime(value=T),
        cost=Cost(mayer=ca.Function("d", [x, Tm, p], [-x[0]]), scale=2.0),
        name="slewed",
    )


def exact_distance(a: np.ndarray, h: float) -> float:
    s = v = 0.0
    for ak in a:
        s, v = s + v * h + 0.5 * ak * h * h, v + ak * h
    return s


@pytest.mark.parametrize("J", [2.0, 4.0])  # slew as a parameter: one build for both
def test_slew_limit_steps_the_control_up_at_its_rate(J):
    solver = _solver()
    t = np.linspace(0.0, T, 5)
    sol = solver.solve(Guess(t=t, x=np.zeros((2, 5)), u=np.zeros((1, 5))), P=[J])
    assert sol.success, sol.message
    h = T / N
    expected = np.minimum(1.0, J * h * (np.arange(N) + 1))
    assert np.allclose(sol.rates[0], expected, atol=1e-6)
    assert sol.state("s")[-1] == pytest.approx(exact_distance(expected, h), rel=1e-7)


_SOLVERS: dict = {}


def _solver() -> CoreSolver:
    if "s" not in _SOLVERS:
        _SOLVERS["s"] = CoreSolver(problem("J"), Transcription(nodes=N))
    return _SOLVERS["s"]


def test_without_a_start_the_first_step_is_free():
    sol = CoreSolver(problem(2.0, start=None), Transcription(nodes=N)).solve(
        Guess(t=np.array([0.0, T]), x=np.zeros((2, 2)), u=np.zeros((1, 2)))
    )
    assert sol.success and np.allclose(sol.rates[0], 1.0, atol=1e-6)  # full from the start
    assert sol.state("s")[-1] == pytest.approx(T**2 / 2, rel=1e-7)


def test_slew_refusals():
    with pytest.raises(ParameterError, match=r"a\.slew.*rate"):
        Control(name="a", lower=-1.0, upper=1.0, rate=1.0, slew=2.0)
    with pytest.raises(ParameterError, match=r"a\.slew"):
        Control(name="a", lower=-1.0, upper=1.0, slew=-2.0)
    with pytest.raises(ParameterError, match="must name a parameter"):
        problem("K")
