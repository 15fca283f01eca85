"""Load dependence of the characteristic values (docs/model/load.md; TMeasy [1]).

Values are given at the nominal load FzN (``y1``) and at 2*FzN (``y2``);
``q = Fz/FzN``.  Works alike on floats and CasADi expressions.
"""

from __future__ import annotations


def force_like_per_load(y1, y2, q):
    """Force-like value divided by q: ``2*y1 - y2/2 - (y1 - y2/2)*q`` [N].

    The forces of the characteristic are homogeneous of degree one in the
    force-like values, so the model works with this ratio and multiplies the
    force by q at the end; that keeps dF0/FM finite at Fz = 0.
    """
    return 2.0 * y1 - 0.5 * y2 - (y1 - 0.5 * y2) * q


def force_like(y1, y2, q):
    """Force-like value (dF0, FM, FS) at load ratio q [N]."""
    return q * force_like_per_load(y1, y2, q)


def slip_like(x1, x2, q):
    """Slip-like value (sM, sS) at load ratio q: ``x1 + (x2 - x1)*(q - 1)`` [-]."""
    return x1 + (x2 - x1) * (q - 1.0)
