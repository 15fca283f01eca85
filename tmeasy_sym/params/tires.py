"""Load a tire by built-in name or from a file."""

from __future__ import annotations

import os
from collections.abc import Callable
from functools import partial
from importlib import resources
from pathlib import Path

from ..errors import ParameterError, ParameterFileError
from .io_chrono import read_chrono_json
from .io_toml import read_toml
from .parameters import TireParameters
from .sets import TOML_SETS, paper_tire


def _packaged(file: str) -> TireParameters:
    """A built-in set stored as a TOML file of :mod:`tmeasy_sym.params.sets`."""
    with resources.as_file(resources.files("tmeasy_sym.params.sets") / file) as path:
        return read_toml(path)


#: Built-in tires by name.
BUILTIN: dict[str, Callable[[], TireParameters]] = {
    "paper": paper_tire,
    **{name: partial(_packaged, file) for name, file in TOML_SETS.items()},
}


def builtin_names() -> tuple[str, ...]:
    """Names of the built-in tires, as :func:`load_tire` accepts them."""
    return tuple(BUILTIN)


def builtin_sets() -> list[dict]:
    """Every built-in tire: name, source, load dependence and lateral data.

    Returns
    -------
    list of dict
        ``{"name", "source", "load_dependent", "lateral", "FzN_N",
        "Fz_range_N", "assumed"}`` per set, in the order of :data:`BUILTIN`;
        ``assumed`` lists the fields whose values are assumed, not from the source.
    """
    rows = []
    for name, make in BUILTIN.items():
        tire = make()
        rows.append(
            {
                "name": name,
                "source": tire.source,
                "load_dependent": tire.load_dependent,
                "lateral": tire.has_axis("y"),
                "FzN_N": tire.FzN,
                "Fz_range_N": list(tire.load_range),
                "assumed": list(tire.assumed),
            }
        )
    return rows


def load_tire(name_or_path: str | Path) -> TireParameters:
    """A built-in tire by name, or a tire read from a file.

    Parameters
    ----------
    name_or_path : str or Path
        A built-in name (:func:`builtin_names`: ``"paper"``, Rill &
        Hirschberg 2009; ``"hmmwv"``, ``"hmmwv-converted"``,
        ``"suv-converted"``, Project Chrono's sets), a Project Chrono TMeasy
        file ending in ``.json`` (read with
        :func:`~tmeasy_sym.params.io_chrono.read_chrono_json` and its
        defaults, e.g. vN = 0.05 m/s; the unused keys are reported by an
        ``UnusedParameterWarning``) or a tmeasy-sym file ending in ``.toml``.
        Call the readers directly for their options.

    Returns
    -------
    TireParameters
        The validated tire.

    Raises
    ------
    ParameterFileError
        Neither a built-in name nor a ``.json``/``.toml`` file; a missing,
        binary or bad file.
    ParameterError
        ``name_or_path`` is neither a str nor a path; a value of the file
        breaks its field's rule (the message names the field).
    """
    if not isinstance(name_or_path, (str, os.PathLike)) or isinstance(name_or_path, bytes):
        shown = type(name_or_path).__name__
        raise ParameterError("name_or_path", shown, "must be a built-in name (str) or a path")
    if isinstance(name_or_path, str) and name_or_path in BUILTIN:
        return BUILTIN[name_or_path]()
    suffix = Path(name_or_path).suffix.lower()
    if suffix == ".json":
        return read_chrono_json(name_or_path).tire
    if suffix == ".toml":
        return read_toml(name_or_path)
    raise ParameterFileError(
        f"{name_or_path!s}: not a built-in tire ({', '.join(BUILTIN)}) nor a file"
        " ending in .json (Project Chrono TMeasy) or .toml (tmeasy-sym)"
    )
