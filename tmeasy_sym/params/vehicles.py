"""Parameters of the two-track vehicle (docs/model/vehicle.md): dataclass and built-ins.

:class:`TwoTrackParameters` (defined in :mod:`tmeasy_sym.params.two_track`,
re-exported here) is a planar vehicle on four wheels.  Built-in vehicles
(:func:`load_vehicle`):

- ``"hmmwv"``: Project Chrono's HMMWV, from its vehicle data files (values and
  sources in ``sets/hmmwv_vehicle.toml``), on the ``hmmwv`` tire set;
- ``"paper"``: four of the paper's quarter cars (:func:`four_quarter_cars`):
  equal axle loads and no centre-of-gravity height, so that each wheel
  carries what the quarter car carries, on the ``paper`` tire.
"""

from __future__ import annotations

from collections.abc import Callable
from importlib import resources
from pathlib import Path

from ..errors import ParameterError
from .io_vehicle import read_vehicle_toml
from .sets import paper_quarter_car
from .two_track import (
    TEXT_FIELDS,
    TwoTrackParameters,
    four_quarter_cars,
    vehicle_layout,
    vehicle_vector,
)

__all__ = [
    "BUILTIN_VEHICLES",
    "TEXT_FIELDS",
    "TwoTrackParameters",
    "four_quarter_cars",
    "load_vehicle",
    "vehicle_layout",
    "vehicle_vector",
]


def _paper() -> TwoTrackParameters:
    return four_quarter_cars(paper_quarter_car())


def _hmmwv() -> TwoTrackParameters:
    with resources.as_file(resources.files("tmeasy_sym.params.sets") / "hmmwv_vehicle.toml") as p:
        return read_vehicle_toml(p)


#: Built-in vehicles by name.
BUILTIN_VEHICLES: dict[str, Callable[[], TwoTrackParameters]] = {
    "hmmwv": _hmmwv,
    "paper": _paper,
}


def load_vehicle(name_or_path: str | Path) -> TwoTrackParameters:
    """A built-in vehicle by name, or a vehicle TOML file (:mod:`.io_vehicle`).

    Raises
    ------
    ParameterError
        An unknown name that is not a ``.toml`` file; the message lists the
        built-in names.
    """
    text = str(name_or_path)
    if text in BUILTIN_VEHICLES:
        return BUILTIN_VEHICLES[text]()
    if text.endswith(".toml"):
        return read_vehicle_toml(text)
    known = ", ".join(BUILTIN_VEHICLES)
    raise ParameterError("vehicle", text, f"is not a built-in vehicle ({known}) or a .toml file")
