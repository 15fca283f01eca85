"""``--set NAME=VALUE`` overrides of tire, car and scenario values by name.

Names are the fields of :class:`TireParameters` and of the car
(:class:`QuarterCarParameters`, the vertical car or the two-track vehicle's
:class:`~tmeasy_sym.params.vehicles.TwoTrackParameters`; the paper's
symbols: ``vN``, ``cx``, ``m``, ...) and the keyword options of the
command's scenario.  An unknown name or a
value that is not a number (where a number is needed) is an error.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping
from typing import TYPE_CHECKING

from ..errors import ParameterError
from .parameters import QuarterCarParameters, TireParameters

if TYPE_CHECKING:
    from ..model.vertical_car import VerticalCarParameters
    from .vehicles import TwoTrackParameters

_TEXT_FIELDS = {"name", "source", "shape", "repair", "convention"}


def parse_sets(items: Iterable[str]) -> dict[str, str]:
    """Split ``NAME=VALUE`` strings; a repeated name takes its last value."""
    out: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise ParameterError("--set", item, "must have the form NAME=VALUE")
        out[name.strip()] = value.strip()
    return out


def parse_value(name: str, text: str) -> object:
    """The value of a ``--set``: text for text fields, else a float."""
    if name in _TEXT_FIELDS:
        return text
    if text.lower() == "none":
        return None
    try:
        return float(text)
    except ValueError:
        raise ParameterError(name, text, "must be a number") from None


def apply_overrides(
    sets: Mapping[str, str],
    *,
    tire: TireParameters,
    car: QuarterCarParameters | VerticalCarParameters | TwoTrackParameters,
    scenario_names: Iterable[str] = (),
) -> tuple[TireParameters, QuarterCarParameters, dict[str, object]]:
    """Apply overrides to the tire, the car and the scenario options.

    Returns the new tire and car (validated again) and a dict of scenario
    options.  Names found in no target raise :class:`ParameterError` that
    lists what can be set.
    """
    tire_names = set(TireParameters.field_names())
    car_names = set(type(car).field_names())  # the quarter car, vertical car or vehicle
    scenario_names = set(scenario_names)
    tire_kw, car_kw, scenario_kw = {}, {}, {}
    for name, text in sets.items():
        value = parse_value(name, text)
        if name in tire_names:
            tire_kw[name] = value
        elif name in car_names:
            car_kw[name] = value
        elif name in scenario_names:
            scenario_kw[name] = value
        else:
            known = sorted(tire_names | car_names | scenario_names)
            raise ParameterError(name, text, f"is not a known name; known: {', '.join(known)}")
    if tire_kw and tire.assumed:  # a value the user sets is no longer the set's assumption
        tire_kw.setdefault("assumed", tuple(n for n in tire.assumed if n not in tire_kw))
    return dataclasses.replace(tire, **tire_kw), dataclasses.replace(car, **car_kw), scenario_kw
