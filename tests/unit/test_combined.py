"""Normalized and generalized slip, combined characteristic (docs/model/slip.md)."""

from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from tests import reference as ref
from tmeasy_sym.model.combined import normalizing_factors_of, steady_state_forces
from tmeasy_sym.model.functions import steady_force_function, tire_vector
from tmeasy_sym.model.smooth import SMOOTH_ABS_MAX_ERROR
from tmeasy_sym.params.layout import TireValues


@pytest.mark.parametrize("which", ["paper", "hmmwv"])
def test_pure_longitudinal_slip_reduces_to_the_pure_characteristic(which, tire, hmmwv, shape):
    """Fx(sxN, 0) = F_pure(hx*sxN), hx and F_pure from tests/reference.py."""
    tire = replace(tire if which == "paper" else hmmwv, shape=shape)
    F = steady_force_function(tire)
    p = tire_vector(tire)
    for Fz in (0.5 * tire.FzN, tire.FzN, 1.7 * tire.FzN):
        hx, _ = ref.hx_hy(tire, Fz)
        char = ref.pure_characteristic(tire, "x", Fz)
        for sxN in (-2.0, -0.3, -0.05, 1e-3, 0.02, 0.11, 0.5, 3.0):
            Fx, Fy = (float(v) for v in F(sxN, 0.0, Fz, p))
            # s = |sxN| in the combined model; the pure characteristic's slip is hx*sxN
            expected = np.sign(sxN) * ref.characteristic(abs(hx * sxN), *char, shape=shape)
            assert Fx == pytest.approx(expected, rel=1e-12, abs=1e-12)
            assert Fy == 0.0


def test_pure_lateral_slip_reduces_to_the_pure_characteristic(hmmwv, shape):
    tire = replace(hmmwv, shape=shape)
    F = steady_force_function(tire)
    _, hy = ref.hx_hy(tire, tire.FzN)
    char = ref.pure_characteristic(tire, "y", tire.FzN)
    for syN in (-1.0, -0.2, 0.01, 0.3, 2.0):
        Fx, Fy = (float(v) for v in F(0.0, syN, tire.FzN, tire_vector(tire)))
        expected = np.sign(syN) * ref.characteristic(abs(hy * syN), *char, shape=shape)
        assert Fy == pytest.approx(expected, rel=1e-12)
        assert Fx == 0.0


def test_normalizing_factors_add_up_to_two(hmmwv):
    tv = TireValues.numeric(hmmwv)
    for q in (0.25, 1.0, 2.0):
        hx, hy = (float(h) for h in normalizing_factors_of(tv, q))
        assert hx + hy == pytest.approx(2.0, abs=1e-15)
        dFx0, FxM, sxM, _, _ = ref.pure_characteristic(hmmwv, "x", q * hmmwv.FzN)
        dFy0, FyM, syM, _, _ = ref.pure_characteristic(hmmwv, "y", q * hmmwv.FzN)
        rx, ry = FxM / dFx0, FyM / dFy0
        assert hx == pytest.approx(sxM / (sxM + syM) + rx / (rx + ry), rel=1e-14)


def test_combined_slip_matches_hand_computation(hmmwv):
    """At phi = 30 deg the combined characteristic of docs/model/slip.md, by hand."""
    tire = hmmwv
    sxN, syN = 0.2 * np.cos(np.pi / 6), 0.2 * np.sin(np.pi / 6)
    Fx, Fy = (float(v) for v in steady_force_function(tire)(sxN, syN, tire.FzN, tire_vector(tire)))
    # at FzN the values are those of the set (q = 1 in the load law)
    dFx0, FxM, sxM = tire.dFx0, tire.FxM, tire.sxM
    dFy0, FyM, syM = tire.dFy0, tire.FyM, tire.syM
    rx, ry = FxM / dFx0, FyM / dFy0
    hx = sxM / (sxM + syM) + rx / (rx + ry)
    hy = 2.0 - hx
    c, s = np.cos(np.pi / 6), np.sin(np.pi / 6)
    dF0 = np.hypot(dFx0 * hx * c, dFy0 * hy * s)
    sM = np.hypot(sxM / hx * c, syM / hy * s)
    FM = np.hypot(FxM * c, FyM * s)
    sigma = 0.2 / sM
    assert sigma < 1  # on the first segment
    F = dF0 * 0.2 / (1 + sigma * (sigma + dF0 * sM / FM - 2))
    assert Fx == pytest.approx(F * c, rel=1e-12)
    assert Fy == pytest.approx(F * s, rel=1e-12)


def test_regularization_effect_on_forces_is_bounded(hmmwv):
    """Within the smoothing ball |s| < eps_s the force differs from the exact
    model by at most SMOOTH_ABS_MAX_ERROR*eps_s*dF0 (smooth.py: 0 <= r - p(r)
    <= 0.1412*eps), dF0 the smallest initial slope over the directions
    (1.07 N for this tire; measured worst 0.031 N)."""
    eps = hmmwv.eps_s
    smooth = steady_force_function(hmmwv)
    exact = steady_force_function(replace(hmmwv, eps_s=0.0))
    p = tire_vector(hmmwv)
    rng = np.random.default_rng(7)
    worst = 0.0
    for r, phi in zip(
        rng.uniform(1e-3, 3, 200) * eps, rng.uniform(0, 2 * np.pi, 200), strict=True
    ):
        sx, sy = r * np.cos(phi), r * np.sin(phi)
        a = np.array([float(v) for v in smooth(sx, sy, hmmwv.FzN, p)])
        b = np.array([float(v) for v in exact(sx, sy, hmmwv.FzN, p)])
        if r >= eps:
            np.testing.assert_array_equal(a, b)
        worst = max(worst, float(np.max(np.abs(a - b))))
    hx, hy = ref.hx_hy(hmmwv, hmmwv.FzN)
    bound = SMOOTH_ABS_MAX_ERROR * eps * min(hmmwv.dFx0 * hx, hmmwv.dFy0 * hy)
    assert 0.0 < worst <= bound


def test_steady_forces_are_finite_and_zero_at_zero_slip(hmmwv):
    tv = TireValues.numeric(hmmwv)
    Fx, Fy = steady_state_forces(tv, 0.0, 0.0, hmmwv.FzN)
    assert (float(Fx), float(Fy)) == (0.0, 0.0)
    x = ca.SX.sym("x", 2)
    J = ca.jacobian(ca.vertcat(*steady_state_forces(tv, x[0], x[1], hmmwv.FzN)), x)
    values = np.array(ca.Function("J", [x], [J])([0.0, 0.0]))
    assert np.all(np.isfinite(values))
    assert values[0, 0] > 0 and values[1, 1] > 0
