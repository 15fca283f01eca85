"""The linearly implicit schemes (linear trapezoidal, ROS2) and their solver."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from tests.unit.test_codegen import rolling_points
from tmeasy_sym.codegen.fixed_step import (
    SCHEMES,
    StepOptions,
    block_solver,
    rhs_jacobian_function,
    step_function,
    step_of,
)
from tmeasy_sym.model.functions import car_vector, tire_vector
from tmeasy_sym.params.sets.rill_hirschberg_2009_vertical import car as vertical_car
from tmeasy_sym.params.sets.rill_hirschberg_2009_vertical import tire as vertical_tire
from tmeasy_sym.road.contact import ContactOptions
from tmeasy_sym.road.surfaces import Plane
from tmeasy_sym.sim.hill import hill_scenario
from tmeasy_sym.sim.vertical_simulation import car_vector as vertical_car_vector
from tmeasy_sym.sim.vertical_simulation import initial_state, vertical_car_function

H = 1e-3
GAMMA = 1 - 1 / math.sqrt(2)  # ROS2 (Verwer et al. 1999)


def ros2_factor(z: float) -> float:
    """ROS2 on y' = lambda*y, z = h*lambda, by hand from the scheme:
    h*k1 = z*y/w, h*k2 = z*y*(w + z - 2)/w^2 with w = 1 - gamma*z,
    y+ = y + 3/2*h*k1 + 1/2*h*k2."""
    w = 1 - GAMMA * z
    return 1 + 1.5 * z / w + 0.5 * z * (w + z - 2) / w**2


FACTORS = {
    "linear_trapezoidal": lambda z: (1 + z / 2) / (1 - z / 2),
    "ros2": ros2_factor,
}
#: Stability polynomials of the explicit schemes (Taylor series of exp(z)).
POLYNOMIALS = {
    "explicit_euler": lambda z: 1 + z,
    "heun": lambda z: 1 + z + z**2 / 2,
    "explicit_rk4": lambda z: 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24,
}


def test_the_default_is_the_linearly_implicit_trapezoidal_rule():
    assert StepOptions().scheme == "linear_trapezoidal"
    assert StepOptions().linearly_implicit and StepOptions().theta is None
    assert set(SCHEMES) == {
        "trapezoidal", "implicit_euler", "linear_trapezoidal", "ros2", "explicit_euler", "heun",
        "explicit_rk4",
    }  # fmt: skip


@pytest.mark.parametrize("scheme", sorted(FACTORS))
def test_linear_test_equation_has_the_stability_function(scheme):
    """y' = lambda*y through step_of over a plain (state, p) -> ode Function."""
    y, lam = ca.SX.sym("state"), ca.SX.sym("p")
    F = ca.Function("linear", [y, lam], [lam * y], ["state", "p"], ["ode"])
    step = step_of(F, StepOptions(scheme=scheme))
    for z in (-0.42, -2.0, -50.0, -1e8):
        assert float(step(1.0, z, 1.0)) == pytest.approx(FACTORS[scheme](z), rel=1e-12, abs=1e-12)
    # L-stability of ROS2 and the -1 limit of the trapezoidal factor
    limit = float(step(1.0, -1e12, 1.0))
    assert limit == pytest.approx({"ros2": 0.0, "linear_trapezoidal": -1.0}[scheme], abs=1e-6)


@pytest.mark.parametrize("scheme", sorted(POLYNOMIALS))
def test_explicit_schemes_have_their_stability_polynomial(scheme):
    y, lam = ca.SX.sym("state"), ca.SX.sym("p")
    F = ca.Function("linear", [y, lam], [lam * y], ["state", "p"], ["ode"])
    step = step_of(F, StepOptions(scheme=scheme))
    for z in (-0.42, -2.0, -3.0):
        assert float(step(1.0, z, 1.0)) == pytest.approx(POLYNOMIALS[scheme](z), rel=1e-12)
    # the brake mode's z = -0.42 is inside the region, z = -3 outside of both
    assert abs(POLYNOMIALS[scheme](-0.42)) < 1 < abs(POLYNOMIALS[scheme](-3.0))


@pytest.mark.parametrize("scheme", sorted(FACTORS | POLYNOMIALS))
def test_held_wheel_decays_with_the_brake_mode(scheme, tire, car):
    """With the brake holding, Theta*dOmega/dt = -dN*Omega exactly (spec
    section 7), a linear mode: one step multiplies Omega by R(h*lambda)."""
    step = step_function(tire, StepOptions(scheme=scheme))
    alpha = hill_scenario().alpha
    state = np.array([30.0, -5e-4, 0.01, car.m * car.g * np.sin(alpha) / tire.cx])
    out = np.array(step(state, 0.0, 2000.0, alpha, tire_vector(tire), car_vector(car), H)).ravel()
    z = -H * car.dN / car.Theta
    assert z == pytest.approx(-0.4167, abs=1e-4)
    assert out[2] == pytest.approx(state[2] * (FACTORS | POLYNOMIALS)[scheme](z), rel=1e-9)


