"""The smooth regularizations: :mod:`tmeasy_sym.laws.smooth`, by its former name."""

from __future__ import annotations

from ..laws.smooth import (
    SMOOTH_ABS_MAX_ERROR,
    direction_weights,
    smooth_abs,
    smooth_norm,
    smooth_positive,
    smooth_radius,
    smooth_sign,
)

__all__ = [
    "SMOOTH_ABS_MAX_ERROR",
    "direction_weights",
    "smooth_abs",
    "smooth_norm",
    "smooth_positive",
    "smooth_radius",
    "smooth_sign",
]
