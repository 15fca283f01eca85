"""The brake, the wheel and the quarter car by value (spec section 7).

Expectations are hand computations (typed in with their arithmetic) or the
independent reference of tests/reference.py, never the package itself.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests import reference as ref
from tmeasy_sym.model.functions import (
    car_vector,
    quarter_car_function,
    quarter_car_torque_function,
    tire_vector,
)
from tmeasy_sym.model.wheel import brake_torque, wheel_acceleration

# TB = clip(TBst - dN*Omega, -TBmax, TBmax), TBst = -(TD - rS*Fx); rS = 0.3, dN = 500.
# Each row: TD, TBmax, Fx, Omega, expected TB with its hand computation.
BRAKE_CASES = [
    # holding, rolling slowly forward: TBst = -(0 - 0.3*(-1000)) = -300; -300 - 50 = -350
    (0.0, 1000.0, -1000.0, 0.1, -350.0),
    # holding a locked wheel against a driving torque: TBst = -(400 - 0.3*500) = -250
    (400.0, 1000.0, 500.0, 0.0, -250.0),
    # holding with a positive torque: TBst = -(0 - 0.3*2000) = 600; 600 - 500*0.2 = 500
    (0.0, 1000.0, 2000.0, 0.2, 500.0),
    # saturated forward rolling: -300 - 500*10 = -5300 -> -TBmax
    (0.0, 1000.0, -1000.0, 10.0, -1000.0),
    # saturated reverse rolling (Omega < 0): -300 + 500*10 = 4700 -> +TBmax
    (0.0, 1000.0, -1000.0, -10.0, 1000.0),
    # just above the upper bound: 600 + 500*0.9 = 1050 -> 1000
    (0.0, 1000.0, 2000.0, -0.9, 1000.0),
    # open brake
    (300.0, 0.0, 800.0, 5.0, 0.0),
]


@pytest.mark.parametrize(("TD", "TBmax", "Fx", "Omega", "expected"), BRAKE_CASES)
def test_brake_law_by_value(TD, TBmax, Fx, Omega, expected):
    assert float(brake_torque(TD, TBmax, Fx, Omega, 0.3, 500.0)) == pytest.approx(
        expected, rel=1e-14, abs=1e-12
    )
    assert ref.brake_torque(TD, TBmax, Fx, Omega, 0.3, 500.0) == pytest.approx(expected)


def test_wheel_acceleration_by_value():
    # (TD + TB - rS*Fx)/Theta = (100 - 250 + 0.3*1000)/1.2 = 125 rad/s^2
    assert float(wheel_acceleration(100.0, -250.0, -1000.0, 0.3, 1.2)) == pytest.approx(125.0)


def _states(tire, car, alpha):
    """Rolling and locked states of the quarter car (x, v, Omega, xe)."""
    r = car.r
    downhill = car.m * car.g * math.sin(alpha) / tire.cx
    return [
        (0.0, 20.0, 20.0 / r * 0.97, -0.002),  # braking at 3 % slip
        (5.0, 10.0, 10.0 / r * 1.05, 0.003),  # driving
        (1.0, -2.0, -2.0 / r * 1.02, 0.0005),  # rolling backwards
        (2.0, 5.0, 0.0, -0.004),  # locked, sliding
        (3.0, 0.0, 0.0, downhill),  # at rest, patch holding the slope
    ]


@pytest.mark.parametrize("which", ["paper", "aniso"])
@pytest.mark.parametrize("alpha", [0.0, math.radians(-10.0), math.radians(15.0)])
def test_quarter_car_matches_the_reference(which, alpha, tire, aniso_tire, car):
    tire = tire if which == "paper" else aniso_tire
    p, q = tire_vector(tire), car_vector(car)
    with_brake, with_torque = quarter_car_function(tire), quarter_car_torque_function(tire)
    Fz = car.m * car.g * math.cos(alpha)
    for state in _states(tire, car, alpha):
        for TD, TBmax in ((0.0, 0.0), (150.0, 0.0), (0.0, 800.0), (50.0, 3000.0)):
            rates = ref.tire_rates(tire, state[1], 0.0, state[2], Fz, state[3], 0.0, car.r)
            TB = ref.brake_torque(TD, TBmax, rates.Fx, state[2], car.r, car.dN)
            expected = ref.quarter_car_ode(tire, car, state, TD, TB, alpha)
            out = with_brake(state, TD, TBmax, alpha, p, q)
            assert float(out[2]) == pytest.approx(TB, rel=1e-10, abs=1e-9)
            assert float(out[1]) == pytest.approx(rates.Fx, rel=1e-11, abs=1e-9)
            assert float(out[4]) == pytest.approx(Fz, rel=1e-14)
            assert float(out[5]) == pytest.approx(car.r * state[2], rel=1e-14)  # rOmega
            # size of the terms of each derivative, for the rounding of sums
            scale = np.array(
                [
                    abs(state[1]),
                    (abs(rates.Fx) + car.m * car.g) / car.m,
                    (abs(TD) + abs(TB) + car.r * abs(rates.Fx)) / car.Theta,
                    abs(rates.dxe) + 1e-15,
                ]
            )
            for got in (out[0], with_torque(state, TD, TB, alpha, p, q)[0]):
                error = np.abs(np.array(got).ravel() - expected)
                assert np.all(error <= 1e-10 * scale), (state, TD, TBmax, error)


def test_held_car_on_the_slope_by_hand(tire, car):
    """At rest with xe = m*g*sin(alpha)/cx (15 deg: 1015.6 N/cx) and the brake
    holding: the patch creeps, dxe = -cx*xe*vN/(vN*dx + dF0) (eq. 20 at s = 0),
    Fx = cx*xe + dx*dxe, TB = rS*Fx - TD holds the wheel (dOmega/dt = 0)."""
    alpha = math.radians(15.0)
    downhill = car.m * car.g * math.sin(alpha)
    assert downhill == pytest.approx(1015.6, rel=1e-4)  # spec section 8
    xe = downhill / tire.cx
    dxe = -tire.cx * xe * tire.vN / (tire.vN * tire.dx + tire.dFx0)
    Fx = tire.cx * xe + tire.dx * dxe
    out = quarter_car_function(tire)(
        [0.0, 0.0, 0.0, xe], 0.0, 5000.0, alpha, tire_vector(tire), car_vector(car)
    )
    assert float(out[1]) == pytest.approx(Fx, rel=1e-12)
    assert float(out[2]) == pytest.approx(0.3 * Fx, rel=1e-12)
    expected = [0.0, (Fx - downhill) / car.m, 0.0, dxe]
    np.testing.assert_allclose(np.array(out[0]).ravel(), expected, rtol=1e-12, atol=1e-15)
