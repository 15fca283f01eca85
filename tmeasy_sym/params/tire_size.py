"""Tire size designations: ``"205/55 R16 91V"`` read into numbers.

A designation (ETRTO / ISO 4000-1 and 4209-1 style) is the section width in
mm, the aspect ratio in percent, the construction (``R`` radial, ``ZR``
radial for more than 240 km/h), the rim diameter in inches (``16``,
``22.5``; a light-truck ``C`` may follow) and the service description: one
load index, or two (``156/150``: single and dual mounting), and a speed
symbol, and perhaps a marking (``XL``, ``RF``, ``REINF``: reinforced; it is
read and dropped, the load index already says the load).
:func:`parse_tire_size` reads it; :data:`LOAD_INDEX_KG` and
:data:`SPEED_SYMBOL_KMH` are the standard's tables.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from ..errors import ParameterError

#: ETRTO load index -> largest load per tire [kg] (the standard's table, 0 to 200).
LOAD_INDEX_KG: tuple[float, ...] = (
    # 0 .. 19
    45, 46.2, 47.5, 48.7, 50, 51.5, 53, 54.5, 56, 58,
    60, 61.5, 63, 65, 67, 69, 71, 73, 75, 77.5,
    # 20 .. 39
    80, 82.5, 85, 87.5, 90, 92.5, 95, 97.5, 100, 103,
    106, 109, 112, 115, 118, 121, 125, 128, 132, 136,
    # 40 .. 59
    140, 145, 150, 155, 160, 165, 170, 175, 180, 185,
    190, 195, 200, 206, 212, 218, 224, 230, 236, 243,
    # 60 .. 79
    250, 257, 265, 272, 280, 290, 300, 307, 315, 325,
    335, 345, 355, 365, 375, 387, 400, 412, 425, 437,
    # 80 .. 99
    450, 462, 475, 487, 500, 515, 530, 545, 560, 580,
    600, 615, 630, 650, 670, 690, 710, 730, 750, 775,
    # 100 .. 119
    800, 825, 850, 875, 900, 925, 950, 975, 1000, 1030,
    1060, 1090, 1120, 1150, 1180, 1215, 1250, 1285, 1320, 1360,
    # 120 .. 139
    1400, 1450, 1500, 1550, 1600, 1650, 1700, 1750, 1800, 1850,
    1900, 1950, 2000, 2060, 2120, 2180, 2240, 2300, 2360, 2430,
    # 140 .. 159
    2500, 2575, 2650, 2725, 2800, 2900, 3000, 3075, 3150, 3250,
    3350, 3450, 3550, 3650, 3750, 3875, 4000, 4125, 4250, 4375,
    # 160 .. 179
    4500, 4625, 4750, 4875, 5000, 5150, 5300, 5450, 5600, 5800,
    6000, 6150, 6300, 6500, 6700, 6900, 7100, 7300, 7500, 7750,
    # 180 .. 200
    8000, 8250, 8500, 8750, 9000, 9250, 9500, 9750, 10000, 10300,
    10600, 10900, 11200, 11500, 11800, 12150, 12500, 12850, 13200, 13600,
    14000,
)  # fmt: skip

#: Speed symbol -> largest speed [km/h] (ETRTO; ``ZR`` in the size: above 240 km/h).
SPEED_SYMBOL_KMH: dict[str, float] = {
    "J": 100.0,
    "K": 110.0,
    "L": 120.0,
    "M": 130.0,
    "N": 140.0,
    "P": 150.0,
    "Q": 160.0,
    "R": 170.0,
    "S": 180.0,
    "T": 190.0,
    "U": 200.0,
    "H": 210.0,
    "V": 240.0,
    "W": 270.0,
    "Y": 300.0,
}

#: Ranges of the numbers of a designation: (lo, hi) per part.
WIDTH_MM = (100, 500)
ASPECT_PERCENT = (20, 110)
RIM_INCH = (8.0, 30.0)

_GRAMMAR = (
    "WIDTH/RATIO [Z]R RIM[C] LI[/LI2][SPEED] [XL|RF|REINF],"
    " e.g. '205/55 R16 91V' or '315/80 R22.5 156/150L'"
)
_PATTERN = re.compile(
    r"""
    (?P<width>\d+) \s* / \s* (?P<ratio>\d+) \s*
    (?P<zr>Z)? \s* (?P<construction>[A-Z])? \s*
    (?P<rim>\d+(?:\.\d+)?) \s* (?P<c>C)? \s+
    (?P<li>\d+) (?: \s* / \s* (?P<li2>\d+) )? \s*
    (?P<speed>[A-Z]{1,2})?
    (?: \s+ (?P<marking>XL|RF|REINF) )?
    """,
    re.VERBOSE,
)


@dataclass(frozen=True, slots=True, kw_only=True)
class TireSize:
    """A tire size designation read by :func:`parse_tire_size`.

    Attributes
    ----------
    text : str
        The designation as written by :attr:`normalized` (``"205/55 R16 91V"``).
    width : float
        Section width [m].
    aspect_ratio : float
        Section height / width [-] (0.55 for ``/55``).
    rim_diameter : float
        Rim diameter [m] (inches * 0.0254).
    load_index : int
        Load index of single mounting (the first of ``156/150``).
    dual_load_index : int or None
        Load index of dual mounting (the second of ``156/150``), if given.
    speed_symbol : str or None
        ``"V"``, ``"L"``, ...; None if the designation has none.
    zr : bool
        The construction is ``ZR`` (above 240 km/h).
    light_truck : bool
        The rim diameter is followed by ``C`` (commercial / light truck).
    """

    text: str
    width: float
    aspect_ratio: float
    rim_diameter: float
    load_index: int
    dual_load_index: int | None = None
    speed_symbol: str | None = None
    zr: bool = False
    light_truck: bool = False

    @property
    def max_load_kg(self) -> float:
        """Largest load per tire [kg] of :attr:`load_index` (:data:`LOAD_INDEX_KG`)."""
        return float(LOAD_INDEX_KG[self.load_index])

    @property
    def max_speed_kmh(self) -> float | None:
        """Largest speed [km/h] of the speed symbol; None without one (ZR: 240, "above")."""
        if self.speed_symbol is not None:
            return SPEED_SYMBOL_KMH[self.speed_symbol]
        return 240.0 if self.zr else None

    @property
    def section_height(self) -> float:
        """Section height [m] = width * aspect ratio."""
        return self.width * self.aspect_ratio


def parse_tire_size(spec: str, *, field: str = "spec") -> TireSize:
    """Read a tire size designation such as ``"205/55 R16 91V"``.

    Spaces between the parts are optional except before the load index
    (``"205/55R16 91 V"`` is read too); letters may be lower case.

    Parameters
    ----------
    spec : str
        ``WIDTH/RATIO [Z]R RIM[C] LI[/LI2][SPEED] [XL|RF|REINF]``: section
        width [mm], aspect ratio [%], rim diameter [inch], load index (two for
        single and dual mounting: the first is used), speed symbol, a
        reinforced marking (read and dropped).
    field : str
        Name of the input in error messages (the CLI passes ``"--guess"``).

    Returns
    -------
    TireSize

    Raises
    ------
    ParameterError
        ``spec`` is not a str, does not follow the grammar, is not radial,
        or a number is out of range: a load index beyond the table (0 to 200),
        an unknown speed symbol, a width outside [100, 500] mm, an aspect
        ratio outside [20, 110] %, a rim outside [8, 30] inch.
    """
    if not isinstance(spec, str):
        raise ParameterError(field, spec, f"must be a tire size (str): {_GRAMMAR}")
    text = " ".join(spec.upper().split())
    match = _PATTERN.fullmatch(text) if len(text) <= 60 else None
    if match is None:
        raise ParameterError(field, spec, f"is not a tire size: {_GRAMMAR}")
    parts = match.groupdict()
    if parts["construction"] != "R":
        found = parts["construction"] or "none"
        raise ParameterError(
            field, spec, f"construction {found!r}: only radial tires (R or ZR) are guessed"
        )
    width = _bounded(field, spec, "width", int(parts["width"]), WIDTH_MM, "mm")
    ratio = _bounded(field, spec, "aspect ratio", int(parts["ratio"]), ASPECT_PERCENT, "%")
    rim = _bounded(field, spec, "rim diameter", float(parts["rim"]), RIM_INCH, "inch")
    indices = [int(parts["li"])] + ([int(parts["li2"])] if parts["li2"] else [])
    for index in indices:
        if not 0 <= index < len(LOAD_INDEX_KG):
            raise ParameterError(
                field,
                spec,
                f"load index {index} is not in the ETRTO table (0 to {len(LOAD_INDEX_KG) - 1})",
            )
    speed = parts["speed"]
    if speed is not None and speed not in SPEED_SYMBOL_KMH:
        raise ParameterError(
            field,
            spec,
            f"speed symbol {speed!r} is not one of {', '.join(SPEED_SYMBOL_KMH)}"
            " (ZR goes in the size: 205/55 ZR16 91W)",
        )
    size = TireSize(
        text="",
        width=width / 1000.0,
        aspect_ratio=ratio / 100.0,
        rim_diameter=rim * 0.0254,
        load_index=indices[0],
        dual_load_index=indices[1] if len(indices) == 2 else None,
        speed_symbol=speed,
        zr=parts["zr"] is not None,
        light_truck=parts["c"] is not None,
    )
    rim_text = parts["rim"].rstrip("0").rstrip(".") if "." in parts["rim"] else parts["rim"]
    load = "/".join(str(i) for i in indices)
    normalized = (
        f"{width}/{ratio} {'ZR' if size.zr else 'R'}{rim_text}{'C' if size.light_truck else ''}"
        f" {load}{speed or ''}"
    )
    object.__setattr__(size, "text", normalized)
    return size


def _bounded(field: str, spec: str, what: str, value, bounds, unit: str):
    lo, hi = bounds
    if not lo <= value <= hi:
        raise ParameterError(field, spec, f"{what} {value:g} {unit} is not in [{lo}, {hi}] {unit}")
    return value
