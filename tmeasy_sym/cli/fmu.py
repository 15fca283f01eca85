"""``tmeasy fmu --out FILE.fmu [--model quarter-car|tire|vertical-car|...]``: build an FMU.

A plugin of the ``tmeasy`` command line (entry-point group ``tmeasy.commands``).
The FMU (FMI 2.0, Model Exchange and Co-Simulation) starts from the values of
``--tire`` and ``--set``; every tire and car value stays a tunable parameter.
Building needs FMPy (its FMI 2 headers) and a C compiler.

The models of other packages join ``--model`` through the entry-point group
``tmeasy.fmu_models`` (:mod:`tmeasy_sym.fmu.plugins`): ``nmpc-abs``, the
NMPC braking controller of ``ocp.control`` (:mod:`ocp.control.fmu`), a
co-simulation FMU with its own options (``--nodes``, ``--sample-ms``,
``--horizon-s``, ``--v0``, ``--tbmax``, ``--slope-deg``), refused with
another model.
"""

from __future__ import annotations

import argparse

from ..codegen.fixed_step import SCHEMES, StepOptions
from ..errors import ParameterError
from ..fmu import MODELS, build_fmu, quarter_car_model, tire_model, vertical_car_model
from ..fmu.plugins import fmu_plugins
from .helptext import command_help
from .options import setup
from .road import vertical_setup


def register(subparsers, common: argparse.ArgumentParser) -> None:
    """Add the ``fmu`` command to the sub-parsers (with the models of the FMU plugins)."""
    plugins = fmu_plugins()
    plugin_text = "".join(f" --model {name}: {p.help}" for name, p in plugins.items())
    plugin_keys = [k for p in plugins.values() for k in p.json_keys]
    parser = subparsers.add_parser(
        "fmu",
        parents=[common],
        help="an FMI 2.0 FMU (model exchange and co-simulation) with directional derivatives",
        **command_help(
            "Build an FMI 2.0 FMU (model exchange and co-simulation, directional derivatives)"
            " of the quarter car, the tire or the vertical car from the generated C"
            + (", or of a model of another package: " + ", ".join(plugins) if plugins else "")
            + ".",
            details="It needs the system C compiler and FMPy's FMI 2 headers (pip install"
            " fmpy). Every tire and car value is a tunable parameter starting from --tire and"
            " --set; co-simulation integrates with --scheme at steps of 1 ms or less. The"
            " vertical car runs on a plane of the hill's 15 deg slope." + plugin_text,
            outputs=(
                "fmu",
                "model",
                "model_identifier",
                "scheme",
                "states",
                "inputs",
                "outputs",
                "parameters",
                *dict.fromkeys(plugin_keys),
            ),
            parameters=("every field of the tire and of the chosen car",),
            examples=(
                "tmeasy fmu --out quarter_car.fmu",
                "tmeasy fmu --out tire.fmu --model tire --json",
                *(e for p in plugins.values() for e in p.examples),
            ),
        ),
    )
    parser.add_argument("--out", required=True, metavar="FILE.fmu", help="the FMU to write")
    parser.add_argument(
        "--model",
        choices=(*MODELS, *plugins),
        default=MODELS[0],
        help="the model: the quarter car, the tire, the vertical car"
        + (" or another package's (" + ", ".join(plugins) + ")" if plugins else ""),
    )
    parser.add_argument(
        "--scheme",
        choices=tuple(SCHEMES),
        default=None,
        help=f"fixed-step scheme of the co-simulation (default {StepOptions().scheme};"
        " not for a sampled controller)",
    )
    for plugin in plugins.values():
        plugin.add_arguments(parser)
    parser.set_defaults(func=run, out_is_file=True, fmu_plugins=plugins)


def _refuse_foreign_options(args) -> None:
    """An option of another model than ``--model`` is a user error naming it."""
    for name, plugin in args.fmu_plugins.items():
        if name == args.model:
            continue
        for dest in plugin.options:
            if getattr(args, dest, None) is not None:
                flag = "--" + dest.replace("_", "-")
                raise ParameterError(flag, getattr(args, dest), f"is for --model {name} only")
    if args.model in args.fmu_plugins and args.scheme is not None:
        raise ParameterError("--scheme", args.scheme, f"is not for --model {args.model}")


def model_of(args):
    """The FmuModel of ``--model`` with the values of ``--tire`` and ``--set``."""
    if args.model == "vertical-car":
        tire, car, _ = vertical_setup(args)
        return vertical_car_model(tire, car)
    tire, car, _ = setup(args)
    return tire_model(tire) if args.model == "tire" else quarter_car_model(tire, car)


def run(args) -> dict:
    """Build the FMU; returns its path and variables."""
    _refuse_foreign_options(args)
    if args.model in args.fmu_plugins:
        return args.fmu_plugins[args.model].build(args)
    args.scheme = args.scheme or StepOptions().scheme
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
