"""The one finite-number check of the project, and its signed variants.

Every public boundary that takes a number (parameters, scenarios, roads,
problems) checks it here, so the rule and its message are the same
everywhere: a bool or a non-number is "not a real number", NaN and inf are
"not finite", each raised as :class:`~tmeasy_sym.errors.ParameterError`
naming the field, the value and the rule.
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
