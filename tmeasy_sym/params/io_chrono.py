"""Read Project Chrono's TMeasy tire files (JSON with ``//`` comments).

Chrono's ``TMeasyTire`` template reads a JSON file (RapidJSON with comments,
tolerating trailing commas) whose ``"Parameters"`` object holds the full
TMeasy parameterization: every characteristic value at the nominal load FzN
and at 2*FzN.  :func:`read_chrono_json` maps those values onto
:class:`~tmeasy_sym.params.parameters.TireParameters` and reports, rather than drops,
every key the model does not use (mass and inertia, visualization, ...).

Mapping (JSON path -> field)::

    Parameters/Tire Load/Nominal Vertical Force [N]          -> FzN
    Parameters/Tire Stiffness/Longitudinal [N/m]             -> cx
    Parameters/Tire Stiffness/Lateral [N/m]                  -> cy
    Parameters/Tire Stiffness/Vertical [N/m]   [c1, c2]      -> cz1, cz2
    Parameters/Tire Damping/Longitudinal [Ns/m]              -> dx
    Parameters/Tire Damping/Lateral [Ns/m]                   -> dy
    Parameters/Tire Damping/Vertical [Ns/m]                  -> dz
    Parameters/Dynamic Radius Weighting Coefficients         -> rD_weight, rD_weight_2
    Design/Unloaded Radius [m]                               -> r0
    Design/Width [m]                                         -> width
    Coefficient of Friction (optional; 1.0 where missing)    -> mu0
    Parameters/Longitudinal/Initial Slopes dFx/dsx [N]       -> dFx0, dFx0_2
    Parameters/Longitudinal/Maximum Fx Load [N]              -> FxM, FxM_2
    Parameters/Longitudinal/Sliding Fx Load [N]              -> FxS, FxS_2
    Parameters/Longitudinal/Slip sx at Maximum Fx            -> sxM, sxM_2
    Parameters/Longitudinal/Slip sx where sliding begins     -> sxS, sxS_2
    Parameters/Lateral/... (dFy/dsy, Fy, sy likewise)        -> dFy0 ... syS_2
    Name (or the file's stem)                                -> name

Optional (read where the file has them; docs/model/moments.md)::

    Parameters/Tire Load/Maximum Vertical Force [N]          -> Fz_cap
    Rolling Resistance Coefficients                          -> fR, fR_2
    Parameters/Aligning/Normalized Trail at Zero Slip sy     -> nL0, nL0_2
    Parameters/Aligning/Slip sy where Trail Changes Sign     -> sy0, sy0_2
    Parameters/Aligning/Slip sy where Trail Tends to Zero    -> syE, syE_2

``"Template"`` must be ``"TMeasyTire"`` and ``"Type"``, where given,
``"Tire"``; every other key the table does not list, known or new, is
reported in ``ChronoTire.unused`` and by an :class:`UnusedParameterWarning`.

Each pair is ``[value at FzN, value at 2*FzN]``.  Chrono weights the dynamic
radius with a load-dependent coefficient, linear in Fz between its values at
FzN and 2*FzN; both are read (``rD_weight``, ``rD_weight_2``,
:func:`tmeasy_sym.model.moments.radius_weight`).
"""

from __future__ import annotations

import json
import re
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import json5

from ..errors import ParameterError, ParameterFileError
from ..files import read_text_file
from .parameters import TireParameters

#: Fictitious velocity [m/s] used when the caller gives none: the value of
#: Rill & Hirschberg 2009, section 4.  Chrono's own TMeasy code hard-wires
#: 0.01 m/s, which its files do not record.
DEFAULT_VN = 0.05

TEMPLATE = "TMeasyTire"

_PARAMS = "Parameters"

_PAIRS = {
    "Longitudinal": (
        ("Initial Slopes dFx/dsx [N]", "dFx0"),
        ("Maximum Fx Load [N]", "FxM"),
        ("Sliding Fx Load [N]", "FxS"),
        ("Slip sx at Maximum Fx", "sxM"),
        ("Slip sx where sliding begins", "sxS"),
    ),
    "Lateral": (
        ("Initial Slopes dFy/dsy [N]", "dFy0"),
        ("Maximum Fy Load [N]", "FyM"),
        ("Sliding Fy Load [N]", "FyS"),
        ("Slip sy at Maximum Fy", "syM"),
        ("Slip sy where sliding begins", "syS"),
    ),
}

