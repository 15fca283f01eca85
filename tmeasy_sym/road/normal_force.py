"""Wheel load from the tire deflection (docs/model/contact.md#normal-force, paper section 2.2).

The static part follows Rill's book,

    FzS = a1*dz + a2*dz^2,   a1 = sqrt(2*c1^2 - c2^2),   a2 = (c2^2 - c1^2)/(4*FzN),

where c1, c2 (``cz1``, ``cz2``) are the tangent stiffness dFzS/d(dz) at the
loads FzN and 2*FzN: indeed (dFzS/d(dz))^2 = a1^2 + 4*a2*FzS, which is c1^2 at
FzS = FzN and c2^2 at FzS = 2*FzN.  The dynamic part is a damper on the
deflection rate, with the tire field ``dz`` [N/(m/s)] (the vertical damping;
not to be confused with the deflection, called ``deflection`` here):

    Fz = smooth_positive(FzS(dz) + dz_damping*d(dz)/dt, eps_Fz).

Under ``convention="chrono8"`` the spring is Project Chrono 8's: it forms
the tangent stiffness cz(dz) = a1 + 2*a2*dz of the law above and multiplies
it by the deflection, FzS = cz(dz)*dz = a1*dz + 2*a2*dz^2 (its
``UpdateVerticalStiffness`` and ``GetNormalStiffnessForce``; the a2 term
doubled, docs/model/chrono.md).  Both laws agree where cz1 = cz2 (a2 = 0, the
shipped Chrono sets).

The tire can only push (Fz >= 0).  :func:`~tmeasy_sym.laws.smooth.smooth_positive`
is exact for a pressure of at least ``eps_Fz`` and exactly 0 for tension, and
C2 in between, where it lowers the force by at most 0.198*eps_Fz.  With the
default eps_Fz = 10 N (0.3 % of the paper's FzN) a wheel that is landing or
lifting off loses at most 2 N, and only while it carries less than 10 N.
"""

from __future__ import annotations

from ..errors import ParameterError
from ..laws.smooth import smooth_positive
from ..params.layout import TireValues
from ..params.vertical import nominal_deflection, require_vertical, vertical_coefficients

__all__ = [
    "EPS_FZ",
    "nominal_deflection",
    "normal_force",
    "quadratic_coefficient",
    "require_vertical",
    "static_normal_force",
    "tangent_stiffness",
    "vertical_coefficients",
]

#: Default smoothing of the no-tension restriction Fz >= 0 [N].
EPS_FZ = 10.0


def quadratic_coefficient(tv: TireValues):
    """The dz^2 coefficient of FzS [N/m^2]: a2, or 2*a2 under chrono8 (module docstring)."""
    _, a2 = vertical_coefficients(tv)
    return 2.0 * a2 if tv.structure.chrono8 else a2


def static_normal_force(tv: TireValues, deflection):
    """FzS(dz) = a1*dz + a2*dz^2 [N] for the deflection dz [m] (no restriction).

    Under chrono8 Chrono's a1*dz + 2*a2*dz^2 (module docstring).
    """
    a1, _ = vertical_coefficients(tv)
    return deflection * (a1 + quadratic_coefficient(tv) * deflection)


def tangent_stiffness(tv: TireValues, deflection):
    """dFzS/d(dz) of the paper's law, a1 + 2*a2*dz [N/m]: Chrono's cz(dz) under chrono8."""
    a1, a2 = vertical_coefficients(tv)
    return a1 + 2.0 * a2 * deflection


def normal_force(tv: TireValues, deflection, deflection_rate, eps_Fz: float = EPS_FZ):
    """Wheel load Fz [N] (docs/model/contact.md#normal-force), restricted smoothly to Fz >= 0.

    Parameters
    ----------
    tv : TireValues
        Tire values with ``cz1``, ``cz2``, ``FzN`` and the damping ``dz``.
    deflection : equivalent tire deflection dz [m], >= 0
    deflection_rate : d(dz)/dt [m/s]
    eps_Fz : smoothing width of the restriction [N], >= 0 (0: exact ``fmax``)
    """
    if not eps_Fz >= 0:
        raise ParameterError("eps_Fz", eps_Fz, "must be >= 0")
    raw = static_normal_force(tv, deflection) + tv["dz"] * deflection_rate
    return smooth_positive(raw, eps_Fz)
