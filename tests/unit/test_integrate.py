"""One entry for the phased problem: ``integrate(problem, method)`` (tmeasy_sym.sim.simulation).

IDAS, the compiled RODAS and the fixed-step schemes take the same
:class:`~tmeasy_sym.sim.phases.PhaseProblem` and give the same kind of run.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tmeasy_sym.codegen.fixed_step import StepOptions, simulate_fixed_step
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.model.batch import quarter_car_sx
from tmeasy_sym.model.functions import car_vector, tire_vector
from tmeasy_sym.model.quarter_car import STATES
from tmeasy_sym.params.layout import TireStructure
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.sim.hill import hill_scenario
from tmeasy_sym.sim.phases import PhaseProblem
from tmeasy_sym.sim.scenario import IntegratorOptions
from tmeasy_sym.sim.simulation import integrate, integrate_phases


def hill_problem(scenario=None) -> PhaseProblem:
    tire, car = paper_tire(), paper_quarter_car()
    scenario = scenario or hill_scenario()
    return PhaseProblem(
        F=quarter_car_sx(TireStructure.of(tire)),
        scenario=scenario,
        x0=np.array(scenario.initial_state(), dtype=float),
        p_tire=tire_vector(tire),
        p_car=car_vector(car),
        options=IntegratorOptions(),
    )


def test_a_fixed_step_through_integrate_is_simulate_fixed_step():
    """The same scheme, steps and held torques as the real-time path: round-off apart;
    and as close to IDAS as the module's figure (5.1e-5 m over the 100 s)."""
    problem, options = hill_problem(), StepOptions()
    run = integrate(problem, options)
    assert run.success, run.message
    assert {s["method"] for s in run.stats} == {"linear_trapezoidal"}
    assert sum(s["nsteps"] for s in run.stats) == round(100.0 / options.step)
    reference = simulate_fixed_step(
        problem.scenario, tire=paper_tire(), car=paper_quarter_car(), options=options
    )
    every = round(problem.scenario.output_step / options.step)
    X = np.vstack([reference.states[name] for name in STATES])[:, ::every]
    np.testing.assert_allclose(run.t, reference.t[::every], rtol=0, atol=1e-12)
    np.testing.assert_allclose(run.X, X, rtol=0, atol=1e-11)
    idas = integrate(problem, "idas")
    assert np.max(np.abs(run.X[0] - idas.X[0])) < 1e-4


def test_idas_through_integrate_is_integrate_phases():
    problem = hill_problem(dataclasses.replace(hill_scenario(), output_step=0.05))
    run, direct = integrate(problem, "idas"), integrate_phases(problem)
    np.testing.assert_array_equal(run.X, direct.X)
    assert {s["method"] for s in run.stats} == {"idas"}


def test_an_unstable_fixed_step_fails_and_names_the_phase():
    """Explicit Euler at h = 50 ms: |1 + h*lambda| > 1 on the brake mode (-417 1/s)."""
    problem = hill_problem(dataclasses.replace(hill_scenario(), output_step=0.05))
    run = integrate(problem, StepOptions(scheme="explicit_euler", step=0.05))
    assert not run.success
    assert "explicit_euler" in run.message and "not finite" in run.message
    assert "brake and hold" in run.message
    assert np.all(np.isfinite(run.X))


def test_an_unknown_method_is_an_error():
    with pytest.raises(ParameterError, match=r"method.*rk45.*StepOptions"):
        integrate(hill_problem(), "rk45")