_SCALARS = (
    ((_PARAMS, "Tire Load", "Nominal Vertical Force [N]"), "FzN"),
    ((_PARAMS, "Tire Stiffness", "Longitudinal [N/m]"), "cx"),
    ((_PARAMS, "Tire Stiffness", "Lateral [N/m]"), "cy"),
    ((_PARAMS, "Tire Damping", "Longitudinal [Ns/m]"), "dx"),
    ((_PARAMS, "Tire Damping", "Lateral [Ns/m]"), "dy"),
    ((_PARAMS, "Tire Damping", "Vertical [Ns/m]"), "dz"),
    (("Design", "Unloaded Radius [m]"), "r0"),
    (("Design", "Width [m]"), "width"),
)

#: Optional pairs: JSON path -> field (twin field_2).
_OPTIONAL_PAIRS = (
    (("Rolling Resistance Coefficients",), "fR"),
    ((_PARAMS, "Aligning", "Normalized Trail at Zero Slip sy"), "nL0"),
    ((_PARAMS, "Aligning", "Slip sy where Trail Changes Sign"), "sy0"),
    ((_PARAMS, "Aligning", "Slip sy where Trail Tends to Zero"), "syE"),
)

_MISSING = object()

#: A JSON path: object keys (str) and list indices (int).
JsonPath = tuple[str | int, ...]


def json_path(path: JsonPath) -> str:
    """Display form of a JSON path: ``"Parameters/Lateral/Slip sy at Maximum Fy[0]"``."""
    text = ""
    for key in path:
        text += f"[{key}]" if isinstance(key, int) else (f"/{key}" if text else key)
    return text


class UnusedParameterWarning(UserWarning):
    """A parameter file holds values that tmeasy-sym's model does not use."""


@dataclass(frozen=True, slots=True, kw_only=True)
class ChronoTire:
    """Result of :func:`read_chrono_json`.

    Attributes
    ----------
    tire : TireParameters
        The validated tire.
    unused : tuple of str
        JSON paths (``"Design/Mass [kg]"``, ``"Load Index"``) of every value
        in the file that the model does not use, in file order.
    """

    tire: TireParameters
    unused: tuple[str, ...]


class _Document:
    """A parsed file that records which JSON paths were read."""

    def __init__(self, data: Any, file: str) -> None:
        if not isinstance(data, dict):
            raise ParameterFileError(f"{file}: expected a JSON object at the top level")
        self.data = data
        self.file = file
        self.used: set[JsonPath] = set()

    def error(self, path: JsonPath, expected: str, got: Any = _MISSING) -> ParameterFileError:
        found = "" if got is _MISSING else f", got {got!r}"
        where = json_path(path) or "top level"
        return ParameterFileError(f"{self.file}: {where}: expected {expected}{found}")

    def get(self, path: JsonPath) -> Any:
        """The value at ``path``, marked as used; a missing key is an error."""
        node: Any = self.data
        for i, key in enumerate(path):
            if not isinstance(node, dict):
                raise self.error(path[:i], "a JSON object", node)
            if key not in node:
                raise self.error(path, "this key (it is required)")
            node = node[key]
        self.used.add(path)
        return node

    def number(self, path: JsonPath, value: Any) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(path, "a number", value)
        try:
            return float(value)
        except OverflowError:  # an integer beyond 1.8e308
            raise self.error(path, "a finite number", f"{str(value)[:12]}...") from None

    def has(self, path: JsonPath) -> bool:
        """True if every key of ``path`` exists (nothing is marked as used)."""
        node: Any = self.data
        for key in path:
            if not isinstance(node, dict) or key not in node:
                return False
            node = node[key]
        return True

    def scalar(self, path: JsonPath) -> float:
        return self.number(path, self.get(path))

    def pair(self, path: JsonPath, use: tuple[int, ...] = (0, 1)) -> tuple[float, float]:
        """Read ``[at FzN, at 2*FzN]``; only the entries ``use`` count as used."""
        value = self.get(path)
        if not isinstance(value, list) or len(value) != 2:
            raise self.error(path, "a list of 2 numbers [at FzN, at 2*FzN]", value)
        first, second = (self.number((*path, i), v) for i, v in enumerate(value))
        if use != (0, 1):
            self.used.discard(path)
            self.used.update((*path, i) for i in use)
        return first, second

    def unused(self) -> tuple[str, ...]:
        """Display paths of every value not read, in file order."""
        return tuple(json_path(p) for p in _leaves(self.data, (), self.used))


