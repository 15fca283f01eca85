"""The TOML form of a two-track vehicle.

A file holds one vehicle::

    format = "tmeasy-sym vehicle"
    version = 1

    [vehicle]
    name = "hmmwv"
    m = 2569.966  # [kg] total mass, wheels included
    ...

The keys of ``[vehicle]`` are exactly the fields of
:class:`~tmeasy_sym.params.vehicles.TwoTrackParameters`; a missing key takes
the field's default (an error where there is none).  Floats are written in
Python's shortest round-trip form, so ``read_vehicle_toml(write_vehicle_toml(v))``
gives back an equal vehicle.  Unknown keys, a wrong ``format`` or
``version`` are errors.
"""

from __future__ import annotations

from dataclasses import fields
from pathlib import Path
from typing import Any

from ..errors import ParameterFileError
from ..files import atomic_write
from .io_toml import commented_document, file_number, read_table, require_keys
from .two_track import TEXT_FIELDS, TwoTrackParameters

FORMAT = "tmeasy-sym vehicle"
VERSION = 1


def vehicle_to_dict(vehicle: TwoTrackParameters) -> dict[str, Any]:
    """The ``[vehicle]`` table: field name -> value (text or float), in field order."""
    return {
        n: getattr(vehicle, n) if n in TEXT_FIELDS else float(getattr(vehicle, n))
        for n in TwoTrackParameters.field_names()
    }


def vehicle_from_dict(table: dict[str, Any], *, file: str = "<dict>") -> TwoTrackParameters:
    """A vehicle from a ``[vehicle]`` table.

    Raises
    ------
    ParameterFileError
        An unknown key, a text field that is not a string, a number that is not
        a number, or a missing key without a default.
    ParameterError
        A value breaks a rule of :class:`TwoTrackParameters`.
    """
    known = TwoTrackParameters.field_names()
    for key, value in table.items():
        if key not in known:
            raise ParameterFileError(
                f"{file}: [vehicle] {key} = {value!r}: unknown key; the keys are the fields"
                f" of TwoTrackParameters: {', '.join(known)}"
            )
        text = key in TEXT_FIELDS
        if text != isinstance(value, str) or isinstance(value, bool):
            kind = "a string" if text else "a number"
            raise ParameterFileError(f"{file}: [vehicle] {key} = {value!r}: expected {kind}")
    require_keys(TwoTrackParameters, table, file=file, table_name="vehicle")
    return TwoTrackParameters(
        **{
            k: v if k in TEXT_FIELDS else float(file_number(file, "vehicle", k, v))
            for k, v in table.items()
        }
    )


def read_vehicle_toml(path: str | Path) -> TwoTrackParameters:
    """Read a vehicle from a tmeasy-sym vehicle TOML file.

    Raises
    ------
    ParameterFileError
        Not TOML, wrong ``format``/``version``, no ``[vehicle]`` table, an
        unknown key; the message names the file and the key.
    ParameterError
        A value breaks a rule of the vehicle.
    """
    table, file = read_table(path, fmt=FORMAT, version=VERSION, table="vehicle")
    return vehicle_from_dict(table, file=file)


def write_vehicle_toml(
    vehicle: TwoTrackParameters, path: str | Path, *, comment: str = ""
) -> None:
    """Write ``vehicle`` atomically, each key followed by its unit and meaning."""
    text = commented_document(
        vehicle_to_dict(vehicle),
        {f.name: f.metadata for f in fields(TwoTrackParameters)},
        title="Two-track vehicle parameters, read by"
        " tmeasy_sym.params.io_vehicle.read_vehicle_toml",
        fmt=FORMAT,
        version=VERSION,
        table="vehicle",
        comment=comment,
    )
    with atomic_write(path) as handle:
        handle.write(text)
