"""Road friction along the stop for the braking OCP: a mu-jump.

The road friction ``mu`` is a tire value (``TireParameters.mu``, an NLP
parameter).  A friction *profile* (``tmeasy_sym.road.friction.FrictionProfile``,
a factor on ``mu`` as a smooth function of the distance x) is structure: it
changes the model's expressions.  It is the problem's
(``BrakingProblem.friction``) and every part takes it from there, explicitly:
the solver (``BrakingSolver(..., friction=...)``, cached per road), the
start state, the baselines and the replay.

:func:`mu_jump` reads the ``--mu-jump X:MU1,MU2[,WIDTH]`` of ``tmeasy braking``;
:func:`profile_bound` is the point-mass bound over the profile.
"""

from __future__ import annotations

import math

import numpy as np

from tmeasy_sym.errors import ParameterError

#: Default length [m] of the friction step of :func:`mu_jump`.
JUMP_WIDTH = 1.0


def mu_jump(spec: str, tire):
    """A FrictionProfile from ``"X:MU1,MU2[,WIDTH]"``: road friction MU1 before x = X [m],
    MU2 after, a C2 step WIDTH [m] long (default JUMP_WIDTH) centred at X.

    The profile is a factor on the tire's ``mu``, so its levels are MU1/mu and
    MU2/mu: the road friction itself is MU1 and MU2 whatever ``--set mu`` says.

    Raises
    ------
    ParameterError
        field "mu_jump": not of the form X:MU1,MU2[,WIDTH], or values the profile refuses.
    """
    from tmeasy_sym.road.friction import FrictionProfile

    rule = "must be X:MU1,MU2[,WIDTH] (distance [m], road friction before and after, step [m])"
    try:
        x_text, rest = spec.split(":")
        values = [float(v) for v in rest.split(",")]
        x = float(x_text)
    except ValueError:
        raise ParameterError("mu_jump", spec, rule) from None
    if len(values) not in (2, 3) or not all(math.isfinite(v) for v in [x, *values]):
        raise ParameterError("mu_jump", spec, rule)
    width = values[2] if len(values) == 3 else JUMP_WIDTH
    if not (values[0] > 0 and values[1] > 0 and width > 0):
        raise ParameterError("mu_jump", spec, "MU1, MU2 and WIDTH must be > 0")
    mu = float(tire.mu)
    return FrictionProfile.steps(x=[x], factors=[values[0] / mu, values[1] / mu], width=width)


def profile_bound(v0: float, a_of_factor, friction, a_brake: float) -> float:
    """Point-mass stop [m] over a friction profile: int_0^d a(x) dx = v0^2/2.

    a(x) = min(a_of_factor(friction(x)), a_brake), with ``a_of_factor(f)`` the
    grip deceleration [m/s^2] at the factor f on mu (applied to arrays).  Integrated with the
    trapezoid rule on steps of width/200 (the steps are C2 and 1/2 of the
    width in their own scale is resolved to 1e-6) and linear within the last.
    """
    levels = friction.levels()
    a_min = min(min(a_of_factor(f), a_brake) for _, _, f in levels)
    if not a_min > 0:
        raise ParameterError("friction", friction, "gives no deceleration on some stretch")
    d_max = v0**2 / (2 * a_min)
    dx = friction.width / 200.0
    x = np.arange(0.0, d_max + 2 * dx, dx)
    a = np.minimum(a_of_factor(np.asarray(friction(x), dtype=float)), a_brake)
    work = np.concatenate([[0.0], np.cumsum(0.5 * (a[1:] + a[:-1]) * dx)])
    return float(np.interp(v0**2 / 2, work, x))
