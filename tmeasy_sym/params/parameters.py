"""Tire and vehicle parameters: frozen, validated dataclasses with units.

Field names are the paper's symbols (``dFx0``, ``sxM``, ``vN``, ``cx``, ...).
A characteristic value given at the nominal load ``FzN`` has a twin with the
suffix ``_2`` at ``2*FzN``; when every twin is ``None`` the tire has no load
dependence (the paper's example).  Variants are made with
``dataclasses.replace``, which validates again.

Every number has a documented finite range: the sign rule of its field
(``> 0``, ``>= 0`` or a fraction in [0, 1]) and an upper bound, the field's
``max`` where it gives one, else that of its unit in :data:`UNIT_MAX` (1e8 N
for forces and loads, 100 m for lengths, ...; 1e12 for a unit not listed).
The bounds are far beyond any tire or car, and they keep every product the
model forms finite: ``FzN = 1e308`` is refused, not a LinAlgError later.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from ..errors import ParameterError
from ..laws.load import force_like, slip_like
from ..laws.shapes import SHAPES
from .checks import range_text, require_finite
from .moment_checks import check_moment_data

REPAIRS = ("none", "chrono")
#: Conventions of the force and deflection equations (docs/model/chrono.md).
CONVENTIONS = ("paper", "chrono8")
_AXES = {"x": "longitudinal", "y": "lateral"}


def _unit(unit: str, meaning: str) -> dict[str, str]:
    return {"unit": unit, "meaning": meaning}


#: Largest value [SI] of a field by its unit, where the field gives no ``max``
#: (and 1e12 for a unit not listed): bounds far beyond any tire or car.
UNIT_MAX: dict[str, float] = {
    "N": 1e8,
    "N/m": 1e10,
    "N/(m/s)": 1e8,
    "m/s": 100.0,
    "m/s^2": 1000.0,
    "m": 100.0,
    "-": 1000.0,
    "kg": 1e6,
    "kg m^2": 1e7,
    "N m": 1e7,
    "N m s": 1e7,
    "N m/rad": 1e9,
    "N m s/rad": 1e8,
    "rad": 10.0,
    "s": 1e4,
}
#: Upper bound of a field whose unit :data:`UNIT_MAX` does not list.
DEFAULT_MAX = 1e12


def field_range(f: Any) -> tuple[float, float, bool] | None:
    """(lo, hi, lo_open) of a numeric field from its metadata; None for a text field."""
    sign = f.metadata.get("sign")
    if sign is None:
        return None
    hi = f.metadata.get("max", UNIT_MAX.get(f.metadata.get("unit", ""), DEFAULT_MAX))
    if sign == "fraction":
        return (0.0, min(hi, 1.0), False)
    return (0.0, hi, sign == "positive")


def _check_fields(obj: Any) -> None:
    """Type, finiteness, sign and range checks driven by each field's metadata."""
    for f in fields(obj):
        value = getattr(obj, f.name)
        bounds = field_range(f)
        if bounds is None or (value is None and f.metadata.get("optional")):
            continue
        lo, hi, lo_open = bounds
        number = require_finite(f.name, value)
        if f.metadata["sign"] == "fraction" and not lo <= number <= hi:
            raise ParameterError(f.name, value, f"must lie in {range_text(lo, hi)}")
        if lo_open and not number > lo:
            raise ParameterError(f.name, value, "must be > 0")
        if not lo_open and not number >= lo:
            raise ParameterError(f.name, value, "must be >= 0")
        if not number <= hi:
            unit = f.metadata.get("unit", "")
            text = range_text(lo, hi, "" if unit == "-" else unit, lo_open=lo_open)
            raise ParameterError(f.name, value, f"must lie in {text}")


def _check_assumed(tire: Any) -> None:
    """``assumed`` as a tuple of distinct field names that the tire gives (not None)."""
    names = tire.assumed
    if isinstance(names, str) or not isinstance(names, (tuple, list)):
        raise ParameterError("assumed", names, "must be a list of field names")
    known = {f.name for f in fields(tire)}
    for name in names:
        if name not in known or name == "assumed":
            raise ParameterError("assumed", name, "is not a field of TireParameters")
        if getattr(tire, name) is None:
            raise ParameterError("assumed", name, "names a field the tire does not give")
    if len(set(names)) != len(names):
        raise ParameterError("assumed", names, "must not repeat a name")
    object.__setattr__(tire, "assumed", tuple(names))


