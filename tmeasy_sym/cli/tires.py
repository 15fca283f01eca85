"""``tmeasy tires``: the built-in tire sets, with their sources; ``--guess SIZE``: the
engineer's guess of a set from a size designation (docs/model/guess.md)."""

from __future__ import annotations

from dataclasses import fields
from pathlib import Path

from ..errors import ParameterError
from ..params.guess import guess_kind, guess_tire
from ..params.io_toml import tire_to_dict, write_toml
from ..params.parameters import TireParameters
from ..params.tire_size import parse_tire_size
from ..params.tires import builtin_sets
from .helptext import command_help


def register(sub, common) -> None:
    """Add ``tires`` to the sub-parsers."""
    tires = sub.add_parser(
        "tires",
        parents=[common],
        help="list the built-in tire sets (names for --tire), or guess a set from a tire size",
        **command_help(
            "List the built-in tire sets (the names --tire takes) with their sources, or"
            " guess a full set from a tire size with --guess.",
            details="For each set: its name, whether it is load dependent and has lateral"
            " data, its nominal load and validated load range, its source, and the values that"
            " are assumed (not from the source). --guess SIZE gives the engineer's guess"
            " (Rill 2015, as Project Chrono 8 implements it) from a size designation such as"
            " '205/55 R16 91V': every value is assumed; --out writes it as a tmeasy TOML file"
            " that --tire reads.",
            outputs=(
                "tires: a list of {name, source, load_dependent, lateral, FzN_N,"
                " Fz_range_N, assumed}",
                "with --guess: guess: {spec, kind, load_index, max_load_kg, speed_symbol,"
                " max_speed_kmh, tire, out}",
            ),
            examples=(
                "tmeasy tires",
                "tmeasy tires --json",
                'tmeasy tires --guess "205/55 R16 91V"',
                'tmeasy tires --guess "315/80 R22.5 156/150L" --out truck.toml --json',
            ),
        ),
    )
    tires.add_argument(
        "--guess",
        metavar="SIZE",
        help="guess a full set from a tire size designation, e.g. '205/55 R16 91V'"
        " (default: list the built-in sets)",
    )
    tires.add_argument(
        "--out",
        metavar="FILE.toml",
        help="with --guess: write the guessed set to this tmeasy TOML file (default: none)",
    )
    tires.set_defaults(func=run_tires, out_is_file=True)


def run_tires(args) -> dict:
    """List the built-in sets (``{"tires": [...]}``) or guess one (``{"guess": {...}}``)."""
    if args.set:
        raise ParameterError("--set", args.set[0], "tires lists every built-in set; no --set")
    if args.tire != "paper":
        raise ParameterError("--tire", args.tire, "tires lists every built-in set; no --tire")
    if args.out is not None and args.guess is None:
        raise ParameterError("--out", args.out, "writes the set of --guess; give --guess SIZE")
    if args.guess is not None:
        return {"guess": run_guess(args)}
    rows = builtin_sets()
    if not args.json:
        print(f"{'name':16s} {'load dep.':9s} {'lateral':7s} {'FzN [N]':>9s}  source")
        for row in rows:
            flags = f"{'yes' if row['load_dependent'] else 'no':9s} "
            flags += f"{'yes' if row['lateral'] else 'no':7s}"
            print(f"{row['name']:16s} {flags} {row['FzN_N']:9.1f}  {row['source']}")
            if row["assumed"]:
                print(f"{'':16s} assumed (not from the source): {', '.join(row['assumed'])}")
    return {"tires": rows}


def run_guess(args) -> dict:
    """The set of ``--guess``: printed (not with ``--json``), written to ``--out``."""
    if args.out is not None and Path(args.out).suffix.lower() != ".toml":
        raise ParameterError("--out", args.out, "must end in .toml (a tmeasy tire file)")
    try:
        size = parse_tire_size(args.guess, field="--guess")
        tire = guess_tire(args.guess)
    except ParameterError as err:
        if err.field == "spec":
            raise ParameterError("--guess", args.guess, err.rule) from None
        raise
    if args.out is not None:
        write_toml(tire, args.out, comment=file_comment(tire))
    if not args.json:
        print_tire(tire)
        if args.out is not None:
            print(f"written to {args.out}")
    return {
        "spec": size.text,
        "kind": guess_kind(size),
        "load_index": size.load_index,
        "max_load_kg": size.max_load_kg,
        "speed_symbol": size.speed_symbol,
        "max_speed_kmh": size.max_speed_kmh,
        "tire": tire_to_dict(tire),
        "out": args.out,
    }


def file_comment(tire: TireParameters) -> str:
    """Header of a guessed tire's TOML file: where the values come from."""
    return (
        f"Engineer's guess of a TMeasy set for the tire {tire.name}, made by tmeasy-sym\n"
        "(tmeasy tires --guess; docs/model/guess.md) after G. Rill, \"An Engineer's Guess on\n"
        "Tyre Model Parameter Made Possible with TMeasy\" (2015), as Project Chrono 8.0.0's\n"
        "ChTMeasyTire implements it (BSD-3-Clause).\n"
        "Every value is ASSUMED, not measured: each is marked 'assumed' and listed in the\n"
        f"key 'assumed'.\nSource: {tire.source}"
    )


def print_tire(tire: TireParameters) -> None:
    """One line per given field: name, value, unit and meaning."""
    print(f"{tire.name}: {tire.source}")
    for f in fields(TireParameters):
        value = getattr(tire, f.name)
        if f.name in ("name", "source", "assumed") or value is None:
            continue
        unit = f.metadata.get("unit", "")
        shown = f"{value:.6g}" if isinstance(value, float) else str(value)
        mark = "  (assumed)" if f.name in tire.assumed else ""
        print(f"  {f.name:12s} {shown:>12s} {unit:10s} {f.metadata.get('meaning', '')}{mark}")
