"""The help of a command: what it computes, its outputs, its parameters, an example.

Every sub-command's ``--help`` (and the generated command-line page,
``docs/gen_cli.py``) reads the same way: one sentence of what the command
computes (the description, with any details as a second paragraph), then in
the epilog its outputs (the keys of ``--json``), its parameters (the names
``--set`` or ``--params`` take) and example command lines.  The epilog's
blocks are kept as written (:class:`tmeasy_sym.cli.main.HelpFormatter`).
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence

#: Width of the wrapped name lists (within argparse's usual terminal width).
WIDTH = 86


def name_block(title: str, names: Sequence[str]) -> str:
    """``title:`` and the names, comma-separated, wrapped and indented by two."""
    body = textwrap.fill(
        ", ".join(names),
        width=WIDTH,
        initial_indent="  ",
        subsequent_indent="  ",
        break_on_hyphens=False,
    )
    return textwrap.fill(f"{title}:", width=WIDTH, break_on_hyphens=False) + "\n" + body


def command_help(
    summary: str,
    *,
    details: str = "",
    outputs: Sequence[str] = (),
    outputs_title: str = "outputs (the keys of --json)",
    parameters: Sequence[str] = (),
    parameters_title: str = "parameters (--set NAME=VALUE)",
    examples: Sequence[str],
) -> dict[str, str]:
    """``description`` and ``epilog`` keywords of ``add_parser``.

    Parameters
    ----------
    summary : str
        One sentence: what the command computes.
    details : str
        More of the description (a second paragraph), optional.
    outputs, parameters : sequence of str
        Names listed in the epilog under ``outputs_title`` and ``parameters_title``.
    examples : sequence of str
        Whole command lines, each starting with ``tmeasy COMMAND``.
    """
    if not examples or not all(e.startswith("tmeasy ") for e in examples):
        raise ValueError(f"examples must be command lines starting with 'tmeasy ': {examples!r}")
    blocks = []
    if outputs:
        blocks.append(name_block(outputs_title, outputs))
    if parameters:
        blocks.append(name_block(parameters_title, parameters))
    title = "example" if len(examples) == 1 else "examples"
    blocks.append(f"{title}:\n" + "\n".join(f"  {e}" for e in examples))
    description = summary if not details else f"{summary}\n\n{details}"
    return {"description": description, "epilog": "\n\n".join(blocks)}


#: The help of the commands whose modules do not set it themselves (``forces`` and
#: ``curves`` of :mod:`tmeasy_sym.cli.forces`), added by :func:`complete`.
LATE_HELP = {
    "forces": dict(
        summary="Compute the steady-state tire forces and moments at the slips --sx, --sy"
        " (the physical slips, or sxN, syN with --normalized) and the load --fz.",
        outputs=(
            "Fx_N",
            "Fy_N",
            "sx",
            "sy",
            "sxN",
            "syN",
            "hx",
            "hy",
            "Fz_N",
            "shape",
            "convention",
            "Mz_Nm",
            "Mx_Nm",
            "My_Nm",
            "Fy_camber_N",
            "trail_m",
            "contact_length_m",
            "camber_deg",
            "rolling",
        ),
        parameters=("every TireParameters field (vN, dFx0, FxM, sxM, ...)",),
        examples=(
            "tmeasy forces --sx 0.05 --sy 0.02",
            "tmeasy forces --sx 0.1 --tire hmmwv --fz 5000 --json",
        ),
    ),
    "curves": dict(
        summary="Compute the pure characteristics Fx(sx), Fy(sy) at several loads: a table"
        " of Fx, Fy per load and, with --plot, a figure with the combined-slip force map.",
        outputs=(
            "Fz_LOAD_N: {FxM_N, FyM_N} per load",
            "table: {slip, slips, loads_N, Fx_N, Fy_N}",
        ),
        parameters=("every TireParameters field (vN, dFx0, FxM, sxM, ...)",),
        examples=("tmeasy curves --plot curves.png", "tmeasy curves --tire hmmwv --json"),
    ),
}


def complete(subparsers) -> None:
    """Give the commands of :data:`LATE_HELP` their summary, outputs and example; their
    own description follows the summary as its details."""
    for name, spec in LATE_HELP.items():
        parser = subparsers.choices.get(name)
        if parser is None or parser.epilog:
            continue
        spec = dict(spec)
        texts = command_help(spec.pop("summary"), details=parser.description or "", **spec)
        parser.description, parser.epilog = texts["description"], texts["epilog"]
