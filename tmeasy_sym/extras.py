"""Optional dependencies, imported where they are used.

The base install is CasADi, NumPy, Matplotlib and small pure-Python helpers.
The extras of ``pyproject.toml`` add the rest:

- ``gsa``: SALib, SciPy and Dask distributed (:mod:`studies.gsa`, ``tmeasy gsa``);
- ``pandas``: pandas (the results' ``to_pandas()``).

A feature that needs one calls :func:`require_extra` at its point of use, so
that a missing module is one line with the install command (the command line
exits with 2 on it), not a traceback at import time.
"""

from __future__ import annotations

import functools
import importlib
from importlib.metadata import EntryPoint, entry_points
from types import ModuleType

from .errors import MissingExtraError


def require_extra(module: str, extra: str, what: str | None = None) -> ModuleType:
    """The imported ``module``, or MissingExtraError naming the extra that installs it.

    Parameters
    ----------
    module : str
        Dotted module name (``"SALib.sample.morris"``, ``"distributed"``).
    extra : str
        The extra of tmeasy-sym that installs it (``"gsa"``).
    what : str, optional
        What needs it, for the message (default: ``"this feature"``).

    Raises
    ------
    MissingExtraError
        The module (or one it imports) cannot be imported; the message is
        ``WHAT needs MODULE, an optional dependency: pip install "tmeasy-sym[EXTRA]"``.
    """
    try:
        return importlib.import_module(module)
    except ImportError:
        raise MissingExtraError(module.partition(".")[0], extra, what or "this feature") from None


@functools.cache
def _all_entry_points():
    """Every installed distribution's entry points, read once per process."""
    return entry_points()


@functools.cache
def installed_entry_points(group: str) -> tuple[EntryPoint, ...]:
    """The entry points of ``group`` in the installed distributions, sorted by name.

    The distributions' metadata is read once per process for all groups:
    reading it takes 10 to 20 ms, and the command line asks for three groups
    each time it builds its parser (``entry_points(group=...)`` read it anew
    for each).
    """
    return tuple(sorted(_all_entry_points().select(group=group), key=lambda e: e.name))