@pytest.mark.parametrize(
    ("scheme", "order", "steps"),
    [("linear_trapezoidal", 2, (2e-4, 1e-4)), ("ros2", 2, (2e-4, 1e-4)),
     ("explicit_euler", 1, (2e-4, 1e-4)), ("heun", 2, (2e-4, 1e-4)),
     ("explicit_rk4", 4, (2e-3, 1e-3))],
)  # fmt: skip
def test_local_error_has_the_order_of_the_scheme(scheme, order, steps, tire, car):
    """One step of h against two of h/2 differs by O(h^(order+1)), so
    halving h divides it by 2^(order+1) (median over rolling points; RK4 at
    larger h, its error being near round-off at 1e-4 s)."""
    step = step_function(tire, StepOptions(scheme=scheme))
    p, q = tire_vector(tire), car_vector(car)
    scale = np.array([1.0, 1.0, 1.0 / car.r, 1e-3])
    ratios = []
    for state, *inputs in rolling_points(tire, car, 20, seed=7):
        errors = []
        for h in steps:
            one = np.array(step(state, *inputs, p, q, h)).ravel()
            two = np.array(step(step(state, *inputs, p, q, h / 2), *inputs, p, q, h / 2)).ravel()
            errors.append(np.linalg.norm((one - two) / scale))
        ratios.append(errors[0] / errors[1])
    assert np.median(ratios) == pytest.approx(2.0 ** (order + 1), rel=0.1)


def test_linear_trapezoidal_is_one_newton_iteration_of_the_trapezoidal_rule(tire, car):
    """From the guess z = x, Newton's first iteration on the trapezoidal
    equations is exactly x + (I - h/2*J(x))^-1 h*f(x)."""
    linear = step_function(tire, StepOptions(scheme="linear_trapezoidal"))
    newton = step_function(tire, StepOptions(scheme="trapezoidal", newton_iterations=1))
    p, q = tire_vector(tire), car_vector(car)
    for state, *inputs in rolling_points(tire, car, 10, seed=4):
        a = np.array(linear(state, *inputs, p, q, H)).ravel()
        b = np.array(newton(state, *inputs, p, q, H)).ravel()
        np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-16)


@pytest.mark.parametrize(
    "pattern",
    [
        ca.Sparsity.dense(3, 3),
        ca.Sparsity.dense(5, 5),
        ca.Sparsity.lower(4),
        ca.Sparsity.upper(4),
        ca.Sparsity.diag(3),
    ],
    ids=["dense3", "dense5", "lower4", "upper4", "diag3"],
)
def test_block_solver_solves(pattern):
    A = ca.SX.sym("A", pattern)
    b = ca.SX.sym("b", pattern.size1())
    W = ca.SX.eye(pattern.size1()) - A
    solve = ca.Function("s", [A, b], [block_solver(W)(b)])
    rng = np.random.default_rng(pattern.nnz())
    for _ in range(5):
        values, rhs = ca.DM(pattern, rng.normal(size=pattern.nnz())), rng.normal(size=b.numel())
        x = np.array(solve(values, rhs)).ravel()
        np.testing.assert_allclose((np.eye(b.numel()) - np.array(values)) @ x, rhs, atol=1e-12)


def test_block_solver_on_the_quarter_car_beats_casadi_solve(tire):
    """The quarter car's W = I - c*h*J has blocks 1 x 1 (x) and 3 x 3:
    fewer operations than CasADi's QR of the whole 4 x 4 (188)."""
    J = ca.SX.sym("J", rhs_jacobian_function(tire).sparsity_out("jac"))
    b = ca.SX.sym("b", 4)
    W = ca.SX.eye(4) - J
    ours = ca.Function("ours", [J, b], [block_solver(W)(b)], {"cse": True})
    qr = ca.Function("qr", [J, b], [ca.solve(W, b)], {"cse": True})
    assert ours.n_instructions() < 0.6 * qr.n_instructions()


@pytest.mark.parametrize(("scheme", "bound"), [("linear_trapezoidal", 1.4), ("ros2", 2.0)])
def test_step_operations_near_one_rhs_with_jacobian(scheme, bound, tire):
    """Counted operations (not time): the linearly implicit trapezoidal step
    is one rhs+Jacobian and a solve; ROS2 adds a right-hand side."""
    rhs = rhs_jacobian_function(tire)
    step = step_function(tire, StepOptions(scheme=scheme))
    assert step.n_instructions() <= bound * rhs.n_instructions()


@pytest.mark.parametrize("scheme", sorted(FACTORS))
def test_the_generator_serves_the_vertical_car(scheme):
    """step_of over the vertical car's Function (8 states): second order too."""
    road, tire, car = Plane(slope_deg=15.0), vertical_tire(), vertical_car()
    F = vertical_car_function(road, tire, ContactOptions())
    step = step_of(F, StepOptions(scheme=scheme))
    scenario = hill_scenario()
    p, q = tire_vector(tire), vertical_car_vector(car)
    x0 = initial_state(F, scenario, road, tire, car, rolling_start=True)
    x0[1], x0[2] = 3.0, 3.0 / 0.3 * 1.05  # rolling uphill with some slip
    inputs = (600.0, 0.0, scenario.alpha, p, q)
    errors = []
    for h in (4e-4, 2e-4):
        one = np.array(step(x0, *inputs, h)).ravel()
        two = np.array(step(step(x0, *inputs, h / 2), *inputs, h / 2)).ravel()
        errors.append(np.max(np.abs(one - two)))
    assert errors[0] / errors[1] == pytest.approx(8.0, rel=0.2)
    assert F.n_out() > 1 and step.name_in()[-1] == "h"
