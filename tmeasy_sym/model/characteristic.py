"""The TMeasy steady-state characteristic F(s) and its global derivative F/s.

docs/model/characteristic.md; reference [1] of the paper (Hirschberg, Rill, Weinfurter 2007)
for the "cubic" shape, Rill's book and Project Chrono for the "parabolic" one.

Five values describe one characteristic: initial slope ``dF0`` [N], maximum
``FM`` [N] at slip ``sM`` [-], sliding force ``FS`` [N] reached at ``sS`` [-].
All functions work alike on CasADi SX, MX and plain floats, and the five
values may themselves be symbolic.
"""

from __future__ import annotations

import casadi as ca

from ..laws.shapes import SHAPES, check_shape

__all__ = ["SHAPES", "check_shape", "force", "global_derivative", "transition_margin"]


def _segment1(s, dF0, FM, sM):
    """f on 0 <= s <= sM: closed form, smooth at s = 0 with f(0) = dF0 (eq. 24)."""
    sigma = s / sM
    return dF0 / (1.0 + sigma * (sigma + dF0 * sM / FM - 2.0))


def _cubic_middle(s, FM, sM, FS, sS):
    """F on sM < s <= sS for the cubic transition of [1]."""
    tau = (s - sM) / (sS - sM)
    return FM - (FM - FS) * tau * tau * (3.0 - 2.0 * tau)


def _first_parabola(dF0, FM, sM):
    """Curvature a of the parabolic transition's first parabola, F = FM - a*(s - sM)^2."""
    return FM * FM / (dF0 * sM**3)


def transition_margin(dF0, FM, sM, FS, sS):
    """Where the parabolic transition's two parabolas join, relative to sS [-].

    ``(a*(sS - sM)**2 - (FM - FS))/FM`` with ``a`` the first parabola's
    curvature: positive exactly where they join before sS (the joining slip
    s* of :func:`_parabolic_middle` below sS), negative or zero where the
    shape falls back to the cubic.  The same for the normalized values of
    one axis (hx cancels).  At zero the force jumps with the values, not
    with the slip: an optimizer that crosses it cycles (the fit holds it on
    one side, docs/model/fit.md).
    """
    return (_first_parabola(dF0, FM, sM) * (sS - sM) ** 2 - (FM - FS)) / FM


def _parabolic_middle(s, dF0, FM, sM, FS, sS):
    """F on sM < s <= sS for the two parabolas of Rill's book and Chrono.

    Falls back to the cubic where the joining slip s* lies beyond sS
    (:func:`transition_margin` <= 0).
    """
    a = _first_parabola(dF0, FM, sM)
    s_star = sM + (FM - FS) / (a * (sS - sM))
    # Both parabolas are evaluated with a guarded denominator; if_else picks one.
    b = a * (s_star - sM) / ca.fmax(sS - s_star, 1e-12 * sS)
    first = FM - a * (s - sM) ** 2
    second = FS + b * (sS - s) ** 2
    parabolic = ca.if_else(s <= s_star, first, second)
    return ca.if_else(s_star < sS, parabolic, _cubic_middle(s, FM, sM, FS, sS))


def global_derivative(s, dF0, FM, sM, FS, sS, shape: str = "cubic"):
    """Global derivative f(s) = F(s)/s of the characteristic for s >= 0 [N].

    Never divides by s at s = 0: the first segment uses its closed form (its
    denominator is >= 1 for every s >= 0 when dF0 >= 2*FM/sM), the other two
    divide by a slip bounded below by sM, so every branch stays finite.

    Parameters
    ----------
    s : casadi.SX | casadi.MX | float
        Slip magnitude, >= 0 [-].
    dF0, FM, sM, FS, sS : float or symbolic
        Characteristic values [N], [N], [-], [N], [-].
    shape : {"cubic", "parabolic"}
        Transition between maximum and sliding.

    Returns
    -------
    f(s) [N]; F(s) = s * f(s).
    """
    check_shape(shape)
    if shape == "cubic":
        middle = _cubic_middle(ca.fmax(s, sM), FM, sM, FS, sS)
    else:
        middle = _parabolic_middle(ca.fmax(s, sM), dF0, FM, sM, FS, sS)
    return ca.if_else(
        s <= sM,
        _segment1(s, dF0, FM, sM),
        ca.if_else(s <= sS, middle / ca.fmax(s, sM), FS / ca.fmax(s, sS)),
    )


def force(s, dF0, FM, sM, FS, sS, shape: str = "cubic"):
    """Characteristic force F(s) [N], odd in s (F(-s) = -F(s)).

    Parameters are those of :func:`global_derivative`; ``s`` may be negative.
    """
    return s * global_derivative(ca.fabs(s), dF0, FM, sM, FS, sS, shape)
