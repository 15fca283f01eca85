"""The tire's longitudinal peak at a load: the force FxM and the slip sxM the OCPs scale by.

The peak of the x characteristic at the wheel load Fz (the load ratio q
and the road's mu/mu0 applied, :func:`tmeasy_sym.model.combined.characteristic_per_load`):
the braking problems scale their forces, slips and deflections by it, the
launch its slip bound, the closed loop its references.  Numbers or CasADi
expressions alike.
"""

from __future__ import annotations

from tmeasy_sym.model.combined import characteristic_per_load, load_ratio
from tmeasy_sym.params.layout import TireValues
from tmeasy_sym.params.parameters import TireParameters


def peak(tv: TireValues, Fz):
    """(q, FxM [N], sxM [-]) at the load Fz [N]: the load ratio and the x peak."""
    q = load_ratio(tv, Fz)
    _, FM, sM, _, _ = characteristic_per_load(tv, "x", q)
    return q, q * FM, sM


def peak_force(tire: TireParameters, tv: TireValues, Fz):
    """FxM [N] at the load Fz [N] (numbers or CasADi expressions)."""
    return peak(tv, Fz)[1]


def peak_slip(tire: TireParameters, tv: TireValues, Fz):
    """sxM [-] at the load Fz [N] (numbers or CasADi expressions)."""
    return peak(tv, Fz)[2]
