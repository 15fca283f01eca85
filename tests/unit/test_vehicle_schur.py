"""The vehicle's linearly implicit steps with W solved by its wheel blocks (schur_solver)."""

from __future__ import annotations

from fractions import Fraction

import casadi as ca
import numpy as np
import pytest

from tmeasy_sym.codegen.fixed_step import StepOptions, schur_solver
from tmeasy_sym.codegen.vehicle import vehicle_rhs_jacobian, vehicle_step_function
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.model.functions import tire_vector
from tmeasy_sym.params.tires import load_tire
from tmeasy_sym.params.vehicles import load_vehicle, vehicle_vector


def test_schur_solver_solves_a_block_pattern():
    """Random W with two decoupled blocks (2 x 2, 3 x 3) and a coupled rest of 3."""
    n, groups = 8, ((1, 4), (2, 5, 7))
    rng = np.random.default_rng(4)
    M = rng.normal(size=(n, n)) + 4 * np.eye(n)
    M[np.ix_([1, 4], [2, 5, 7])] = 0.0
    M[np.ix_([2, 5, 7], [1, 4])] = 0.0
    values = ca.sparsify(ca.DM(M))
    W, b = ca.SX.sym("W", values.sparsity()), ca.SX.sym("b", n)
    solve = ca.Function("s", [W, b], [schur_solver(W, groups)(b)])
    rhs = rng.normal(size=n)
    np.testing.assert_allclose(M @ np.array(solve(values, rhs)).ravel(), rhs, atol=1e-12)
    with pytest.raises(ParameterError, match="coupled"):
        schur_solver(ca.SX.sym("D", 3, 3), ((0,), (1,)))
    with pytest.raises(ParameterError, match="disjoint"):
        schur_solver(W, ((0, 1), (1, 2)))


def exact_solve(W: np.ndarray, f: np.ndarray) -> list[Fraction]:
    """W^-1 f in rational arithmetic (Gaussian elimination on the doubles' exact values)."""
    n = len(f)
    A = [[Fraction(float(v)) for v in W[i]] + [Fraction(float(f[i]))] for i in range(n)]
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(A[r][c]))
        A[c], A[p] = A[p], A[c]
        for r in range(c + 1, n):
            if A[r][c]:
                m = A[r][c] / A[c][c]
                A[r] = [a - m * b for a, b in zip(A[r], A[c], strict=True)]
    x = [Fraction(0)] * n
    for c in reversed(range(n)):
        x[c] = (A[c][n] - sum(A[c][j] * x[j] for j in range(c + 1, n))) / A[c][c]
    return x


@pytest.fixture(scope="module")
def pair():
    vehicle = load_vehicle("hmmwv")
    return load_tire(vehicle.tire), vehicle


def cases(n: int = 3):
    rng = np.random.default_rng(2)
    for _ in range(n):
        x = np.concatenate([
            rng.normal(0, 10, 3), [rng.uniform(0, 30)], rng.normal(0, 0.3, 2),
            rng.uniform(0, 60, 4), rng.normal(0, 2e-3, 12), rng.normal(0, 2, 2),
        ])  # fmt: skip
        yield x, np.concatenate([[0.05], rng.uniform(0, 500, 4), rng.uniform(0, 3000, 4)])


ROAD = np.array([0.05, -0.02, 1.0, 0.6])


def test_the_block_step_is_the_exact_linear_trapezoidal_step(pair):
    """x + h*W^-1 f with the block solve: within 1e-14 of each state of the same step
    with W^-1 f exact (rational arithmetic on the same W, f); the dense solve is
    within 1e-11 of it (its written-out QR loses up to about 4e-12 at h = 5 ms)."""
    tire, vehicle = pair
    options = StepOptions(scheme="linear_trapezoidal")
    dense = vehicle_step_function(tire, options)
    blocks = vehicle_step_function(tire, options, "blocks")
    assert blocks.n_instructions() < 0.5 * dense.n_instructions()
    rhs_jac = vehicle_rhs_jacobian(tire)
    pt, pv = tire_vector(tire), vehicle_vector(vehicle)
    for (x, u), h in zip(cases(), (1e-3, 5e-3, 5e-3), strict=True):
        f, J = (np.array(v) for v in rhs_jac(x, u, ROAD, pt, pv))
        k = exact_solve(np.eye(24) - 0.5 * h * J, f.ravel())
        exact = np.array([float(Fraction(float(x[i])) + Fraction(h) * k[i]) for i in range(24)])
        scale = np.maximum(np.abs(exact), 1e-300)
        got = np.array(blocks(x, u, ROAD, pt, pv, h)).ravel()
        assert np.max(np.abs(got - exact) / scale) <= 1e-14
        other = np.array(dense(x, u, ROAD, pt, pv, h)).ravel()
        assert np.max(np.abs(other - exact) / scale) <= 1e-11


def test_the_block_ros2_step_is_the_dense_one(pair):
    """ROS2: two solves with the one W; the two solvers agree within the dense one's error."""
    tire, vehicle = pair
    options = StepOptions(scheme="ros2")
    dense = vehicle_step_function(tire, options)
    blocks = vehicle_step_function(tire, options, "blocks")
    pt, pv = tire_vector(tire), vehicle_vector(vehicle)
    for x, u in cases(2):
        want = np.array(dense(x, u, ROAD, pt, pv, 1e-3)).ravel()
        got = np.array(blocks(x, u, ROAD, pt, pv, 1e-3)).ravel()
        assert np.max(np.abs(got - want) / np.maximum(np.abs(want), 1e-300)) <= 1e-11
    with pytest.raises(ParameterError, match="solver"):
        vehicle_step_function(tire, options, "lu")
