"""The shapes of the steady-state characteristic between maximum and sliding.

The curves themselves are :mod:`tmeasy_sym.model.characteristic`; the
parameters check a shape name against :data:`SHAPES` here.
"""

from __future__ import annotations

from ..errors import ParameterError

SHAPES = ("cubic", "parabolic")


def check_shape(shape: str) -> str:
    """Return ``shape`` if it is a known shape, else raise ``ParameterError``."""
    if shape not in SHAPES:
        raise ParameterError("shape", shape, f"must be one of {', '.join(SHAPES)}")
    return shape
