"""Equivalent deflection and static contact point of a cambered tire."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import quad

from tmeasy_sym.road.contact import ContactOptions, contact_function
from tmeasy_sym.road.contact_area import TAYLOR_FRACTION, deflection_moments, positive_part
from tmeasy_sym.road.surfaces import Plane

EPS = ContactOptions().eps_dz
B, R0 = 0.2, 0.32


def _moments():
    d0, h = ca.SX.sym("d0"), ca.SX.sym("h")
    D, E = deflection_moments(d0, h, EPS)
    J = ca.jacobian(ca.vertcat(D, E), ca.vertcat(d0, h))
    return ca.Function("moments", [d0, h], [D, E, J])


MOMENTS = _moments()


def _DE(d0, h):
    D, E, J = MOMENTS(d0, h)
    return float(D), float(E), np.array(J)


def _camber_case(gamma_deg, d0):
    """(D, E) of the tread with camber gamma and centre penetration d0 [m]."""
    return _DE(d0, 0.5 * B * np.sin(np.radians(gamma_deg)))


def test_trapezoid_by_hand():
    """Both edges touch: area b*(dL + dR)/2, textbook trapezoid centroid."""
    gamma, d0 = 3.0, 0.02
    h = 0.5 * B * np.sin(np.radians(gamma))
    left, right = d0 - h, d0 + h  # penetration at s = +b/2 and s = -b/2
    area = B * (left + right) / 2
    # Centroid of a trapezoid of parallel sides `right` (at s = -b/2) and `left`
    # (at s = +b/2), measured from the right side: b*(right + 2*left)/(3*(right + left)).
    s_centroid = B * (right + 2 * left) / (3 * (right + left)) - B / 2
    D, E, _ = _camber_case(gamma, d0)
    assert D == pytest.approx(area / B, abs=1e-15)
    assert 0.5 * B * E / D == pytest.approx(s_centroid, abs=1e-15)
    assert s_centroid < 0  # towards the deeper (loaded) edge at s = -b/2


def test_triangle_by_hand():
    """One edge touches: a triangle of depth d0 + h and width (d0 + h)/sin(gamma)."""
    gamma, d0 = 5.0, 0.002
    sin_g = np.sin(np.radians(gamma))
    h = 0.5 * B * sin_g
    depth = d0 + h
    width = depth / sin_g
    assert width < B  # only one edge is in contact
    area = depth * width / 2
    s_centroid = -B / 2 + width / 3
    D, E, _ = _camber_case(gamma, d0)
    # The smoothing of the positive part removes 0.1*eps^2/sin(gamma) of the area.
    removed = 0.1 * EPS**2 / (2 * h)
    assert area / B - D == pytest.approx(removed, rel=1e-9)
    # The removed sliver lies at the shallow end of the triangle, about 2/3 of its
    # width from the centroid: the centroid moves by that moment towards the edge.
    shift = removed * B * (2 * width / 3) / area
    assert 0 < s_centroid - 0.5 * B * E / D < 1.2 * shift


@pytest.mark.filterwarnings("ignore::scipy.integrate.IntegrationWarning")
def test_moments_match_quadrature():
    """D and E against adaptive quadrature of the smoothed positive part."""
    rng = np.random.default_rng(11)

    def g(u):
        return float(positive_part(u, EPS))

    for _ in range(300):
        h = rng.choice([-1, 1]) * 10 ** rng.uniform(-9, -1.5)
        d0 = rng.uniform(-2, 3) * max(abs(h), EPS)
        kinks = sorted({t for t in (d0 / h, (d0 - EPS) / h) if -1 < t < 1})
        opts = dict(points=kinks or None, epsabs=1e-18, epsrel=1e-13, limit=200)
        D_ref = 0.5 * quad(lambda t, d0=d0, h=h: g(d0 - h * t), -1, 1, **opts)[0]
        E_ref = 0.5 * quad(lambda t, d0=d0, h=h: t * g(d0 - h * t), -1, 1, **opts)[0]
        D, E, J = _DE(d0, h)
        scale = max(EPS, abs(h))
        assert abs(D - D_ref) < 1e-9 * scale and abs(E - E_ref) < 1e-9 * scale
        assert np.all(np.isfinite(J))
        assert D >= 0 and abs(E) <= D + 1e-18


@pytest.mark.parametrize(
    "d0, h",
    [
        (0.0, 0.0),  # first contact, upright
        (EPS, 0.0),
        (-0.01, 0.0),  # in the air
        (-0.01, 0.004),
        (0.004, 0.004),  # trapezoid meets triangle
        (0.004 + EPS, 0.004),  # the exact trapezoid begins
        (1e-5, TAYLOR_FRACTION * EPS),  # Taylor branch ends
        (0.02, -0.03),
    ],
)
def test_finite_at_branch_points(d0, h):
    D, E, J = _DE(d0, h)
    assert np.isfinite(D) and np.isfinite(E) and np.all(np.isfinite(J))


@pytest.mark.parametrize(
    "d0, h",
    [
        (0.004 + EPS, 0.004),  # exact trapezoid | divided differences
        (1e-5, TAYLOR_FRACTION * EPS),  # divided differences | Taylor
        (0.5 * EPS, TAYLOR_FRACTION * EPS),
    ],
)
def test_continuous_across_branch_switches(d0, h):
    """Values and derivatives agree on both sides of each switch."""
    delta = 1e-13
    below, above = _DE(d0 - delta, h - delta), _DE(d0 + delta, h + delta)
    assert below[0] == pytest.approx(above[0], abs=1e-12)
    assert below[1] == pytest.approx(above[1], abs=1e-12)
    np.testing.assert_allclose(below[2], above[2], atol=1e-5)


def _lateral_offset(gamma_deg: float, d0: float) -> float:
    """(Q - P) along the wheel axis for a wheel on the flat road."""
    g = np.radians(gamma_deg)
    eyR = np.array([0.0, np.cos(g), np.sin(g)])
    M = np.array([0.0, 0.0, R0 * np.cos(g) - d0])
    F = contact_function(Plane(), ContactOptions())
    out = dict(zip(F.name_out(), F(M, eyR, np.zeros(3), np.zeros(3), R0, B, 0.06, 0.06, 0.5),
                   strict=True))  # fmt: skip
    Q, P = np.array(out["Q"]).ravel(), np.array(out["P"]).ravel()
    # the loaded edge: the tread edge that lies lower
    er = np.cross([1.0, 0.0, 0.0], eyR)
    edges = [M - R0 * er + s * eyR for s in (-B / 2, B / 2)]
    loaded = -1.0 if edges[0][2] < edges[1][2] else 1.0
    return float((Q - P) @ eyR), loaded


@pytest.mark.parametrize("gamma", [-8.0, -2.0, 1.0, 4.0, 10.0])
def test_static_contact_point_moves_towards_loaded_edge(gamma):
    deep, shallow = _lateral_offset(gamma, 0.03), _lateral_offset(gamma, 0.003)
    for offset, loaded in (deep, shallow):
        assert np.sign(offset) == loaded
    # Less deflection, more of the load at the edge (triangle: a third from it).
    assert abs(shallow[0]) > abs(deep[0])
    assert abs(shallow[0]) < B / 2


def test_upright_wheel_has_no_offset():
    offset, _ = _lateral_offset(0.0, 0.02)
    assert offset == 0.0
