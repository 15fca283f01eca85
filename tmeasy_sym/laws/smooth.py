"""Smooth regularizations of the model's singular points.

TMeasy needs ``|x|`` (of the wheel's transport velocity ``rD*Omega``) and the
Euclidean norm of the normalized slips.  Both are non-differentiable at zero,
and CasADi's ``sqrt`` of a sum of squares gives NaN derivatives there.

We use one construction for both: the exact value outside a ball of radius
``eps`` and, inside it, the even polynomial

    p(r) = eps * (15/8 u^2 - 5/4 u^4 + 3/8 u^6),   u = r/eps,

which matches ``r`` with its first and second derivatives at ``r = eps`` and
is 0 with zero slope at ``r = 0``.  So the regularized function is C2, exact
at zero and exact for ``r >= eps`` (the paper's form is recovered there to the
last bit), and it never exceeds the exact value by more than

    0 <= r - p(r) <= SMOOTH_ABS_MAX_ERROR * eps   (about 0.1412 * eps).

With ``eps = 0`` the exact, non-smooth form is used; at the origin, where the
norm has no derivative and the direction is undefined, it gives the norm 0
with derivative 0 and the direction weights (1/2, 1/2) (as Chrono does), with
no 0/0 in any branch, so values and Jacobians stay finite.
"""

from __future__ import annotations

import casadi as ca

#: max over 0 <= u <= 1 of u - (15/8 u^2 - 5/4 u^4 + 3/8 u^6), computed in tests.
SMOOTH_ABS_MAX_ERROR = 0.1412


def _nonzero(r2):
    """``r2`` where it is > 0, else 1: a denominator that is never 0."""
    return ca.if_else(r2 > 0, r2, 1.0)


def _inner(r2, eps):
    """The blending polynomial as a function of r^2 (no square root)."""
    t = r2 / eps**2
    return eps * t * (15.0 / 8.0 - t * (5.0 / 4.0 - t * 3.0 / 8.0))


def smooth_norm(x, y, eps: float):
    """Regularized ``sqrt(x^2 + y^2)``, exact for norms >= eps.

    Parameters
    ----------
    x, y : casadi.SX | casadi.MX | float
        Components (same unit as ``eps``).
    eps : float
        Radius of the smoothing ball, >= 0.  ``eps = 0`` gives the exact norm.

    Returns
    -------
    Regularized norm, >= 0, C2 in (x, y) for eps > 0.
    """
    r2 = x * x + y * y
    if eps == 0:
        # |(x, y)| has no derivative at 0; the branches give it 0 there instead of
        # the 0/0 of sqrt's, and each branch is finite everywhere.
        return ca.if_else(r2 > 0, ca.sqrt(_nonzero(r2)), 0.0)
    # sqrt(fmax(.)) keeps the inactive branch finite, with zero derivative, at 0.
    return ca.if_else(r2 >= eps**2, ca.sqrt(ca.fmax(r2, eps**2)), _inner(r2, eps))


def smooth_abs(x, eps: float):
    """Regularized ``|x|``, exact for ``|x| >= eps`` and at 0.

    Parameters
    ----------
    x : casadi.SX | casadi.MX | float
        Argument (same unit as ``eps``).
    eps : float
        Half width of the smoothing interval, >= 0.  ``eps = 0`` gives ``fabs``.
    """
    if eps == 0:
        return ca.fabs(x)
    return ca.if_else(ca.fabs(x) >= eps, ca.fabs(x), _inner(x * x, eps))


def direction_weights(x, y, eps: float, wx0: float = 0.5):
    """Squared direction cosines ``(cos^2 phi, sin^2 phi)`` of the vector (x, y).

    Exactly ``x^2/r^2`` and ``y^2/r^2`` for ``r >= eps``; inside the ball they
    blend C2-smoothly to ``(wx0, 1 - wx0)`` at ``r = 0``, where the direction
    is undefined.  They always add up to 1.

    Parameters
    ----------
    x, y : casadi.SX | casadi.MX | float
        Components of the normalized slip.
    eps : float
        Radius of the blending ball; 0 gives the exact weights, and
        ``(wx0, 1 - wx0)`` at the origin itself.
    wx0 : float
        ``cos^2 phi`` used at the origin.
    """
    r2 = x * x + y * y
    if eps == 0:
        # exact away from the origin; at it, where the direction is undefined, the
        # 45-degree blend (wx0, 1 - wx0), without the 0/0 in either branch.
        den = _nonzero(r2)
        return (
            ca.if_else(r2 > 0, x * x / den, wx0),
            ca.if_else(r2 > 0, y * y / den, 1.0 - wx0),
        )
    t = ca.fmin(r2 / eps**2, 1.0)
    g = eps**2 * (1.0 - t) ** 3
    den = r2 + g
    return (x * x + g * wx0) / den, (y * y + g * (1.0 - wx0)) / den


def smooth_positive(x, eps: float):
    """Regularized ``max(x, 0)``: exactly 0 for x <= 0, exactly x for x >= eps.

    In between, ``eps*(6u^3 - 8u^4 + 3u^5)`` with ``u = x/eps``, which is C2 at
    both joints, increasing and never negative: a force restricted to
    pressure (Fz >= 0) keeps finite derivatives everywhere.
    """
    if eps == 0:
        return ca.fmax(x, 0.0)
    u = ca.fmin(ca.fmax(x / eps, 0.0), 1.0)
    blend = eps * u**3 * (6.0 - u * (8.0 - 3.0 * u))
    return ca.if_else(x >= eps, x, blend)


def smooth_radius(r2, eps: float):
    """Regularized ``sqrt(r2)`` of a sum of squares ``r2 >= 0``, exact for ``r2 >= eps^2``.

    :func:`smooth_norm` for any number of components (the bore torque's
    generalized slip has three): the same polynomial inside the ball, so the
    result is C2 in the components, 0 with zero slope at the origin, and
    ``eps = 0`` gives the exact root with derivative 0 at the origin.

    Parameters
    ----------
    r2 : casadi.SX | casadi.MX | float
        Sum of the squared components (unit of ``eps`` squared).
    eps : float
        Radius of the smoothing ball, >= 0.
    """
    if eps == 0:
        return ca.if_else(r2 > 0, ca.sqrt(_nonzero(r2)), 0.0)
    return ca.if_else(r2 >= eps**2, ca.sqrt(ca.fmax(r2, eps**2)), _inner(r2, eps))


def smooth_sign(x, eps: float):
    """Regularized ``sign(x)``, exact for ``|x| >= eps``.

    Inside, the odd quintic ``(15u - 10u^3 + 3u^5)/8`` (``u = x/eps``): 0 at 0
    with slope ``15/(8*eps)``, and +-1 with zero first and second derivative
    at ``|x| = eps`` (its slope ``15/8 (1 - u^2)^2`` is never negative).  So it
    is C2, odd, monotonic and bounded by 1.  ``eps = 0`` gives ``sign`` (0 at 0).
    """
    if eps == 0:
        return ca.sign(x)
    u = ca.fmin(ca.fmax(x / eps, -1.0), 1.0)
    inner = u * (15.0 - u * u * (10.0 - 3.0 * u * u)) / 8.0
    return ca.if_else(ca.fabs(x) >= eps, ca.sign(x), inner)
