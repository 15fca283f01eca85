"""Road friction along the distance travelled: smooth steps between levels.

A :class:`FrictionProfile` is a *factor* on the tire's road friction ``mu``
(:class:`~tmeasy_sym.params.parameters.TireParameters`): at the distance
``x`` travelled [m] the tire meets

    mu(x) = tire.mu * factor(x).

So ``mu`` stays one symbolic parameter of every Function (sensitivities and
``--set mu=...`` keep working), and the profile is structure: it is part of
the cache key of the Functions and integrators built with it.  With the
default ``mu = mu0`` the factors are the friction relative to the one the
tire data were measured at; for the paper set (mu0 = 1) they are the
friction coefficients themselves.

Between two levels the factor follows the C2 step

    S(u) = u^3 (10 - 15 u + 6 u^2),   u = (x - x_i)/width + 1/2 in [0, 1],

which is 0 and 1 with zero first and second derivatives at its ends: the
step is centred at ``x_i``, ``width`` long, and each level is reached
exactly between the steps (steps may not overlap).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ..errors import ParameterError

_SYMBOLIC = (ca.SX, ca.MX, ca.DM)


def smooth_step(u: Any) -> Any:
    """``u^3 (10 - 15u + 6u^2)`` on [0, 1], 0 below and 1 above (C2)."""
    if isinstance(u, _SYMBOLIC):
        u = ca.fmin(ca.fmax(u, 0.0), 1.0)
    else:
        u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
    return u**3 * (10.0 - u * (15.0 - 6.0 * u))


@dataclass(frozen=True, slots=True, kw_only=True)
class FrictionProfile:
    """Factor on the road friction ``mu`` as a function of the distance x [m].

    Attributes
    ----------
    x : tuple of float
        Centres of the steps [m], increasing, at least ``width`` apart.
    factors : tuple of float
        The factor before the first step, between the steps and after the
        last one (``len(x) + 1`` values, each > 0) [-].
    width : float
        Length of each step [m], > 0.
    """

    x: tuple[float, ...]
    factors: tuple[float, ...]
    width: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "x", _reals("x", self.x))
        object.__setattr__(self, "factors", _reals("factors", self.factors))
        width = _reals("width", (self.width,))[0]
        if not width > 0:
            raise ParameterError("width", self.width, "must be > 0")
        object.__setattr__(self, "width", width)
        if len(self.factors) != len(self.x) + 1:
            raise ParameterError(
                "factors", self.factors, f"needs len(x) + 1 = {len(self.x) + 1} values"
            )
        if not all(f > 0 for f in self.factors):
            raise ParameterError("factors", self.factors, "must all be > 0")
        gaps = np.diff(self.x)
        if np.any(gaps < width):
            raise ParameterError(
                "x", self.x, f"steps must be increasing and at least width = {width:g} m apart"
            )

    @classmethod
    def steps(
        cls, *, x: Sequence[float], factors: Sequence[float], width: float
    ) -> FrictionProfile:
        """Steps at the distances ``x`` [m] between ``factors``, each ``width`` [m] long.

        Example: ``FrictionProfile.steps(x=[20.0], factors=[1.0, 0.3], width=0.5)``
        (dry to wet, 30 % of the friction, 20 m into the manoeuvre).
        """
        return cls(x=tuple(x), factors=tuple(factors), width=width)

    def __call__(self, s: Any) -> Any:
        """The factor at distance ``s`` [m] (float, ndarray or CasADi expression)."""
        value = self.factors[0]
        for xi, hi in zip(self.x, self.factors[1:], strict=True):
            # a blend, not an increment: each level is met to the last bit
            w = smooth_step((s - xi) / self.width + 0.5)
            value = value * (1.0 - w) + hi * w
        return value

    def levels(self) -> tuple[tuple[float, float, float], ...]:
        """``(start, end, factor)`` [m, m, -] of each stretch of constant friction."""
        edges = [-math.inf]
        for xi in self.x:
            edges += [xi - 0.5 * self.width, xi + 0.5 * self.width]
        edges.append(math.inf)
        return tuple((edges[2 * k], edges[2 * k + 1], f) for k, f in enumerate(self.factors))


def _reals(name: str, values: Any) -> tuple[float, ...]:
    try:
        out = tuple(float(v) for v in values)
    except (TypeError, ValueError):
        raise ParameterError(name, values, "must be real numbers") from None
    if not all(math.isfinite(v) for v in out):
        raise ParameterError(name, values, "must be finite")
    return out
