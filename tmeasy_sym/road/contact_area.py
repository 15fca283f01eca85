"""Equivalent deflection of a cambered tire: the deflected area and its centroid.

Across the tread (coordinate ``s`` along the wheel axis, ``-b/2 <= s <= b/2``)
the undeflected contour of a tire with camber gamma lies ``d(s) = d0 - s*sin(gamma)``
below the track plane (penetration measured along the track normal en; ``d0``
at the tread centre).  With ``t = 2 s/b`` and ``h = sin(gamma)*b/2`` the
penetration is ``d0 - h*t`` on ``-1 <= t <= 1``, and the tire is deflected
where it is positive:

- both edges touch (``d0 - |h| >= 0``): the deflected area is a trapezoid, the
  equivalent deflection is ``d0`` and the centroid lies at ``t = -h/(3*d0)``;
- one edge touches (``|d0| < |h|``): a triangle of height ``d0 + |h|`` and
  width ``(d0 + |h|)/|h|`` (in t), equivalent deflection
  ``(d0 + |h|)^2/(4*|h|)``, centroid a third of the way in from the loaded edge.

One formula covers both: with a positive part ``g``, the equivalent
deflection (the height of the rectangle of width b with the same area) and
the first moment are

    D = 1/2 * integral_{-1}^{1} g(d0 - h t) dt,   E = 1/2 * integral t g(d0 - h t) dt,

and the centroid is at ``t = E/D``.  With the exact ``g = max(u, 0)`` these
are C1 in (d0, h) except at h = 0 (upright), where D = max(d0, 0) has a kink
at first contact.  We take ``g`` = :func:`~tmeasy_sym.laws.smooth.smooth_positive`
with a small width ``eps`` (exactly ``u`` for ``u >= eps``): then D and E are
C3 everywhere, also at first contact of an upright tire, and exact (the
trapezoid formulas to the last bit) whenever the whole tread is at least
``eps`` deep.  In the triangle case D is below the exact value by at most
``0.1*eps^2/(2*|h|)`` (the area the smoothing removes), e.g. 1.4e-7 m for
eps = 0.1 mm, b = 0.2 m and 2 degrees camber.

The integrals are divided differences of the antiderivatives G, H of g (for
``|h| >= h_taylor``) and their Taylor expansion about h = 0 (below): no 0/0
and no cancellation, finite derivatives everywhere.
"""

from __future__ import annotations

import casadi as ca

#: Below |h| = TAYLOR_FRACTION*eps the moments use their Taylor expansion.
TAYLOR_FRACTION = 1e-3


def _unit(u, eps):
    return ca.fmin(ca.fmax(u / eps, 0.0), 1.0)


def positive_part(u, eps):
    """g(u): 0 for u <= 0, ``eps*U^3 (6 - 8U + 3U^2)`` (U = u/eps) below eps, u above."""
    U = _unit(u, eps)
    return ca.if_else(u >= eps, u, eps * U**3 * (6.0 - U * (8.0 - 3.0 * U)))


def _g1(u, eps):
    U = _unit(u, eps)
    return ca.if_else(u >= eps, 1.0, U**2 * (18.0 - U * (32.0 - 15.0 * U)))


def _g2(u, eps):
    U = _unit(u, eps)
    return ca.if_else(u >= eps, 0.0, U * (36.0 - U * (96.0 - 60.0 * U)) / eps)


def _G(u, eps):
    """Antiderivative of g, G(0) = 0; ``u^2/2 - eps^2/10`` above eps."""
    U = _unit(u, eps)
    band = eps**2 * U**4 * (1.5 - U * (1.6 - 0.5 * U))
    return ca.if_else(u >= eps, 0.5 * u * u - 0.1 * eps**2, band)


_H_EPS = 0.3 - 1.6 / 6.0 + 0.5 / 7.0  # H(eps)/eps^3


def _H(u, eps):
    """Antiderivative of G, H(0) = 0."""
    U = _unit(u, eps)
    band = eps**3 * U**5 * (0.3 - U * (1.6 / 6.0 - U * 0.5 / 7.0))
    v = u - eps
    # Above eps: H(eps) + integral_eps^u (w^2/2 - eps^2/10) dw, in powers of v.
    above = eps**3 * _H_EPS + v * (0.4 * eps**2 + v * (0.5 * eps + v / 6.0))
    return ca.if_else(u >= eps, above, band)


def deflection_moments(d0, h, eps: float):
    """Equivalent deflection D [m] and first moment E [m] of a cambered tread.

    Parameters
    ----------
    d0 : penetration of the tread centre along the track normal [m]
    h : ``sin(gamma)*b/2``, half the height difference of the edges [m]
    eps : smoothing width of the positive part [m], > 0

    Returns
    -------
    D : float or casadi expression
        Equivalent deflection [m], >= 0 (mean positive penetration).
    E : float or casadi expression
        First moment [m]; the centroid lies at ``t = E/D`` (t = 2 s/b), on
        the side of the loaded edge: E has the sign of -h.
    """
    full = d0 - ca.fabs(h) >= eps
    large = h * h >= (TAYLOR_FRACTION * eps) ** 2
    hs = ca.if_else(large, h, TAYLOR_FRACTION * eps)  # nonzero in the inactive branch
    up, lo = d0 + hs, d0 - hs
    G_up, G_lo = _G(up, eps), _G(lo, eps)
    D_dd = (G_up - G_lo) / (2.0 * hs)
    E_dd = 0.5 * ((_H(up, eps) - _H(lo, eps)) / (hs * hs) - (G_up + G_lo) / hs)
    D_taylor = positive_part(d0, eps) + h * h * _g2(d0, eps) / 6.0
    E_taylor = -h * _g1(d0, eps) / 3.0
    D = ca.if_else(full, d0, ca.if_else(large, D_dd, D_taylor))
    E = ca.if_else(full, -h / 3.0, ca.if_else(large, E_dd, E_taylor))
    return D, E


def centroid_fraction(D, E, floor: float = 1e-12):
    """Centroid ``t = E/D`` in [-1, 1] (t = 2 s/b) [-], finite where D ~ 0.

    Below ``D = floor`` [m] (no contact) the ratio ``E/floor`` is used, which
    tends to 0 with the area: the point is irrelevant there (no load).
    """
    return E / ca.fmax(D, floor)
