"""The options the commands share, and the setup they read: one registry.

:data:`COMMON_OPTIONS` names the options every command accepts (``--tire``,
``--set``, ``--json``, ``--quiet``) by their ``dest``; :func:`common_parser`
builds a fresh parent parser from it, with a command's own help text or
default for any of them (``tmeasy vehicle``'s ``--tire`` defaults to the
vehicle's own tire) -- no command edits argparse's private state.  The
``--convention`` option, the names ``--set`` gives the hill maneuver and
:func:`setup` (tire, car and scenario options from ``--tire``, ``--set``,
``--convention``) are here too, so that the command modules import this one
and never each other.
"""

from __future__ import annotations

import argparse
import dataclasses
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

from ..errors import ParameterError
from ..params.overrides import apply_overrides, parse_sets
from ..params.parameters import CONVENTIONS, TireParameters
from ..params.sets import paper_quarter_car
from ..params.tires import load_tire


@dataclasses.dataclass(frozen=True, slots=True)
class Option:
    """One shared option: its flags and the keywords of ``add_argument``."""

    flags: tuple[str, ...]
    settings: Mapping[str, Any]


#: The options every command accepts, by ``dest``.
COMMON_OPTIONS: Mapping[str, Option] = MappingProxyType({
    "tire": Option(("--tire",), {
        "default": "paper",
        "metavar": "NAME_OR_FILE",
        "help": "built-in tire name (see 'tmeasy tires') or a Chrono .json / tmeasy .toml file",
    }),
    "set": Option(("--set",), {
        "action": "append",
        "default": [],
        "metavar": "NAME=VALUE",
        "help": "override a tire, vehicle or scenario value by name (repeatable; default: none)",
    }),
    "json": Option(("--json",), {"action": "store_true", "help": "print one JSON object only"}),
    "quiet": Option(("--quiet",), {
        "action": "store_true",
        "help": "no notes on stderr (errors are still printed)",
    }),
})  # fmt: skip

#: The scenario values ``--set`` gives the hill maneuver (besides the tire's and car's fields).
HILL_OPTIONS = ("alpha_deg", "TD", "TBmax", "drive_start", "brake_start", "release", "end")


def common_parser(
    overrides: Mapping[str, Mapping[str, Any]] | None = None,
) -> argparse.ArgumentParser:
    """The parent parser of :data:`COMMON_OPTIONS`, built afresh.

    Parameters
    ----------
    overrides : dict, optional
        ``dest`` -> keywords that replace the registry's for this parser
        (e.g. ``{"tire": {"help": ...}}``).

    Raises
    ------
    ParameterError
        ``overrides`` names an option that is not in the registry.
    """
    overrides = overrides or {}
    unknown = sorted(set(overrides) - set(COMMON_OPTIONS))
    if unknown:
        known = ", ".join(COMMON_OPTIONS)
        raise ParameterError("overrides", unknown, f"names no common option ({known})")
    common = argparse.ArgumentParser(add_help=False)
    for dest, option in COMMON_OPTIONS.items():
        common.add_argument(*option.flags, **{**option.settings, **overrides.get(dest, {})})
    return common


def add_convention_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--convention paper|chrono8`` (default: the tire's own, ``paper`` for the sets)."""
    parser.add_argument(
        "--convention",
        choices=CONVENTIONS,
        default=None,
        help="the paper's equations or Project Chrono 8's ChTMeasyTire (vN*hx, its dF0"
        " repair and parabolic transition; docs: Migrating from Chrono) (default: the tire's)",
    )


def apply_convention(args, tire: TireParameters) -> TireParameters:
    """``tire`` under the ``--convention`` of ``args`` (unchanged without the option).

    Raises
    ------
    ParameterError
        ``--set convention=...`` asks for another convention than ``--convention``.
    """
    convention = getattr(args, "convention", None)
    if convention is None or convention == tire.convention:
        return tire
    if "convention" in parse_sets(args.set):
        raise ParameterError(
            "--convention", convention, f"contradicts --set convention={tire.convention}"
        )
    return dataclasses.replace(tire, convention=convention)


def setup(args, scenario_names=()):
    """Tire, car and scenario options from ``--tire``, ``--set`` and ``--convention``."""
    tire, car, options = apply_overrides(
        parse_sets(args.set),
        tire=load_tire(args.tire),
        car=paper_quarter_car(),
        scenario_names=scenario_names,
    )
    return apply_convention(args, tire), car, options
