"""Default ranges that keep the rules of the tire's characteristic.

A characteristic (dF0, FM, sM, FS, sS of an axis) obeys ``FS <= FM``,
``sM < sS`` and, without Chrono's repair, ``dF0*sM >= 2*FM``
(:class:`tmeasy_sym.params.parameters.TireParameters`).  Each rule bounds one
side of each range it involves -- FS's upper end against FM's lower end, sM's
upper end against sS's lower end, dF0's and sM's lower ends against FM's upper
end -- and no side is bound by two rules, so each rule is fitted on its own:
the sides it binds are shrunk together, by the same fraction, to the largest
that keeps it at the box's worst corner.  The rules are monotone in each
value, so the whole box then keeps them (:mod:`studies.gsa.inputs` says why
this box, not ratios of the values, is sampled).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

from tmeasy_sym.params.parameters import TireParameters

if TYPE_CHECKING:
    from .inputs import Input

#: Relative margin the fitted sides keep from a rule's boundary (rounding of the design).
RULE_MARGIN = 1e-6


def _rules(tire, axis: str, suffix: str):
    """The rules of one characteristic: (the sides they bind, whether values keep them)."""
    dF0, FM, sM, FS, sS = TireParameters.characteristic_names(axis, suffix)
    rules = [
        (((FS, 1), (FM, 0)), lambda v: v[FS] <= v[FM]),
        (((sM, 1), (sS, 0)), lambda v: v[sM] < v[sS]),
    ]
    if tire.repair == "none":
        rules.append((((dF0, 0), (sM, 0), (FM, 1)), lambda v: v[dF0] * v[sM] >= 2 * v[FM]))
    return rules


def fit_to_rules(inputs: Mapping[str, Input], fitted, chosen, tire, spread) -> dict:
    """Bounds of the default ranges (names ``fitted``) that keep the tire's rules.

    Each rule (``FS <= FM``, ``sM < sS``, ``dF0*sM >= 2*FM``, per axis and, for
    a load-dependent tire, also for the values at 2*FzN) binds one side of the
    ranges it involves; the fitted sides of a rule that does not hold at the
    box's worst corner are moved to ``value*(1 -+ t)`` with the largest
    ``t <= spread`` that keeps it (bisection; ``t*(1 - RULE_MARGIN)``).  Sides
    of the other inputs are their bounds; values that are not inputs are the
    chosen ones.

    Parameters
    ----------
    inputs : mapping
        Name -> :class:`~studies.gsa.inputs.Input` of the study.
    fitted : set of str
        The inputs with default ranges (the only ones moved).
    chosen : mapping
        Name -> value in the chosen set (the tire's in its own units: N, -).
    tire : TireParameters
        The chosen tire (its axes, load dependence and ``repair``).
    spread : float
        Relative half-width of the default ranges (0.2).

    Returns
    -------
    dict
        Name -> (low, high) of every fitted input.
    """
    bounds = {n: list(inputs[n].bounds) for n in fitted}
    suffixes = ("", "_2") if tire.load_dependent else ("",)
    for axis in ("x", "y"):
        if not tire.has_axis(axis):
            continue
        for suffix in suffixes:
            for sides, holds in _rules(tire, axis, suffix):
                _fit_rule(bounds, inputs, chosen, spread, sides, holds)
    return {n: (lo, hi) for n, (lo, hi) in bounds.items()}


def _fit_rule(bounds, inputs, chosen, spread, sides, holds) -> None:
    movable = [(n, end) for n, end in sides if n in bounds and chosen[n] > 0]

    def corner(t: float) -> dict:
        values = {}
        for name, end in sides:
            if (name, end) in movable:
                values[name] = chosen[name] * (1 + t if end else 1 - t)
            elif name in inputs and inputs[name].dist == "unif":
                values[name] = inputs[name].bounds[end]
            else:
                values[name] = chosen[name]
        return values

    if not movable or holds(corner(spread)) or not holds(corner(0.0)):
        return  # kept, nothing to move, or broken by other ranges: check_samples says so
    lo, hi = 0.0, spread
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if holds(corner(mid)) else (lo, mid)
    t = lo * (1 - RULE_MARGIN)
    for name, end in movable:
        bounds[name][end] = chosen[name] * (1 + t if end else 1 - t)
