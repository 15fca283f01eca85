"""``tmeasy tires``: the built-in tire sets, with their sources."""

from __future__ import annotations

from ..errors import ParameterError
from ..params.tires import builtin_sets
from .helptext import command_help


def register(sub, common) -> None:
    """Add ``tires`` to the sub-parsers."""
    tires = sub.add_parser(
        "tires",
        parents=[common],
        help="list the built-in tire sets (names for --tire) with their sources",
        **command_help(
            "List the built-in tire sets (the names --tire takes) with their sources.",
            details="For each set: its name, whether it is load dependent and has lateral"
            " data, its nominal load and validated load range, its source, and the values that"
            " are assumed (not from the source).",
            outputs=(
                "tires: a list of {name, source, load_dependent, lateral, FzN_N,"
                " Fz_range_N, assumed}",
            ),
            examples=("tmeasy tires", "tmeasy tires --json"),
        ),
    )
    tires.set_defaults(func=run_tires)


def run_tires(args) -> dict:
    """List the built-in sets; returns ``{"tires": [...]}``."""
    if args.set:
        raise ParameterError("--set", args.set[0], "tires lists every built-in set; no --set")
    if args.tire != "paper":
        raise ParameterError("--tire", args.tire, "tires lists every built-in set; no --tire")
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
