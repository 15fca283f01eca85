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


def test_blending_polynomials_by_value():
    """Inside the ball, the documented polynomials, computed here by hand."""
    # smooth_abs at u = 1/2: 15/8/4 - 5/4/16 + 3/8/64 = 0.46875 - 0.078125 + 0.005859375
    assert float(smooth_abs(EPS / 2, EPS)) == pytest.approx(0.396484375 * EPS, rel=1e-14)
    assert float(smooth_abs(-EPS / 2, EPS)) == pytest.approx(0.396484375 * EPS, rel=1e-14)
    # smooth_norm of a vector of length eps/2 (3-4-5 triangle): the same value
    norm = float(smooth_norm(0.3 * EPS, 0.4 * EPS, EPS))
    assert norm == pytest.approx(0.396484375 * EPS, rel=1e-14)
    # smooth_positive at u = 1/2: 6/8 - 8/16 + 3/32 = 0.34375; at u = 1/4:
    # 6/64 - 8/256 + 3/1024 = 0.065429688
    assert float(smooth_positive(EPS / 2, EPS)) == pytest.approx(0.34375 * EPS, rel=1e-14)
    assert float(smooth_positive(EPS / 4, EPS)) == pytest.approx(0.0654296875 * EPS, rel=1e-14)
    # direction weights at r^2 = eps^2/4: t = 1/4, g = eps^2 (3/4)^3 = 27/64 eps^2;
    # for (eps/2, 0): cos^2 = (16/64 + 27/128)/(16/64 + 27/64) = 59/86
    c2, s2 = (float(w) for w in direction_weights(EPS / 2, 0.0, EPS))
    assert c2 == pytest.approx(59 / 86, rel=1e-14) and s2 == pytest.approx(27 / 86, rel=1e-14)
    # with wx0 = 0.2 and (0, eps/2): cos^2 = (27/64 * 0.2)/(43/64) = 5.4/43
    c2, s2 = (float(w) for w in direction_weights(0.0, EPS / 2, EPS, wx0=0.2))
    assert c2 == pytest.approx(5.4 / 43, rel=1e-14) and s2 == pytest.approx(37.6 / 43, rel=1e-14)


def test_exact_forms_with_eps_zero():
    """eps = 0: |x|, the norm, max(x, 0) and the exact weights; the origin's
    documented values (norm 0 with derivative 0, weights (wx0, 1 - wx0))."""
    for x in (-2.5, -1e-9, 0.0, 3e-7, 4.0):
        assert float(smooth_abs(x, 0.0)) == abs(x)
        assert float(smooth_positive(x, 0.0)) == max(x, 0.0)
    assert float(smooth_norm(3.0, -4.0, 0.0)) == 5.0
    F = as_function(lambda x, y: smooth_norm(x, y, 0.0), 2)
    value, grad, hess = (np.array(v) for v in F(0.0, 0.0))
    assert value == 0.0 and np.all(grad == 0.0) and np.all(np.isfinite(hess))
    assert [float(w) for w in direction_weights(3.0, 4.0, 0.0)] == pytest.approx([0.36, 0.64])
    assert [float(w) for w in direction_weights(0.0, 0.0, 0.0)] == [0.5, 0.5]
    assert [float(w) for w in direction_weights(0.0, 0.0, 0.0, wx0=0.3)] == [0.3, 0.7]
    assert [float(w) for w in direction_weights(0.0, 0.0, EPS, wx0=0.3)] == [0.3, 0.7]


def test_smooth_positive_is_c2_at_both_joints():
    """6u^3 - 8u^4 + 3u^5: value, slope and curvature 0 at u = 0; at u = 1 value 1,
    slope 18 - 32 + 15 = 1 and curvature (36 - 96 + 60)/eps = 0, as max(x, 0)'s."""
    F = as_function(lambda x: smooth_positive(x, EPS))
    h = 1e-9
    for joint, (value, slope) in ((0.0, (0.0, 0.0)), (EPS, (EPS, 1.0))):
        for x in (joint - h, joint + h):
            out = [float(v) for v in F(x)]
            assert out[0] == pytest.approx(value, abs=2 * h)
            assert out[1] == pytest.approx(slope, abs=1e-5)
            assert abs(out[2]) < 1e-2 / EPS
    # inside, the slope and curvature of the polynomial at u = 1/2:
    # 18/4 - 32/8 + 15/16 = 1.4375; (36/2 - 96/4 + 60/8)/eps = 1.5/eps
    out = [float(v) for v in F(EPS / 2)]
    assert out[1] == pytest.approx(1.4375, rel=1e-12)
    assert out[2] == pytest.approx(1.5 / EPS, rel=1e-12)


def test_smooth_norm_is_c2_at_the_join():
    """At |r| = eps the blend has slope 1 and curvature 0 along r, so gradient
    and Hessian ((I - n n^T)/r outside) are continuous across the sphere."""
    F = as_function(lambda x, y: smooth_norm(x, y, EPS), 2)
    n = np.array([0.6, 0.8])
    outside_hessian = (np.eye(2) - np.outer(n, n)) / EPS
    for r in (EPS * (1 - 1e-9), EPS * (1 + 1e-9)):
        value, grad, hess = (np.array(v) for v in F(*(r * n)))
        assert value.item() == pytest.approx(EPS, rel=1e-8)
        np.testing.assert_allclose(grad.ravel(), n, atol=1e-6)
        np.testing.assert_allclose(hess, outside_hessian, atol=1e-2 / EPS)
