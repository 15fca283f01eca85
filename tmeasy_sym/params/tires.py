"""Load a tire by built-in name or from a file."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from ..errors import ParameterFileError
from .io_chrono import read_chrono_json
from .io_toml import read_toml
from .parameters import TireParameters
from .sets import paper_tire

#: Built-in tires by name.
BUILTIN: dict[str, Callable[[], TireParameters]] = {"paper": paper_tire}


def load_tire(name_or_path: str | Path) -> TireParameters:
    """A built-in tire by name, or a tire read from a file.

    Parameters
    ----------
    name_or_path : str or Path
        ``"paper"`` (Rill & Hirschberg 2009), a Project Chrono TMeasy file
        ending in ``.json`` (read with :func:`~tmeasy_sym.params.io_chrono.read_chrono_json`
        and its defaults, e.g. vN = 0.05 m/s; the unused keys are reported by
        an ``UnusedParameterWarning``) or a tmeasy-sym file ending in ``.toml``.
        Call the readers directly for their options.

    Returns
    -------
    TireParameters
        The validated tire.

    Raises
    ------
    ParameterFileError
        Neither a built-in name nor a ``.json``/``.toml`` file, or a bad file.
    """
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
