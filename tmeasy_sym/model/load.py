"""Load dependence of the characteristic values: :mod:`tmeasy_sym.laws.load` (former name)."""

from __future__ import annotations

from ..laws.load import force_like, force_like_per_load, slip_like

__all__ = ["force_like", "force_like_per_load", "slip_like"]