def _pos(unit: str, meaning: str, **kw: Any) -> Any:
    return field(metadata={**_unit(unit, meaning), "sign": "positive"}, **kw)


def _pos_opt(unit: str, meaning: str) -> Any:
    return field(
        default=None, metadata={**_unit(unit, meaning), "sign": "positive", "optional": True}
    )


def check_convention(convention: str, field_name: str = "convention") -> str:
    """Return ``convention`` if it is one of :data:`CONVENTIONS`, else raise ``ParameterError``."""
    if convention not in CONVENTIONS:
        raise ParameterError(field_name, convention, f"must be one of {', '.join(CONVENTIONS)}")
    return convention


@dataclass(frozen=True, slots=True, kw_only=True)
class TireParameters:
    """TMeasy tire with first-order dynamics (the model pages in docs/model/).

    Characteristic values (``dFx0`` ... ``syS``) are given at ``FzN``; the
    twins ending in ``_2`` at ``2*FzN`` (all or none of them).  Without
    lateral data (``dFy0 is None``) the tire is isotropic: the lateral
    characteristic equals the longitudinal one, so hx = hy = 1.
    """

    name: str = field(default="unnamed tire", metadata={"meaning": "label"})
    source: str = field(default="", metadata={"meaning": "where the values come from"})
    # Load
    FzN: float = _pos("N", "nominal wheel load")
    Fz_min: float | None = _pos_opt("N", "smallest load the set is validated at (default FzN/4)")
    Fz_max: float | None = _pos_opt("N", "largest load the set is validated at (default 2*FzN)")
    # Longitudinal characteristic at FzN and 2*FzN
    dFx0: float = _pos("N", "initial slope of Fx(sx)")
    FxM: float = _pos("N", "maximum longitudinal force")
    sxM: float = _pos("-", "slip at FxM")
    FxS: float = _pos("N", "longitudinal sliding force")
    sxS: float = _pos("-", "slip where sliding begins")
    dFx0_2: float | None = _pos_opt("N", "dFx0 at 2*FzN")
    FxM_2: float | None = _pos_opt("N", "FxM at 2*FzN")
    sxM_2: float | None = _pos_opt("-", "sxM at 2*FzN")
    FxS_2: float | None = _pos_opt("N", "FxS at 2*FzN")
    sxS_2: float | None = _pos_opt("-", "sxS at 2*FzN")
    # Lateral characteristic at FzN and 2*FzN (optional)
    dFy0: float | None = _pos_opt("N", "initial slope of Fy(sy)")
    FyM: float | None = _pos_opt("N", "maximum lateral force")
    syM: float | None = _pos_opt("-", "slip at FyM")
    FyS: float | None = _pos_opt("N", "lateral sliding force")
    syS: float | None = _pos_opt("-", "slip where sliding begins")
    dFy0_2: float | None = _pos_opt("N", "dFy0 at 2*FzN")
    FyM_2: float | None = _pos_opt("N", "FyM at 2*FzN")
    syM_2: float | None = _pos_opt("-", "syM at 2*FzN")
    FyS_2: float | None = _pos_opt("N", "FyS at 2*FzN")
    syS_2: float | None = _pos_opt("-", "syS at 2*FzN")
    # Compliance and the fictitious velocity
    cx: float = _pos("N/m", "longitudinal tire stiffness")
    cy: float = _pos("N/m", "lateral tire stiffness")
    dx: float = _pos("N/(m/s)", "longitudinal tire damping")
    dy: float = _pos("N/(m/s)", "lateral tire damping")
    vN: float = _pos("m/s", "fictitious velocity of the modified slips (eqs. 4, 5)")
    # Geometry and vertical
    r0: float = _pos("m", "unloaded radius")
    width: float = _pos("m", "tire width", default=0.2)
    cz1: float | None = _pos_opt("N/m", "vertical tangent stiffness at FzN")
    cz2: float | None = _pos_opt("N/m", "vertical tangent stiffness at 2*FzN")
    dz: float = field(
        default=0.0,
        metadata={**_unit("N/(m/s)", "vertical damping"), "sign": "nonnegative"},
    )
    rD_weight: float = field(
        default=2.0 / 3.0,
        metadata={**_unit("-", "lambda in rD = lambda*r0 + (1-lambda)*rS"), "sign": "fraction"},
    )
    rD_weight_2: float | None = field(
        default=None,
        metadata={
            **_unit("-", "lambda at 2*FzN (lambda linear in Fz, Chrono; docs/model/moments.md)"),
            "sign": "fraction",
            "optional": True,
        },
    )
    Fz_cap: float | None = _pos_opt(
        "N", "load cap: the forces and moments see min(Fz, Fz_cap) (Chrono: 3.5*FzN)"
    )
    # Moments (docs/model/moments.md): pneumatic trail and rolling resistance
    nL0: float | None = _pos_opt("-", "normalized pneumatic trail n/L at sy = 0")
    sy0: float | None = _pos_opt("-", "lateral slip where the pneumatic trail changes sign")
    syE: float | None = _pos_opt("-", "lateral slip where the pneumatic trail tends to zero")
    nL0_2: float | None = _pos_opt("-", "nL0 at 2*FzN")
    sy0_2: float | None = _pos_opt("-", "sy0 at 2*FzN")
    syE_2: float | None = _pos_opt("-", "syE at 2*FzN")
    fR: float | None = field(
        default=None,
        metadata={
            **_unit("-", "rolling resistance coefficient: My = -fR*Fz*rS at rolling"),
            "sign": "nonnegative",
            "optional": True,
        },
    )
    fR_2: float | None = field(
        default=None,
        metadata={**_unit("-", "fR at 2*FzN"), "sign": "nonnegative", "optional": True},
    )
    # Friction (section 10): the characteristic is scaled by mu/mu0
    mu0: float = _pos("-", "friction coefficient the characteristic was measured at", default=1.0)
    mu: float | None = _pos_opt(
        "-", "road friction under this tire (None: mu0; fixed when the tire is made)"
    )
    # Options
    shape: str = field(default="cubic", metadata={"meaning": "cubic | parabolic transition"})
    repair: str = field(
        default="none",
        metadata={"meaning": "none | chrono: raise dF0 to 2*FM/sM where it is smaller"},
    )
    convention: str = field(
        default="paper",
        metadata={
            "meaning": "paper | chrono8: the paper's equations or Project Chrono 8's"
            " ChTMeasyTire (vN*hx, dF0 repair after hx per direction, parabolic transition)"
        },
    )
    eps_v: float = field(
        default=1e-3,
        metadata={
            **_unit("m/s", "smoothing of |rD*Omega| (exact for |rD*Omega| >= eps_v)"),
            "sign": "nonnegative",
        },
    )
    eps_s: float = field(
        default=1e-4,
        metadata={
            **_unit("-", "smoothing of the generalized slip (exact for s >= eps_s)"),
            "sign": "nonnegative",
        },
    )
    # -- Bore torque (docs/model/bore.md; block of the bore-torque work) --
    c_psi: float | None = _pos_opt("N m/rad", "torsional stiffness of the tire about en")
    d_psi: float | None = _pos_opt("N m s/rad", "torsional damping of the tire about en")
    patch_width: float | None = _pos_opt(
        "m", "contact patch width b in the bore radius (None: the tire width)"
    )
    patch_length: float | None = _pos_opt(
        "m", "contact patch length at FzN without contact geometry (None: from cz1, cz2)"
    )
    assumed: tuple[str, ...] = field(
        default=(), metadata={"meaning": "fields whose values are assumed, not from the source"}
    )
    # -- end of the bore-torque block --

    def __post_init__(self) -> None:
        _check_fields(self)
        _check_assumed(self)
        if self.mu is None:  # the road has the friction the data belong to
            object.__setattr__(self, "mu", float(self.mu0))
        if self.shape not in SHAPES:
            raise ParameterError("shape", self.shape, f"must be one of {', '.join(SHAPES)}")
        if self.repair not in REPAIRS:
            raise ParameterError("repair", self.repair, f"must be one of {', '.join(REPAIRS)}")
        check_convention(self.convention)
        for axis in ("x", "y"):
            self._check_groups(axis)
        lo, hi = self.load_range
        if not lo < hi:
            raise ParameterError("Fz_max", self.Fz_max, f"must be > Fz_min = {lo:g} N")
        if (self.cz1 is None) != (self.cz2 is None):
            raise ParameterError("cz2", self.cz2, "cz1 and cz2 are given together or not at all")
        if self.cz1 is not None and 2 * self.cz1**2 - self.cz2**2 <= 0:
            raise ParameterError(
                "cz2", self.cz2, f"must be < sqrt(2)*cz1 = {math.sqrt(2) * self.cz1:g} N/m"
            )
        for axis in ("x", "y"):
            if self.has_axis(axis):
                self._check_characteristic(axis)
        check_moment_data(self)

    # -- structure -------------------------------------------------------
    @staticmethod
    def characteristic_names(axis: str, suffix: str = "") -> tuple[str, ...]:
        """Field names of one characteristic, e.g. ``("dFx0", "FxM", ...)``."""
        return tuple(n.replace("?", axis) + suffix for n in ("dF?0", "F?M", "s?M", "F?S", "s?S"))

    def has_axis(self, axis: str) -> bool:
        """True if the lateral (``"y"``) or longitudinal data are given."""
        return getattr(self, f"dF{axis}0") is not None

    @property
    def load_dependent(self) -> bool:
        """True if the characteristic values at 2*FzN are given."""
        return self.dFx0_2 is not None

    @property
    def load_range(self) -> tuple[float, float]:
        """Load range [N] within which the characteristic is validated.

        The pairs at FzN and 2*FzN define the characteristic; below FzN/4 the
        quadratic of [1] extrapolates towards zero load and above 2*FzN beyond
        the data, so the default range is [FzN/4, 2*FzN].  Set ``Fz_min`` and
        ``Fz_max`` to validate another range.
        """
        lo = self.Fz_min if self.Fz_min is not None else 0.25 * self.FzN
        hi = self.Fz_max if self.Fz_max is not None else 2.0 * self.FzN
        return (lo, hi)

    def _check_groups(self, axis: str) -> None:
        base = self.characteristic_names(axis)
        twin = self.characteristic_names(axis, "_2")
        given = [getattr(self, n) is not None for n in base]
        if not all(given) and any(given):
            missing = next(n for n, g in zip(base, given, strict=True) if not g)
            raise ParameterError(missing, None, f"the {_AXES[axis]} characteristic is incomplete")
        if axis == "x" and not all(given):
            raise ParameterError(base[0], None, "the longitudinal characteristic is required")
        given2 = [getattr(self, n) is not None for n in twin]
        if any(given2) and not all(given2):
            missing = next(n for n, g in zip(twin, given2, strict=True) if not g)
            raise ParameterError(missing, None, "values at 2*FzN are given all or none")
        if axis == "y" and any(given2) and not all(given):
            raise ParameterError(twin[0], getattr(self, twin[0]), "needs the values at FzN")
        if axis == "y" and self.has_axis("y") and (self.load_dependent != all(given2)):
            raise ParameterError(
                twin[0], getattr(self, twin[0]), "load dependence must be given for both axes"
            )

    def characteristic_at(
        self, axis: str, Fz: float, *, repaired: bool = True
    ) -> tuple[float, float, float, float, float]:
        """Numeric (dF0, FM, sM, FS, sS) of one axis at load ``Fz`` [N] (docs/model/load.md).

        With ``repair="chrono"`` and ``repaired=True`` dF0 is raised to
        2*FM/sM where it is smaller, as the symbolic model does.
        """
        values = [getattr(self, n) for n in self.characteristic_names(axis)]
        if self.load_dependent:
            twins = [getattr(self, n) for n in self.characteristic_names(axis, "_2")]
            q = Fz / self.FzN
            values = [
                slip_like(y1, y2, q) if i in (2, 4) else force_like(y1, y2, q)
                for i, (y1, y2) in enumerate(zip(values, twins, strict=True))
            ]
        dF0, FM, sM, FS, sS = (float(v) for v in values)
        if repaired and self.repair == "chrono":
            dF0 = max(dF0, 2.0 * FM / sM)
        return dF0, FM, sM, FS, sS

    def _validation_loads(self, axis: str) -> list[float]:
        """Loads [N] at which the rules are checked.

        Per unit load, every value and FS - FM, sS - sM are linear in q, so the
        ends of the range decide them; dF0*sM - 2*FM is quadratic in q, so its
        vertex is checked too.  A grid and FzN, 2*FzN are added for safety.
        """
        if not self.load_dependent:
            return [self.FzN]
        lo, hi = self.load_range
        loads = [*np.linspace(lo, hi, 41), self.FzN, 2 * self.FzN]
        q = np.array([lo, 0.5 * (lo + hi), hi]) / self.FzN
        g = []
        for Fz in q * self.FzN:
            dF0, FM, sM, _, _ = self.characteristic_at(axis, Fz, repaired=False)
            g.append((dF0 * sM - 2.0 * FM) / (Fz / self.FzN))
        a, b, _ = np.polyfit(q, g, 2)
        if a > 0 and q[0] < -b / (2 * a) < q[-1]:
            loads.append(float(-b / (2 * a)) * self.FzN)
        return [float(Fz) for Fz in loads if lo <= Fz <= hi]

    def _twin(self, name: str) -> str:
        """`` with NAME_2 = value`` for a load-dependent tire, else ``""``."""
        if not self.load_dependent:
            return ""
        return f" with {name}_2 = {getattr(self, name + '_2')!r}"

    def _check_characteristic(self, axis: str) -> None:
        names = self.characteristic_names(axis)
        for Fz in self._validation_loads(axis):
            dF0, FM, sM, FS, sS = self.characteristic_at(axis, Fz, repaired=False)
            at = f" (at Fz = {Fz:.6g} N)" if self.load_dependent else ""

            def refuse(i: int, rule: str, hint: str = "", at=at) -> None:
                name = names[i]
                text = rule + at + self._twin(name) + hint
                raise ParameterError(name, getattr(self, name), text)

            for i, v in enumerate((dF0, FM, sM, FS, sS)):
                if not v > 0:
                    refuse(i, f"gives {v:.6g} <= 0")
            if not sM < sS:
                refuse(2, f"gives sM = {sM:.6g}, must be < {names[4]} = {sS:.6g}")
            if not FS <= FM:
                refuse(3, f"gives FS = {FS:.6g}, must be <= {names[1]} = {FM:.6g}")
            if self.repair == "none" and dF0 < 2 * FM / sM:
                refuse(
                    0,
                    f"gives dF0 = {dF0:.6g} N, must be >= 2*{names[1]}/{names[2]}"
                    f" = {2 * FM / sM:.6g} N",
                    " (or ask for Chrono's repair with repair='chrono')",
                )

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names of all fields, in declaration order."""
        return tuple(f.name for f in fields(cls))


@dataclass(frozen=True, slots=True, kw_only=True)
class QuarterCarParameters:
    """The paper's quarter car on a slope (docs/model/quarter_car.md).

    The wheel is rigid in the vertical: rD = rS = ``r`` and Fz = m*g*cos(alpha).
    """

    m: float = _pos("kg", "mass of the quarter car, wheel included")
    Theta: float = _pos("kg m^2", "wheel inertia about its axis")
    r: float = _pos("m", "wheel radius, used as rD and rS")
    g: float = _pos("m/s^2", "gravity", default=9.81)
    dN: float = _pos("N m s", "damping constant of the enhanced dry-friction brake", default=500.0)

    def __post_init__(self) -> None:
        _check_fields(self)

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names of all fields, in declaration order."""
        return tuple(f.name for f in fields(cls))
