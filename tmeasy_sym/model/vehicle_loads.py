"""Gravity and the load transfer of the two-track vehicle: :mod:`tmeasy_sym.laws.vehicle_loads`.

By its former name.
"""

from __future__ import annotations

from ..laws.vehicle_loads import (
    LEFT,
    WHEELS,
    gravity_in_body,
    static_wheel_loads,
    wheel_loads,
    wheel_positions,
)

__all__ = [
    "LEFT",
    "WHEELS",
    "gravity_in_body",
    "static_wheel_loads",
    "wheel_loads",
    "wheel_positions",
]
