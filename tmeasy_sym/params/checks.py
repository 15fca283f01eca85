"""The one finite-number check of the project, and its signed variants.

Every public boundary that takes a number (parameters, scenarios, roads,
problems) checks it here, so the rule and its message are the same
everywhere: a bool or a non-number is "not a real number", NaN and inf are
"not finite", each raised as :class:`~tmeasy_sym.errors.ParameterError`
naming the field, the value and the rule.  :func:`require_range` adds a
documented finite range (every value a user gives has one, so that no input
can overflow the model or ask for unbounded work) and
:func:`require_count` a whole number within bounds.
"""

from __future__ import annotations

import math
from numbers import Real
from typing import Any

from ..errors import ParameterError


def require_finite(name: str, value: Any) -> float:
    """``value`` as a float if it is a finite real number.

    Parameters
    ----------
    name : str
        The field's name, for the message.
    value : Any
        A Python or NumPy number (bool is refused).

    Raises
    ------
    ParameterError
        "must be a real number" or "must be finite".
    """
    if isinstance(value, bool) or not isinstance(value, Real):
        raise ParameterError(name, value, "must be a real number")
    if not math.isfinite(value):
        raise ParameterError(name, value, "must be finite")
    return float(value)


def require_positive(name: str, value: Any) -> float:
    """``value`` as a float if it is finite and > 0 (else ParameterError)."""
    number = require_finite(name, value)
    if not number > 0:
        raise ParameterError(name, value, "must be > 0")
    return number


def require_nonnegative(name: str, value: Any) -> float:
    """``value`` as a float if it is finite and >= 0 (else ParameterError)."""
    number = require_finite(name, value)
    if not number >= 0:
        raise ParameterError(name, value, "must be >= 0")
    return number


def range_text(lo: float, hi: float, unit: str = "", *, lo_open: bool = False) -> str:
    """``"(0, 1e+06] N"``: the interval ``lo < x <= hi`` (``lo <= x`` unless ``lo_open``)."""
    text = f"{'(' if lo_open else '['}{lo:g}, {hi:g}]"
    return f"{text} {unit}" if unit else text


def require_range(
    name: str, value: Any, lo: float, hi: float, unit: str = "", *, lo_open: bool = False
) -> float:
    """``value`` as a float if it is finite and within ``[lo, hi]`` (``(lo, hi]``).

    Parameters
    ----------
    name : str
        The field (or option) the user gave, for the message.
    value : Any
        A Python or NumPy number.
    lo, hi : float
        The bounds; ``hi`` is always included.
    unit : str
        The unit, for the message.
    lo_open : bool
        ``lo`` itself is refused.

    Raises
    ------
    ParameterError
        Not a finite real number, or "must lie in (lo, hi] unit".
    """
    number = require_finite(name, value)
    if not ((number > lo if lo_open else number >= lo) and number <= hi):
        raise ParameterError(
            name, value, f"must lie in {range_text(lo, hi, unit, lo_open=lo_open)}"
        )
    return number


def require_count(name: str, value: Any, lo: int, hi: int) -> int:
    """``value`` as an int if it is a whole number in ``[lo, hi]`` (floats like 3.0 too)."""
    if isinstance(value, bool) or not isinstance(value, Real):
        raise ParameterError(name, value, "must be a whole number")
    if not math.isfinite(value) or value != int(value):
        raise ParameterError(name, value, f"must be a whole number in [{lo}, {hi}]")
    if not lo <= value <= hi:
        raise ParameterError(name, value, f"must be a whole number in [{lo}, {hi}]")
    return int(value)
