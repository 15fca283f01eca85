"""Magic Formula tire property files (``.tir``, the TYDEX / ADAMS "Tiem Orbit" text format).

A file is a list of sections; a section holds ``KEY = value`` lines or, for
curves such as ``[SHAPE]``, rows of numbers under an optional ``{header}``::

    $--------------------------------------------------------------units
    [UNITS]
    LENGTH                   ='meter'
    [VERTICAL]
    FNOMIN                   = 3800                 $Nominal wheel load

- A line whose first character is ``!`` or ``$`` is a comment; so is the
  rest of a line after a ``$`` or ``!`` outside quotes.
- A value is a number (``1.75e+005``, ``-0.0000e+000``) or a string in single
  or double quotes.  Section names and keys are read case-insensitively and
  kept in upper case.
- Units: only SI files are read (``[UNITS]`` meter, newton, radian, kg,
  second, pascal); a file in other units is refused rather than converted.

:func:`read_tir` raises :class:`~tmeasy_sym.errors.ParameterError` naming
``[SECTION] KEY`` (or ``[SECTION] line N``) with the value and the rule it
breaks: a missing section or required coefficient, a value that is not a
number, NaN or infinity, a key given twice, a line that is neither a key, a
section nor a table row.  A file that does not exist, is larger than 10 MB or
is not text raises :class:`~tmeasy_sym.errors.ParameterFileError` (from
:func:`tmeasy_sym.files.read_text_file`).  The keys the Magic Formula model
does not use are listed in one note (:func:`tmeasy_sym.notes.note`) and kept
in :attr:`TirFile.unused`.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

from ..errors import ParameterError
from ..files import read_text_file
from ..notes import note

#: Folder of the .tir files shipped with the package (Project Chrono, BSD-3).
TIR_FOLDER = Path(__file__).with_name("tir_files")

#: ``[MODEL] PROPERTY_FILE_FORMAT`` values whose equations :mod:`tmeasy_sym.model.magic_formula`
#: implements (MF 5.x: Pacejka 2002 and MF-Tyre 5.0 files).
FORMATS = ("PAC2002", "MF_05", "MF_52")
#: ``[MODEL] FITTYP`` values of the MF 5.x family (a file without FITTYP is read by its format).
FITTYPES = (5, 6, 51, 52)

#: Sections and keys a file must have.
REQUIRED: Mapping[str, tuple[str, ...]] = MappingProxyType(
    {
        "MODEL": ("PROPERTY_FILE_FORMAT",),
        "DIMENSION": ("UNLOADED_RADIUS",),
        "VERTICAL": ("FNOMIN",),
        "LONGITUDINAL_COEFFICIENTS": ("PCX1", "PDX1", "PKX1"),
        "LATERAL_COEFFICIENTS": ("PCY1", "PDY1", "PKY1", "PKY2"),
        "ALIGNING_COEFFICIENTS": ("QBZ1", "QCZ1", "QDZ1"),
    }
)


def _names(text: str) -> tuple[str, ...]:
    return tuple(text.split())


#: Keys the model reads, per section (a missing one is 0, a missing scaling factor 1).
USED: Mapping[str, tuple[str, ...]] = MappingProxyType(
    {
        "UNITS": _names("LENGTH FORCE ANGLE MASS TIME PRESSURE"),
        "MODEL": _names("PROPERTY_FILE_FORMAT FITTYP"),
        "DIMENSION": _names("UNLOADED_RADIUS"),
        "VERTICAL": _names("FNOMIN"),
        "TIRE_CONDITIONS": _names("IP IP_NOM"),
        "OPERATING_CONDITIONS": _names("INFLPRES NOMPRES"),
        "LONG_SLIP_RANGE": _names("KPUMIN KPUMAX"),
        "SLIP_ANGLE_RANGE": _names("ALPMIN ALPMAX"),
        "INCLINATION_ANGLE_RANGE": _names("CAMMIN CAMMAX"),
        "VERTICAL_FORCE_RANGE": _names("FZMIN FZMAX"),
        "INFLATION_PRESSURE_RANGE": _names("PRESMIN PRESMAX"),
        "SCALING_COEFFICIENTS": _names(
            "LFZO LCX LMUX LEX LKX LHX LVX LGAX LCY LMUY LEY LKY LHY LVY LGAY LKYG"
            " LTR LRES LGAZ LXAL LYKA LVYKA LS LIP"
        ),
        "LONGITUDINAL_COEFFICIENTS": _names(
            "PCX1 PDX1 PDX2 PDX3 PEX1 PEX2 PEX3 PEX4 PKX1 PKX2 PKX3 PHX1 PHX2 PVX1 PVX2"
            " PPX1 PPX2 PPX3 PPX4 RBX1 RBX2 RCX1 REX1 REX2 RHX1"
        ),
        "LATERAL_COEFFICIENTS": _names(
            "PCY1 PDY1 PDY2 PDY3 PEY1 PEY2 PEY3 PEY4 PKY1 PKY2 PKY3 PHY1 PHY2 PHY3"
            " PVY1 PVY2 PVY3 PVY4 PPY1 PPY2 PPY3 PPY4 RBY1 RBY2 RBY3 RCY1 REY1 REY2"
            " RHY1 RHY2 RVY1 RVY2 RVY3 RVY4 RVY5 RVY6"
        ),
        "ALIGNING_COEFFICIENTS": _names(
            "QBZ1 QBZ2 QBZ3 QBZ4 QBZ5 QBZ9 QBZ10 QCZ1 QDZ1 QDZ2 QDZ3 QDZ4 QDZ6 QDZ7"
            " QDZ8 QDZ9 QEZ1 QEZ2 QEZ3 QEZ4 QEZ5 QHZ1 QHZ2 QHZ3 QHZ4 SSZ1 SSZ2 SSZ3"
            " SSZ4 QPZ1 QPZ2"
        ),
    }
)

_SI = MappingProxyType(
    {
        "LENGTH": ("meter",),
        "FORCE": ("newton",),
        "ANGLE": ("radian", "radians"),
        "MASS": ("kg",),
        "TIME": ("second",),
        "PRESSURE": ("pascal",),
    }
)

_SECTION = re.compile(r"^\[\s*([A-Za-z0-9_]+)\s*\]$")
_KEY = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)\s*=\s*(.*)$")
_NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eEdD][+-]?\d+)?$")


@dataclass(frozen=True, slots=True, kw_only=True)
class TirFile:
    """A Magic Formula tire property file as read by :func:`read_tir`.

    Attributes
    ----------
    name : str
        The file's name (for messages).
    sections : mapping
        Section name (upper case, without brackets) -> {KEY: value}; a value is
        a float or a str.
    tables : mapping
        Section name -> rows of floats, for the curve sections (``[SHAPE]``, ...).
    unused : tuple of str
        ``"[SECTION] KEY"`` of every key the Magic Formula model does not read.
    """

    name: str
    sections: Mapping[str, Mapping[str, float | str]]
    tables: Mapping[str, tuple[tuple[float, ...], ...]] = field(default_factory=dict)
    unused: tuple[str, ...] = ()

    @property
    def format(self) -> str:
        """``[MODEL] PROPERTY_FILE_FORMAT`` in upper case (``"PAC2002"``, ``"MF_05"``)."""
        return str(self.sections["MODEL"]["PROPERTY_FILE_FORMAT"]).upper()

    def value(self, section: str, key: str, default: float | None = None) -> float:
        """The number ``[SECTION] KEY``, or ``default`` when the file has none.

        Raises
        ------
        ParameterError
            The key is missing and there is no default, or the value is a string.
        """
        table = self.sections.get(section, {})
        if key not in table:
            if default is None:
                raise ParameterError(
                    f"{self.name}: [{section}] {key}", None, "required, missing from the file"
                )
            return default
        value = table[key]
        if isinstance(value, str):
            raise ParameterError(f"{self.name}: [{section}] {key}", value, "must be a number")
        return value

    def has(self, section: str, key: str) -> bool:
        """Whether the file gives ``[SECTION] KEY``."""
        return key in self.sections.get(section, {})

    def range(self, section: str, low: str, high: str) -> tuple[float, float] | None:
        """``(low, high)`` of a range section, or None.

        ``tir.range("LONG_SLIP_RANGE", "KPUMIN", "KPUMAX")``.
        """
        if not (self.has(section, low) and self.has(section, high)):
            return None
        return self.value(section, low), self.value(section, high)


def tir_path(name: str) -> Path:
    """The installed path of one of the shipped .tir files (``"mf_185_80R14.tir"``).

    Raises
    ------
    ParameterError
        No shipped file has that name; the message lists the known ones.
    """
    known = sorted(p.name for p in TIR_FOLDER.glob("*.tir"))
    if name not in known:
        raise ParameterError("tir file", name, "not a shipped file; known: " + ", ".join(known))
    return TIR_FOLDER / name


def _strip_comment(text: str) -> str:
    """``text`` up to the first ``$`` or ``!`` outside quotes."""
    quote = ""
    for i, char in enumerate(text):
        if quote:
            if char == quote:
                quote = ""
        elif char in "'\"":
            quote = char
        elif char in "$!":
            return text[:i].rstrip()
    return text.rstrip()


def _parse_value(raw: str, where: str) -> float | str:
    """A quoted string or a finite number; ``where`` names ``[SECTION] KEY`` for errors."""
    if len(raw) >= 2 and raw[0] == raw[-1] and raw[0] in "'\"":
        return raw[1:-1].strip()
    if raw.lower() in ("nan", "+nan", "-nan", "inf", "+inf", "-inf", "infinity", "-infinity"):
        raise ParameterError(where, raw, "must be a finite number")
    if not _NUMBER.match(raw):
        raise ParameterError(where, raw, "must be a number or a quoted string")
    value = float(raw.replace("d", "e").replace("D", "e"))
    if not math.isfinite(value):
        raise ParameterError(where, raw, "must be a finite number")
    return value


def _table_row(text: str, where: str) -> tuple[float, ...] | None:
    """The numbers of a curve row, None if ``text`` is not a row of numbers."""
    parts = text.split()
    if not parts or not all(_NUMBER.match(p) for p in parts):
        return None
    row = tuple(float(p) for p in parts)
    if not all(math.isfinite(v) for v in row):
        raise ParameterError(where, text, "must be finite numbers")
    return row


def parse_tir(text: str, *, name: str = "<tir>") -> TirFile:
    """Parse the text of a .tir file (see :func:`read_tir`); notes nothing."""
    sections: dict[str, dict[str, float | str]] = {}
    tables: dict[str, list[tuple[float, ...]]] = {}
    current = ""
    for number, line in enumerate(text.splitlines(), start=1):
        if "\x00" in line:
            raise ParameterError(f"{name}: line {number}", "NUL byte", "not a text .tir file")
        stripped = line.strip()
        if not stripped or stripped[0] in "!$":
            continue
        body = _strip_comment(stripped)
        section = _SECTION.match(body)
        if section:
            current = section.group(1).upper()
            if current in sections or current in tables:
                raise ParameterError(f"{name}: [{current}]", body, "section given twice")
            sections[current] = {}
            continue
        where = f"{name}: [{current}] line {number}" if current else f"{name}: line {number}"
        if not current:
            raise ParameterError(where, stripped, "a key before the first [SECTION]")
        key = _KEY.match(body)
        if key:
            upper = key.group(1).upper()
            if upper in sections[current]:
                raise ParameterError(f"{name}: [{current}] {upper}", body, "key given twice")
            sections[current][upper] = _parse_value(
                key.group(2).strip(), f"{name}: [{current}] {upper}"
            )
            continue
        if body.startswith("{") and body.endswith("}") and not sections[current]:
            tables.setdefault(current, [])
            continue
        row = _table_row(body, where)
        if row is None or sections[current]:
            raise ParameterError(
                where, stripped, "not a KEY = value line, a [SECTION] or a table row"
            )
        tables.setdefault(current, []).append(row)
    for section_name in tables:
        if not sections.get(section_name):
            sections.pop(section_name, None)
    tir = TirFile(
        name=name,
        sections=MappingProxyType({k: MappingProxyType(v) for k, v in sections.items()}),
        tables=MappingProxyType({k: tuple(v) for k, v in tables.items()}),
        unused=_unused(sections, tables),
    )
    _check(tir)
    return tir


def _unused(sections: dict, tables: dict) -> tuple[str, ...]:
    found = [
        f"[{section}] {key}"
        for section, keys in sections.items()
        for key in keys
        if key not in USED.get(section, ())
    ]
    return tuple(found + [f"[{section}] (table)" for section in tables])


def _check(tir: TirFile) -> None:
    """The required sections and keys, the units and the format."""
    for section, keys in REQUIRED.items():
        if section not in tir.sections:
            raise ParameterError(f"{tir.name}: [{section}]", None, "required section, missing")
        for key in keys:
            if section == "MODEL":  # a text value
                if not tir.has(section, key):
                    raise ParameterError(
                        f"{tir.name}: [{section}] {key}", None, "required, missing from the file"
                    )
            else:
                tir.value(section, key)
    for key, allowed in _SI.items():
        unit = tir.sections.get("UNITS", {}).get(key)
        if unit is not None and str(unit).lower() not in allowed:
            raise ParameterError(
                f"{tir.name}: [UNITS] {key}", unit, f"only SI files are read ({allowed[0]})"
            )
    if tir.format not in FORMATS:
        raise ParameterError(
            f"{tir.name}: [MODEL] PROPERTY_FILE_FORMAT",
            tir.format,
            "the Magic Formula model reads " + ", ".join(FORMATS),
        )
    if tir.has("MODEL", "FITTYP") and int(tir.value("MODEL", "FITTYP")) not in FITTYPES:
        raise ParameterError(
            f"{tir.name}: [MODEL] FITTYP",
            tir.value("MODEL", "FITTYP"),
            "the Magic Formula model reads the MF 5.x fits " + ", ".join(map(str, FITTYPES)),
        )
    for section, key in (("VERTICAL", "FNOMIN"), ("DIMENSION", "UNLOADED_RADIUS")):
        if not tir.value(section, key) > 0:
            raise ParameterError(
                f"{tir.name}: [{section}] {key}", tir.value(section, key), "must be > 0"
            )


def read_tir(path: str | Path) -> TirFile:
    """Read a Magic Formula tire property file (``.tir``).

    Parameters
    ----------
    path : path
        The file (at most 10 MB of UTF-8 text).

    Returns
    -------
    TirFile
        Its sections and tables; the keys the model does not use are listed in
        one note and in ``TirFile.unused``.

    Raises
    ------
    ParameterError
        A section or key breaks a rule; the message names ``[SECTION] KEY``.
    ParameterFileError
        The file is missing, too large or not text.
    """
    name = Path(path).name
    tir = parse_tir(read_text_file(path, "tire property file"), name=name)
    if tir.unused:
        note(
            f"{name}: {len(tir.unused)} keys the Magic Formula model does not use: "
            + ", ".join(tir.unused)
        )
    return tir
