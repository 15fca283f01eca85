"""FMU models of other packages for ``tmeasy fmu --model NAME`` (entry-point group
``tmeasy.fmu_models``).

tmeasy_sym never imports the packages above it (``ocp``, ``studies``); a
package that has an FMU to offer names an :class:`FmuPlugin` in the group,
as ``ocp`` does for the NMPC (``nmpc-abs = "ocp.control.fmu:FMU_PLUGIN"``
in pyproject.toml).  ``tmeasy fmu`` lists the plugins' names beside its own
models, lets each add its options to the command's parser and hands the
parsed arguments to the chosen one's ``build``.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass

from ..extras import installed_entry_points

#: The entry-point group of the FMU models of other packages.
GROUP = "tmeasy.fmu_models"


@dataclass(frozen=True, slots=True, kw_only=True)
class FmuPlugin:
    """An FMU model offered by another package.

    Attributes
    ----------
    name : str
        The ``--model`` name.
    help : str
        The model's paragraph of the command's help: what the FMU computes, its
        inputs, outputs and sample time.
    options : tuple of str
        The ``dest`` names of the options ``add_arguments`` adds (default
        None each); ``tmeasy fmu`` refuses them with another model.
    add_arguments : callable
        ``add_arguments(parser)``: its options on the ``fmu`` parser.
    build : callable
        ``build(args) -> dict``: builds ``args.out`` and returns the JSON summary;
        user errors raise :class:`~tmeasy_sym.errors.ParameterError` naming the option.
    json_keys : tuple of str
        The keys of that summary beyond the command's own (listed in the help).
    examples : tuple of str
        Command lines for the help, each starting with ``tmeasy fmu``.
    """

    name: str
    help: str
    options: tuple[str, ...]
    add_arguments: Callable[[argparse.ArgumentParser], None]
    build: Callable[[argparse.Namespace], dict]
    json_keys: tuple[str, ...] = ()
    examples: tuple[str, ...] = ()


def _entry_points():
    """The group's entry points (a function of its own: tests replace it)."""
    return installed_entry_points(GROUP)


def fmu_plugins() -> dict[str, FmuPlugin]:
    """The FMU plugins installed, by name (sorted)."""
    found = {}
    for entry in sorted(_entry_points(), key=lambda e: e.name):
        plugin = entry.load()
        if not isinstance(plugin, FmuPlugin) or plugin.name != entry.name:
            raise TypeError(f"entry point {entry.name} = {entry.value} is not its FmuPlugin")
        found[entry.name] = plugin
    return found
