"""The vertical data: the quarter car with heave and the tire's spring law.

:class:`VerticalCarParameters` is the quarter car with chassis heave and
wheel travel (:mod:`tmeasy_sym.model.vertical_car` builds its equations).
The coefficients of the tire's static spring law FzS = a1*dz + a2*dz^2 and
its deflection at the nominal load live here, under the model, because the
published sets derive their radius from them
(:mod:`tmeasy_sym.params.sets.rill_hirschberg_2009_vertical`); the normal
force itself is :mod:`tmeasy_sym.road.normal_force` (docs/model/contact.md).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, fields

from ..errors import ParameterError
from .layout import TireValues
from .parameters import _check_fields, _pos


@dataclass(frozen=True, slots=True, kw_only=True)
class VerticalCarParameters:
    """Quarter car with chassis heave and wheel travel.

    ``m`` (total mass) and ``g`` make it usable where the rigid car's
    figures are read (:func:`~tmeasy_sym.sim.hill.hill_summary`).
    """

    chassis_mass: float = _pos("kg", "sprung mass mC")
    wheel_mass: float = _pos("kg", "unsprung mass mW: wheel, tire, brake, carrier")
    Theta: float = _pos("kg m^2", "wheel inertia about its axis")
    spring_stiffness: float = _pos("N/m", "suspension spring cS")
    damper: float = dataclasses.field(
        metadata={"unit": "N/(m/s)", "meaning": "suspension damper dS", "sign": "nonnegative"}
    )
    g: float = _pos("m/s^2", "gravity", default=9.81)
    dN: float = _pos("N m s", "damping constant of the enhanced dry-friction brake", default=500.0)

    def __post_init__(self) -> None:
        _check_fields(self)

    @property
    def m(self) -> float:
        """Total mass mC + mW [kg]."""
        return self.chassis_mass + self.wheel_mass

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names of all fields, in vector order."""
        return tuple(f.name for f in fields(cls))


def require_vertical(tv: TireValues) -> None:
    """Raise :class:`ParameterError` if the tire has no vertical stiffness."""
    if "cz1" not in tv.values or "cz2" not in tv.values:
        raise ParameterError(
            "cz1",
            None,
            f"tire '{tv.name}' has no vertical stiffness: the normal force needs cz1 and"
            " cz2 (tangent stiffness at FzN and 2*FzN, N/m); set them, e.g. --set cz1=190e3"
            " --set cz2=206e3",
        )


def vertical_coefficients(tv: TireValues):
    """a1 [N/m] and a2 [N/m^2] of FzS = a1*dz + a2*dz^2 (Rill's book).

    Raises
    ------
    ParameterError
        The tire has no ``cz1``/``cz2``.
    """
    require_vertical(tv)
    c1, c2 = tv["cz1"], tv["cz2"]
    return (2.0 * c1 * c1 - c2 * c2) ** 0.5, (c2 * c2 - c1 * c1) / (4.0 * tv["FzN"])


def nominal_deflection(tv: TireValues):
    """Deflection [m] at which FzS = FzN.

    The root of a2*dz^2 + a1*dz - FzN = 0, written as 2*FzN/(a1 + c1): the
    discriminant a1^2 + 4*a2*FzN equals c1^2.  Under chrono8 the root of
    2*a2*dz^2 + a1*dz - FzN = 0, 2*FzN/(a1 + sqrt(a1^2 + 8*a2*FzN)).
    """
    a1, a2 = vertical_coefficients(tv)
    if tv.structure.chrono8:
        return 2.0 * tv["FzN"] / (a1 + (a1 * a1 + 8.0 * a2 * tv["FzN"]) ** 0.5)
    return 2.0 * tv["FzN"] / (a1 + tv["cz1"])
