"""Rules of the optional moment data of a tire (docs/model/moments.md).

Kept apart from :mod:`.parameters` so that the tire class stays readable; the
functions take a :class:`~tmeasy_sym.params.parameters.TireParameters` and
raise :class:`~tmeasy_sym.errors.ParameterError` naming the field, its value
and the rule.  Trail values and the rolling resistance coefficient are linear
in the load between FzN and 2*FzN (as Chrono interpolates them), so their
rules are checked at the ends of the validated load range and on a grid.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import ParameterError
from ..laws.load import slip_like

#: Fields of the pneumatic trail at FzN; the twins at 2*FzN end in ``_2``.
TRAIL_NAMES = ("nL0", "sy0", "syE")


def _group(tire: Any, names: tuple[str, ...], what: str) -> bool:
    """True if every field of ``names`` is given, False if none; else ParameterError."""
    given = [getattr(tire, n) is not None for n in names]
    if any(given) and not all(given):
        missing = next(n for n, g in zip(names, given, strict=True) if not g)
        raise ParameterError(missing, None, f"the {what} values are given all or none")
    return all(given)


def _loads(tire: Any, load_dependent: bool) -> list[float]:
    if not load_dependent:
        return [tire.FzN]
    lo, hi = tire.load_range
    return [float(Fz) for Fz in (*np.linspace(lo, hi, 21), tire.FzN, 2.0 * tire.FzN)]


def _linear(tire: Any, name: str, Fz: float) -> float:
    """Value of ``name`` at load Fz, linear between FzN and 2*FzN (constant without twin)."""
    twin = getattr(tire, name + "_2", None)
    value = getattr(tire, name)
    return value if twin is None else float(slip_like(value, twin, Fz / tire.FzN))


def check_trail(tire: Any) -> None:
    """The pneumatic trail: complete groups, vertical data, 0 < sy0 < syE, nL0 > 0."""
    base = _group(tire, TRAIL_NAMES, "pneumatic trail")
    twins = _group(tire, tuple(n + "_2" for n in TRAIL_NAMES), "pneumatic trail (2*FzN)")
    if twins and not base:
        raise ParameterError("nL0_2", tire.nL0_2, "needs the trail values at FzN")
    if not base:
        return
    if tire.cz1 is None:
        raise ParameterError(
            "nL0",
            tire.nL0,
            "the aligning torque needs the contact length, hence the vertical stiffness:"
            " give cz1 and cz2",
        )
    for Fz in _loads(tire, twins):
        nL0, sy0, syE = (_linear(tire, n, Fz) for n in TRAIL_NAMES)
        at = f" (at Fz = {Fz:.6g} N)" if twins else ""
        if not nL0 > 0:
            raise ParameterError("nL0", tire.nL0, f"gives nL0 = {nL0:.6g} <= 0{at}")
        if not 0 < sy0 < syE:
            raise ParameterError(
                "sy0", tire.sy0, f"gives sy0 = {sy0:.6g}, must lie in (0, syE = {syE:.6g}){at}"
            )


def check_rolling_resistance(tire: Any) -> None:
    """fR_2 needs fR; fR >= 0 over the validated load range."""
    if tire.fR is None:
        if tire.fR_2 is not None:
            raise ParameterError("fR_2", tire.fR_2, "needs fR, the coefficient at FzN")
        return
    for Fz in _loads(tire, tire.fR_2 is not None):
        value = _linear(tire, "fR", Fz)
        if not value >= 0:
            raise ParameterError("fR_2", tire.fR_2, f"gives fR = {value:.6g} < 0 at {Fz:.6g} N")


def weight_critical_ratio(w1: float, w2: float) -> float:
    """Load ratio q* above which Chrono holds the rising radius weight constant.

    With lambda(q) = w1 + (w2 - w1)*(q - 1), the deflection term (1 - lambda)*q
    of rD = r0 - (1 - lambda)*dz (dz about proportional to q) is largest at
    q* = (1 + w2 - 2*w1)/(2*(w2 - w1)); beyond it rD would grow with the load.
    Infinite when the weight does not rise (w2 <= w1).
    """
    return (1.0 + w2 - 2.0 * w1) / (2.0 * (w2 - w1)) if w2 > w1 else float("inf")


def check_radius_weight(tire: Any) -> None:
    """lambda(Fz) stays in [0, 1] from Fz = 0 to the end of the validated range."""
    w1, w2 = tire.rD_weight, tire.rD_weight_2
    if w2 is None:
        return
    at_zero = 2.0 * w1 - w2
    if not 0 <= at_zero <= 1:
        raise ParameterError(
            "rD_weight_2", w2, f"gives lambda = {at_zero:.6g} at Fz = 0, must lie in [0, 1]"
        )
    q_hi = min(tire.load_range[1] / tire.FzN, weight_critical_ratio(w1, w2))
    at_hi = w1 + (w2 - w1) * (q_hi - 1.0)
    if not 0 <= at_hi <= 1:
        raise ParameterError(
            "rD_weight_2", w2, f"gives lambda = {at_hi:.6g} at q = {q_hi:.6g}, must lie in [0, 1]"
        )


def check_moment_data(tire: Any) -> None:
    """Every rule of the optional moment, cap and radius-weight fields."""
    check_trail(tire)
    check_rolling_resistance(tire)
    check_radius_weight(tire)
    if tire.Fz_cap is not None and not tire.Fz_cap > tire.FzN:
        raise ParameterError("Fz_cap", tire.Fz_cap, f"must be > FzN = {tire.FzN:g} N")
