"""The regularizations of the singular points (tmeasy_sym.model.smooth)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from tmeasy_sym.model.smooth import (
    SMOOTH_ABS_MAX_ERROR,
    direction_weights,
    smooth_abs,
    smooth_norm,
    smooth_positive,
)

EPS = 1e-3


def as_function(expr_of, n_args=1):
    args = [ca.SX.sym(f"a{i}") for i in range(n_args)]
    e = expr_of(*args)
    z = ca.vertcat(*args)
    return ca.Function("f", args, [e, ca.jacobian(e, z), ca.hessian(e, z)[0]])


def test_smooth_abs_is_exact_outside_and_bounded_inside():
    F = as_function(lambda x: smooth_abs(x, EPS))
    for x in [-1.0, -EPS, EPS, 0.3, 12.0]:
        assert float(F(x)[0]) == abs(x)
    assert float(F(0.0)[0]) == 0.0
    assert float(F(0.0)[1]) == 0.0
    x = np.linspace(-EPS, EPS, 2001)
    values = np.array(F.map(x.size)(x)[0]).ravel()
    error = np.abs(x) - values
    assert error.min() >= 0.0
    assert error.max() <= SMOOTH_ABS_MAX_ERROR * EPS
    assert error.max() >= 0.99 * 0.14110 * EPS  # the bound is tight


def test_smooth_abs_is_c2_at_the_joint():
    F = as_function(lambda x: smooth_abs(x, EPS))
    h = 1e-9
    for joint in (EPS, -EPS):
        inside, outside = F(joint - np.sign(joint) * h), F(joint + np.sign(joint) * h)
        assert float(inside[1]) == pytest.approx(float(outside[1]), abs=1e-5)
        assert abs(float(inside[2]) - float(outside[2])) < 1e-2 / EPS


def test_smooth_norm_has_finite_derivatives_at_the_origin():
    F = as_function(lambda x, y: smooth_norm(x, y, EPS), 2)
    value, grad, hess = (np.array(v) for v in F(0.0, 0.0))
    assert value == 0.0
    assert np.all(grad == 0.0)
    assert np.all(np.isfinite(hess))
    assert float(F(3e-3, 4e-3)[0]) == pytest.approx(5e-3, rel=1e-15)


def test_direction_weights_sum_to_one_and_are_exact_outside():
    F = ca.Function(
        "w",
        *(lambda x, y: ([x, y], list(direction_weights(x, y, EPS))))(
            ca.SX.sym("x"), ca.SX.sym("y")
        ),
    )
    rng = np.random.default_rng(1)
    for x, y in rng.normal(scale=2 * EPS, size=(50, 2)):
        c2, s2 = (float(v) for v in F(x, y))
        assert c2 + s2 == pytest.approx(1.0, abs=1e-15)
        if x * x + y * y >= EPS**2:
            assert c2 == pytest.approx(x * x / (x * x + y * y), rel=1e-14)
    assert [float(v) for v in F(0.0, 0.0)] == [0.5, 0.5]
    assert [float(v) for v in F(0.3, 0.0)] == [1.0, 0.0]


def test_smooth_positive_never_pulls():
    F = as_function(lambda x: smooth_positive(x, EPS))
    x = np.linspace(-2 * EPS, 2 * EPS, 4001)
    out = F.map(x.size)(x)
    values, slopes = (np.array(v).ravel() for v in out[:2])
    assert values.min() >= 0.0
    assert np.all(values[x <= 0] == 0.0)
    np.testing.assert_array_equal(values[x >= EPS], x[x >= EPS])
    assert np.all(np.diff(values) >= 0.0)
    assert np.all(np.isfinite(slopes))
    assert np.all(values <= np.maximum(x, 0.0) + 1e-18)