def _leaves(node: Any, path: JsonPath, used: set[JsonPath]) -> Iterator[JsonPath]:
    """Paths below ``path`` that were not read; a partly read list is split."""
    if path in used:
        return
    if isinstance(node, dict):
        for key, value in node.items():
            yield from _leaves(value, (*path, key), used)
    elif isinstance(node, list) and any(u[: len(path)] == path for u in used):
        for i, value in enumerate(node):
            yield from _leaves(value, (*path, i), used)
    else:
        yield path


def _values(doc: _Document) -> dict[str, Any]:
    """TireParameters keyword arguments read from the document."""
    template = doc.get(("Template",))
    if template != TEMPLATE:
        raise doc.error(("Template",), f"{TEMPLATE!r} (only TMeasy tires are read)", template)
    if "Type" in doc.data and doc.get(("Type",)) != "Tire":
        raise doc.error(("Type",), "'Tire'", doc.data["Type"])
    name = doc.get(("Name",)) if "Name" in doc.data else Path(doc.file).stem
    if not isinstance(name, str):
        raise doc.error(("Name",), "a string", name)
    values: dict[str, Any] = {
        "name": name,
        "source": f"Project Chrono TMeasy file {Path(doc.file).name}",
    }
    for path, field_name in _SCALARS:
        values[field_name] = doc.scalar(path)
    if "Coefficient of Friction" in doc.data:  # the friction the characteristic belongs to
        values["mu0"] = doc.scalar(("Coefficient of Friction",))
    stiffness = (_PARAMS, "Tire Stiffness", "Vertical [N/m]")
    values["cz1"], values["cz2"] = doc.pair(stiffness)
    # Chrono's weight is linear in Fz between these two values (model.moments.radius_weight).
    weights = doc.pair((_PARAMS, "Dynamic Radius Weighting Coefficients"))
    values["rD_weight"], values["rD_weight_2"] = weights
    cap = (_PARAMS, "Tire Load", "Maximum Vertical Force [N]")
    if doc.has(cap):
        values["Fz_cap"] = doc.scalar(cap)
    for path, field_name in _OPTIONAL_PAIRS:
        if doc.has(path):
            values[field_name], values[f"{field_name}_2"] = doc.pair(path)
    for section, entries in _PAIRS.items():
        for key, field_name in entries:
            pair = doc.pair((_PARAMS, section, key))
            values[field_name], values[f"{field_name}_2"] = pair
    return values


#: Strings, comments and trailing commas of JSON with comments (RapidJSON's dialect).
_COMMENTS = re.compile(r'"(?:[^"\\\n]|\\.)*"|//[^\n]*|/\*.*?(?:\*/|\Z)', re.S)
_TRAILING_COMMAS = re.compile(r'"(?:[^"\\\n]|\\.)*"|,(?=\s*[\]}])')
#: Longest text [characters] handed to json5 (pure Python, about 60 us per
#: character) when the fast reader refuses it: more than a tire file needs.
JSON5_LIMIT = 32 * 1024


def _keep_strings(match: re.Match) -> str:
    return match[0] if match[0].startswith('"') else " "


