"""The quarter car's stop described on the core gives the braking NLP's distances."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ocp.core import CoreSolver, SolverOptions
from ocp.problems.braking.on_core import braking_ocp, core_guess, core_transcription
from ocp.problems.braking.problem import BrakingProblem, parameter_vector
from ocp.problems.braking.solve import BrakingSolver
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire


@pytest.mark.parametrize(
    "kw",
    [
        {"v0": 20.0},
        {"v0": 5.0, "slope_deg": -10.0},
        {"v0": 20.0, "rate": 20_000.0},
        {"v0": 1.0, "rate": 20_000.0},  # a short stop: the slip free at every point
        {"v0": 40.0, "TBmax": 300.0},  # the brake binds
    ],
)
def test_the_core_stops_where_the_braking_nlp_stops(kw):
    tire, car = paper_tire(), paper_quarter_car()
    problem = BrakingProblem(**kw)
    own = BrakingSolver(tire, rate_limited=problem.rate_limited).solve(problem, tire=tire, car=car)
    core = CoreSolver(braking_ocp(problem, tire, car), core_transcription(), SolverOptions())
    sol = core.solve(core_guess(problem, tire, car))
    assert own.success and sol.success, (own.status, sol.status)
    assert sol.state("x")[-1] == pytest.approx(own.stopping_distance_m, rel=1e-6)
    assert sol.state("v")[-1] == 0.0 and sol.state("Omega")[-1] == 0.0
    assert sol.iterations <= 2 * own.iterations + 10
    assert np.all(sol.control("TB") <= 1e-6) and np.all(sol.control("TB") >= -problem.TBmax - 1e-6)


def test_the_core_problem_takes_the_braking_parameters():
    """Its parameters are the braking NLP's P, by name; the scales follow v0."""
    tire, car = paper_tire(), paper_quarter_car()
    problem = braking_ocp(BrakingProblem(v0=20.0), tire, car)
    assert problem.parameters[:4] == ("v0", "alpha", "TBmax", "rate")
    P = problem.parameter_vector(v0=10.0)
    assert problem.value(problem.states[1].scale, P) == 10.0
    x20 = problem.value(problem.states[0].scale, problem.values)
    assert problem.value(problem.states[0].scale, P) == pytest.approx(x20 / 4, rel=1e-12)


def test_one_core_solver_serves_every_case_of_a_structure():
    """Built once (at 20 m/s on the flat), solved at other speeds, slopes, capacities and
    road friction through P alone, as one BrakingSolver is."""
    tire, car = paper_tire(), paper_quarter_car()
    own = BrakingSolver(tire)
    core = CoreSolver(braking_ocp(BrakingProblem(), tire, car), core_transcription())
    cases = [
        ({"v0": 10.0}, tire),
        ({"v0": 30.0, "slope_deg": 10.0}, tire),
        ({"v0": 20.0, "TBmax": 800.0}, tire),
        ({"v0": 20.0}, dataclasses.replace(tire, mu=0.8)),
    ]
    for kw, t in cases:
        problem = BrakingProblem(**kw)
        r = own.solve(problem, tire=t, car=car)
        sol = core.solve(core_guess(problem, t, car), P=parameter_vector(problem, t, car))
        assert r.success and sol.success, (kw, r.status, sol.status)
        assert sol.state("x")[-1] == pytest.approx(r.stopping_distance_m, rel=1e-6), kw
