"""The paper's hill maneuver with the rolling resistance torque on the wheel.

The torque vanishes at stand-still (docs/model/moments.md#rolling-resistance):
the held car creeps exactly as without it, and the wheel stays locked.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from tmeasy_sym.errors import ParameterError
from tmeasy_sym.model.functions import car_vector, quarter_car_function, tire_vector
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.sim.hill import hill_scenario
from tmeasy_sym.sim.phases import PhaseProblem
from tmeasy_sym.sim.scenario import IntegratorOptions
from tmeasy_sym.sim.simulation import integrate_phases

F_R = 0.015  # Chrono's HMMWV coefficient, on the paper's tire


def hold(rolling: bool):
    tire, car, scenario = replace(paper_tire(), fR=F_R), paper_quarter_car(), hill_scenario()
    F = quarter_car_function(tire, "SX", None, rolling)
    x0 = np.array(scenario.initial_state(), dtype=float)
    problem = PhaseProblem(
        F=F,
        scenario=scenario,
        x0=x0,
        p_tire=tire_vector(tire),
        p_car=car_vector(car),
        options=IntegratorOptions(),
    )
    run = integrate_phases(problem)
    assert run.success, run.message
    window = (run.t >= 30.0) & (run.t <= 95.0)  # braked and at rest
    t, x, Omega = run.t[window], run.X[0][window], run.X[2][window]
    return (x[-1] - x[0]) / (t[-1] - t[0]), np.max(np.abs(Omega)), run


def test_rolling_resistance_adds_no_creep_on_the_hill() -> None:
    creep_off, _, off = hold(False)
    creep_on, omega_on, on = hold(True)
    assert creep_on < 0  # the held car creeps downhill, as the paper's
    assert abs(creep_on) <= abs(creep_off) * (1 + 1e-9)
    assert creep_on == pytest.approx(creep_off, rel=1e-9)
    assert omega_on < 1e-9  # the wheel stays locked: no oscillation
    # while rolling it does act: the car stops lower on the hill (up the slope is +x)
    assert on.X[0][-1] < off.X[0][-1]


def test_rolling_resistance_torque_vanishes_at_standstill() -> None:
    tire, car = replace(paper_tire(), fR=F_R), paper_quarter_car()
    p_tire, p_car = tire_vector(tire), car_vector(car)
    off, on = (quarter_car_function(tire, "SX", None, r) for r in (False, True))
    state = [0.0, -0.001, 0.0, 0.003]  # Omega = 0
    assert np.array_equal(
        np.array(on(state, 0, 2000, 0.26, p_tire, p_car)[0]),
        np.array(off(state, 0, 2000, 0.26, p_tire, p_car)[0]),
    )
    rolling = [0.0, 10.0, 10.0 / car.r, 0.0]  # free rolling: My = -fR*Fz*r
    d_on = np.array(on(rolling, 0, 0, 0.0, p_tire, p_car)[0]).ravel()
    d_off = np.array(off(rolling, 0, 0, 0.0, p_tire, p_car)[0]).ravel()
    My = -F_R * car.m * car.g * car.r
    assert d_on[2] - d_off[2] == pytest.approx(My / car.Theta, rel=1e-12)


def test_rolling_resistance_needs_the_coefficient() -> None:
    with pytest.raises(ParameterError, match="fR"):
        quarter_car_function(paper_tire(), "SX", None, True)


def test_torque_driven_car_takes_the_rolling_resistance_too() -> None:
    from tmeasy_sym.model.functions import quarter_car_torque_function

    tire, car = replace(paper_tire(), fR=F_R), paper_quarter_car()
    p_tire, p_car = tire_vector(tire), car_vector(car)
    off, on = (quarter_car_torque_function(tire, "SX", None, r) for r in (False, True))
    rolling = [0.0, 10.0, 10.0 / car.r, 0.0]
    d_on = np.array(on(rolling, 0, -100, 0.0, p_tire, p_car)[0]).ravel()
    d_off = np.array(off(rolling, 0, -100, 0.0, p_tire, p_car)[0]).ravel()
    My = -F_R * car.m * car.g * car.r  # full rolling resistance at r*Omega = 10 m/s
    assert d_on[2] - d_off[2] == pytest.approx(My / car.Theta, rel=1e-12)