def load_json(text: str, file: str = "<text>") -> Any:
    """The document of a Chrono JSON text (``//`` and ``/* */`` comments, trailing commas).

    Python's own JSON reader does the work, after the comments and trailing
    commas are blanked out (strings are kept as they are), so a large file
    takes milliseconds.  A small text it refuses is given to json5 (the
    other forms of JSON5, and its message); a large one is refused with
    the JSON reader's message.

    Raises
    ------
    ParameterFileError
        Not JSON; the message names the file and the position.
    RecursionError
        Nested too deeply (the caller names the file).
    """
    try:
        return json.loads(text)
    except ValueError:
        pass
    stripped = _TRAILING_COMMAS.sub(_keep_strings, _COMMENTS.sub(_keep_strings, text))
    try:
        return json.loads(stripped)
    except json.JSONDecodeError as err:
        if len(text) > JSON5_LIMIT:
            raise ParameterFileError(f"{file}: not a valid JSON file: {err}") from None
    except ValueError as err:  # e.g. an integer of more than 4300 digits
        raise ParameterFileError(f"{file}: not a valid JSON file: {err}") from None
    try:
        return json5.loads(text)
    except ValueError as err:
        printable = str(err).encode("unicode_escape").decode("ascii")
        raise ParameterFileError(f"{file}: not a valid JSON file: {printable}") from None


def read_chrono_json(
    path: str | Path,
    *,
    vN: float = DEFAULT_VN,
    shape: str = "cubic",
    repair: str = "none",
    warn_unused: bool = True,
    **overrides: Any,
) -> ChronoTire:
    """Read a Project Chrono TMeasy tire file (``"Template": "TMeasyTire"``).

    Only fully parameterized files (with a ``"Parameters"`` object) are read;
    Chrono's estimates from ``"Load Index"`` or ``"Maximum Bearing Capacity"``
    are not reproduced.  See the module docstring for the key mapping.

    Parameters
    ----------
    path : str or Path
        The JSON file (``//`` comments and trailing commas are accepted).
    vN : float, optional
        Fictitious velocity of the modified slips [m/s].  Chrono's files do
        not carry it; the default 0.05 m/s is the value of Rill & Hirschberg
        2009 (Chrono's own code uses 0.01 m/s internally).
    shape : {"cubic", "parabolic"}, optional
        Transition between maximum and sliding (docs/model/characteristic.md#parabolic).  Chrono
        itself uses the parabolic one.
    repair : {"none", "chrono"}, optional
        ``"chrono"`` raises dF0 to 2*FM/sM where it is smaller, as Chrono does
        silently.  The default refuses such a set with a ``ParameterError``.
    warn_unused : bool, optional
        Emit one :class:`UnusedParameterWarning` (one line) listing the
        unused keys; ``False`` leaves them in ``ChronoTire.unused`` only.
    **overrides
        Any other ``TireParameters`` field (e.g. ``Fz_max``, ``name``, ``cx``);
        it replaces the value read from the file.

    Returns
    -------
    ChronoTire
        ``.tire`` (validated ``TireParameters``) and ``.unused`` (JSON paths).

    Raises
    ------
    ParameterFileError
        The file is not JSON, is not a TMeasy tire, misses a required key or
        holds a wrong type; the message names the file and the JSON path.
    ParameterError
        A value breaks a rule of the model (from ``TireParameters``), or an
        override is not a field of ``TireParameters``.
    """
    file = str(path)
    text = read_text_file(path, "tire file")  # a missing or binary file says so itself
    try:
        doc = _Document(load_json(text, file), file)
        values = _values(doc)
        unused = doc.unused()
    except RecursionError:
        raise ParameterFileError(f"{file}: not a tire file: nested too deeply") from None
    fields = set(TireParameters.field_names())
    for key, value in overrides.items():
        if key not in fields:
            raise ParameterError(key, value, "is not a field of TireParameters")
    values.update(vN=vN, shape=shape, repair=repair, **overrides)
    tire = TireParameters(**values)
    if unused and warn_unused:
        warnings.warn(
            f"{file}: {len(unused)} values not used by the model: {'; '.join(unused)}",
            UnusedParameterWarning,
            stacklevel=2,
        )
    return ChronoTire(tire=tire, unused=unused)
