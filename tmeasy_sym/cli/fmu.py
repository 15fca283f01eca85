"""``tmeasy fmu --out FILE.fmu [--model quarter-car|tire|vertical-car]``: build an FMU.

A plugin of the ``tmeasy`` command line (entry-point group ``tmeasy.commands``).
The FMU (FMI 2.0, Model Exchange and Co-Simulation) starts from the values of
``--tire`` and ``--set``; every tire and car value stays a tunable parameter.
Building needs FMPy (its FMI 2 headers) and a C compiler.
"""

from __future__ import annotations

import argparse

from ..codegen.fixed_step import SCHEMES, StepOptions
from ..fmu import MODELS, build_fmu, quarter_car_model, tire_model, vertical_car_model
from .helptext import command_help
from .options import setup
from .road import vertical_setup


def register(subparsers, common: argparse.ArgumentParser) -> None:
    """Add the ``fmu`` command to the sub-parsers."""
    parser = subparsers.add_parser(
        "fmu",
        parents=[common],
        help="an FMI 2.0 FMU (model exchange and co-simulation) with directional derivatives",
        **command_help(
            "Build an FMI 2.0 FMU (model exchange and co-simulation, directional derivatives)"
            " of the quarter car, the tire or the vertical car from the generated C.",
            details="It needs the system C compiler and FMPy's FMI 2 headers (pip install"
            " fmpy). Every tire and car value is a tunable parameter starting from --tire and"
            " --set; co-simulation integrates with --scheme at steps of 1 ms or less. The"
            " vertical car runs on a plane of the hill's 15 deg slope.",
            outputs=(
                "fmu",
                "model",
                "model_identifier",
                "scheme",
                "states",
                "inputs",
                "outputs",
                "parameters",
            ),
            parameters=("every field of the tire and of the chosen car",),
            examples=(
                "tmeasy fmu --out quarter_car.fmu",
                "tmeasy fmu --out tire.fmu --model tire --json",
            ),
        ),
    )
    parser.add_argument("--out", required=True, metavar="FILE.fmu", help="the FMU to write")
    parser.add_argument("--model", choices=MODELS, default=MODELS[0])
    parser.add_argument(
        "--scheme",
        choices=tuple(SCHEMES),
        default=StepOptions().scheme,
        help="fixed-step scheme of the co-simulation",
    )
    parser.set_defaults(func=run, out_is_file=True)


def model_of(args):
    """The FmuModel of ``--model`` with the values of ``--tire`` and ``--set``."""
    if args.model == "vertical-car":
        tire, car, _ = vertical_setup(args)
        return vertical_car_model(tire, car)
    tire, car, _ = setup(args)
    return tire_model(tire) if args.model == "tire" else quarter_car_model(tire, car)


def run(args) -> dict:
    """Build the FMU; returns its path and variables."""
    model = model_of(args)
    path = build_fmu(args.out, model, options=StepOptions(scheme=args.scheme))
    summary = {
        "fmu": str(path),
        "model": args.model,
        "model_identifier": model.identifier,
        "scheme": args.scheme,
        "states": [v.name for v in model.states],
        "inputs": [v.name for v in model.inputs],
        "outputs": [v.name for v in model.outputs],
        "parameters": len(model.parameters),
    }
    if not args.json:
        print(
            f"wrote {path} ({model.identifier}: {len(model.states)} states, "
            f"inputs {', '.join(summary['inputs'])}, outputs {', '.join(summary['outputs'])}, "
            f"{len(model.parameters)} tunable parameters)"
        )
    return summary
