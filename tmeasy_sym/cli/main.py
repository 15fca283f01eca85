"""The ``tmeasy`` command line.

Commands of this package: ``hill``, ``forces``, ``curves``.  Other packages
add commands through the entry-point group ``tmeasy.commands``: each entry
is a function ``register(subparsers, common)`` that adds a sub-parser (with
``parents=[common]``) and sets ``func`` on it; ``func(args)`` returns the
JSON-able summary dict (printed by ``--json``) or ``None``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from importlib.metadata import entry_points

from ..errors import SolverError, TMeasyError


def common_parser() -> argparse.ArgumentParser:
    """Options every command accepts: ``--tire``, ``--set``, ``--json``."""
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument(
        "--tire",
        default="paper",
        metavar="NAME_OR_FILE",
        help="built-in tire name (paper) or a Chrono .json / tmeasy .toml file",
    )
    common.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="override a tire, vehicle or scenario value by name (repeatable)",
    )
    common.add_argument("--json", action="store_true", help="print one JSON object only")
    return common


def build_parser() -> argparse.ArgumentParser:
    """The full parser, with plugin commands."""
    from . import commands

    parser = argparse.ArgumentParser(
        prog="tmeasy",
        description="TMeasy tire model with first-order dynamics, as a symbolic CasADi model",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    common = common_parser()
    commands.register(sub, common)
    for entry in sorted(entry_points(group="tmeasy.commands"), key=lambda e: e.name):
        entry.load()(sub, common)
    return parser


def _jsonable(value):
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if hasattr(value, "item"):
        return _jsonable(value.item())
    return value


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        summary = args.func(args)
    except SolverError as err:
        print(f"tmeasy {args.command}: {err}", file=sys.stderr)
        return 3
    except TMeasyError as err:
        print(f"tmeasy {args.command}: {err}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(_jsonable(summary)))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
