"""The road mini-language of the command line: ``--road SPEC``.

A SPEC is one or more terms joined by ``+`` (their heights add up):

==============================  ==============================================
term                            road (lengths in m, angles in deg)
==============================  ==============================================
``flat``                        the plane z = 0
``slope:DEG[,CROSS]``           inclined plane, DEG uphill in +x (CROSS in +y)
``ramp:HEIGHT,LENGTH@START``    C2 rise of HEIGHT over LENGTH from x = START
``step:HEIGHT[,WIDTH]@X``       step at x = X, a C2 ramp WIDTH wide (1 mm)
``bump:HEIGHT,LENGTH@X``        cosine-squared bump of base LENGTH peaking at X
``sine:AMP,WAVELENGTH[,HEADING[,PHASE]]``
                                sine waves running in direction HEADING (0: x)
``points:FILE.csv``             measured profile z(x), two columns x, z
==============================  ==============================================

Examples: ``slope:15``, ``step:0.05@2.0``, ``slope:15+bump:0.02,1.0@25``,
``sine:0.02,1.5``, ``sine:0.01,2,90`` (lateral waves, for camber).
A bad SPEC raises :class:`~tmeasy_sym.errors.ParameterError` naming the
term and the rule.
"""

from __future__ import annotations

import math

from ..errors import ParameterError
from .profile import Profile
from .surfaces import Bump, Plane, Ramp, Road, RoadSum, Sine, Step

_FORMS = {
    "flat": "flat",
    "slope": "slope:DEG[,CROSS_DEG]",
    "ramp": "ramp:HEIGHT,LENGTH@START",
    "step": "step:HEIGHT[,WIDTH]@X",
    "bump": "bump:HEIGHT,LENGTH@X",
    "sine": "sine:AMPLITUDE,WAVELENGTH[,HEADING_DEG[,PHASE_DEG]]",
    "points": "points:FILE.csv",
}


def parse_road(spec: str) -> Road:
    """The road described by ``spec`` (see the module docstring).

    Raises
    ------
    ParameterError
        Unknown term, wrong number of values, a value that is not a finite
        number, or a value the road refuses (e.g. a zero step height).
    """
    if not isinstance(spec, str) or not spec.strip():
        raise ParameterError("road", spec, "must be a non-empty road spec, e.g. 'step:0.05@2.0'")
    terms = [t.strip() for t in spec.split("+")]
    if any(not t for t in terms):
        raise ParameterError("road", spec, "has an empty term between '+' signs")
    roads = [_term(t) for t in terms]
    return roads[0] if len(roads) == 1 else RoadSum(parts=tuple(roads))


def _term(term: str) -> Road:
    kind, _, rest = term.partition(":")
    kind = kind.strip().lower()
    if kind not in _FORMS:
        raise ParameterError("road", term, f"unknown road '{kind}'; known: {', '.join(_FORMS)}")
    if kind == "flat":
        if rest.strip():
            raise ParameterError("road", term, "'flat' takes no values")
        return Plane()
    if kind == "points":
        if not rest.strip():
            raise ParameterError("road", term, f"must have the form {_FORMS[kind]}")
        return Profile.from_csv(rest.strip())
    values, at = _values(term, kind, rest)
    try:
        return _build(kind, values, at)
    except ParameterError as err:
        raise ParameterError("road", term, f"{err.field} = {err.value!r}: {err.rule}") from None


def _values(term: str, kind: str, rest: str) -> tuple[list[float], float | None]:
    body, sep, position = rest.partition("@")
    needs_at = kind in ("ramp", "step", "bump")
    if needs_at != bool(sep):
        rule = "needs '@POSITION'" if needs_at else "takes no '@POSITION'"
        raise ParameterError("road", term, f"{rule}; form: {_FORMS[kind]}")
    counts = {"slope": (1, 2), "ramp": (2, 2), "step": (1, 2), "bump": (2, 2), "sine": (2, 4)}
    cells = [c.strip() for c in body.split(",")] if body.strip() else []
    lo, hi = counts[kind]
    if not lo <= len(cells) <= hi:
        count = f"{lo}" if lo == hi else f"{lo} to {hi}"
        raise ParameterError("road", term, f"takes {count} values; form: {_FORMS[kind]}")
    values = [_number(term, c) for c in cells]
    return values, (_number(term, position) if sep else None)


def _number(term: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ParameterError("road", term, f"'{text}' is not a number") from None
    if not math.isfinite(value):
        raise ParameterError("road", term, f"'{text}' is not finite")
    return value


def _build(kind: str, v: list[float], at: float | None) -> Road:
    if kind == "slope":
        return Plane(slope_deg=v[0], cross_slope_deg=v[1] if len(v) > 1 else 0.0)
    if kind == "ramp":
        return Ramp(height_m=v[0], length=v[1], start=at)
    if kind == "step":
        return Step(height_m=v[0], position=at, **({"width": v[1]} if len(v) > 1 else {}))
    if kind == "bump":
        return Bump(height_m=v[0], length=v[1], position=at)
    names = ("amplitude", "wavelength", "heading_deg", "phase_deg")
    return Sine(**dict(zip(names, v, strict=False)))
