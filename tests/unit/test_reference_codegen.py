"""The code-generation Functions against the independent reference, with the
anisotropic, load-dependent tire and a working brake (TBmax > 0).

Expectations: tests/reference.py (the model from its equations, in floats)
and central differences of that reference for the Jacobian.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests import reference as ref
from tests.conftest import central_difference_jacobian
from tmeasy_sym.codegen.fixed_step import StepOptions
from tmeasy_sym.codegen.generate import codegen_functions
from tmeasy_sym.model.functions import car_vector, tire_vector

H = 1e-3


def reference_rhs(tire, car, state, TD, TBmax, alpha):
    """d/dt state with the dry-friction brake, from the reference."""
    Fz = car.m * car.g * np.cos(alpha)
    rates = ref.tire_rates(tire, state[1], 0.0, state[2], Fz, state[3], 0.0, car.r)
    TB = ref.brake_torque(TD, TBmax, rates.Fx, state[2], car.r, car.dN)
    return np.array(ref.quarter_car_ode(tire, car, state, TD, TB, alpha))


def points(car, n=8, seed=5):
    """Rolling states (|r*Omega| >= 1.5 m/s), brake open or saturated."""
    rng = np.random.default_rng(seed)
    for i in range(n):
        v = rng.choice([-1.0, 1.0]) * rng.uniform(2.0, 25.0)
        Omega = v / car.r * (1 + rng.uniform(-0.15, 0.15))
        state = np.array([rng.uniform(-5, 5), v, Omega, rng.uniform(-0.01, 0.01)])
        # saturated where TBmax = 300: |TBst| <= |TD| + r*|Fx| < 1.5 kN m while
        # dN*|Omega| >= 500*5.6 = 2.8 kN m, so the brake never holds (no kink)
        TBmax = 0.0 if i % 2 else 300.0
        yield state, rng.uniform(-200, 200), TBmax, rng.uniform(-0.3, 0.3)


@pytest.fixture(params=["paper", "aniso"])
def which(request, tire, aniso_tire):
    return tire if request.param == "paper" else aniso_tire


def test_rhs_and_jacobian_match_the_reference(which, car):
    tire = which
    F = codegen_functions(tire)["tmeasy_rhs_jac"]
    p, q = tire_vector(tire), car_vector(car)
    for state, TD, TBmax, alpha in points(car):
        ode, jac = (np.array(v) for v in F(state, TD, TBmax, alpha, p, q))
        expected = reference_rhs(tire, car, state, TD, TBmax, alpha)
        np.testing.assert_allclose(ode.ravel(), expected, rtol=1e-10, atol=1e-9)
        fd = central_difference_jacobian(
            lambda z, a=(TD, TBmax, alpha): reference_rhs(tire, car, z, *a),
            state,
            np.array([1e-3, 1e-5, 1e-4, 1e-7]),
        )
        np.testing.assert_allclose(jac, fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max())


@pytest.mark.parametrize("scheme", ["trapezoidal", "implicit_euler"])
def test_step_solves_the_theta_method_with_the_reference_rhs(which, car, scheme):
    """z = x + h*((1 - theta)*f(x) + theta*f(z)), f from the reference."""
    tire = which
    step = codegen_functions(tire, StepOptions(scheme=scheme, newton_iterations=8))["tmeasy_step"]
    p, q = tire_vector(tire), car_vector(car)
    theta = 0.5 if scheme == "trapezoidal" else 1.0
    for state, TD, TBmax, alpha in points(car, seed=11):
        z = np.array(step(state, TD, TBmax, alpha, p, q, H)).ravel()
        f0 = reference_rhs(tire, car, state, TD, TBmax, alpha)
        fz = reference_rhs(tire, car, z, TD, TBmax, alpha)
        residual = z - state - H * ((1 - theta) * f0 + theta * fz)
        scale = np.abs(state) + H * (np.abs(f0) + np.abs(fz)) + 1e-6
        assert np.all(np.abs(residual) <= 1e-10 * scale), residual


def test_tire_function_matches_the_reference(which):
    tire = which
    F = codegen_functions(tire)["tmeasy_tire"]
    for vx, vy, Omega, xe, ye in [(20.0, 0.5, 64.0, 0.003, -0.001), (-4.0, 0.0, -12.0, 0.0, 0.0)]:
        out = F(vx, vy, Omega, 1.2 * tire.FzN, xe, ye, 0.31, tire_vector(tire))
        e = ref.tire_rates(tire, vx, vy, Omega, 1.2 * tire.FzN, xe, ye, 0.31)
        got = [float(v) for v in out[:4]]
        np.testing.assert_allclose(got, [e.Fx, e.Fy, e.dxe, e.dye], rtol=1e-11, atol=1e-12)
