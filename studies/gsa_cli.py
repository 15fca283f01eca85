"""The ``tmeasy gsa`` command: a global sensitivity study (:mod:`studies.gsa`).

Registered through the entry point ``gsa = "studies.gsa_cli:register"`` of
the group ``tmeasy.commands``.  ``--tire`` and ``--set`` choose the set the
default ranges (+-20 %) are centred on; ``--set`` also takes the hill options
(``alpha_deg``, ``TBmax``, ...) and the braking options (``v0``,
``slope_deg``, ``braking_TBmax``, ``rate``).  Exit status 2 for a user error
(unknown names, bad ranges, an unwritable ``--out``), 3 when every sample
failed.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from tmeasy_sym.cli.commands import setup
from tmeasy_sym.cli.helptext import command_help
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.extras import require_extra
from tmeasy_sym.params.sets import paper_tire

from .gsa.inputs import BRAKING_INPUTS, HILL_INPUTS, default_names
from .gsa.methods import NEEDS
from .gsa.outputs import UNITS
from .gsa.study import check_plugin
from .options import METHODS


def register(sub, common: argparse.ArgumentParser) -> None:
    """Add ``tmeasy gsa``."""
    p = sub.add_parser(
        "gsa",
        parents=[common],
        help="global sensitivity (Morris, Sobol, DGSM) of the hill and braking outputs",
        **command_help(
            "Compute the global sensitivity indices (Morris, Sobol or DGSM) of the hill and"
            " braking outputs over ranges of the tire, car and maneuver values, writing one"
            " row per sample and a Markdown report with bar charts to --out.",
            details="The default range of an input is +-20 % around the chosen set (--tire,"
            " --set), with the sides that the tire's rules (FS <= FM, sM < sS, dF0*sM >= 2*FM)"
            " bind shrunk so that every sample is a valid tire; --ranges FILE.toml gives"
            " bounds or distributions per name. --set also takes the hill options and the"
            " braking options v0, slope_deg, braking_TBmax, rate. Samples run in this process,"
            " or on Dask with --workers or --scheduler. --json prints {output: {input:"
            " {index: value}}} with the indices mu_star, sigma, mu_star_conf, mu (Morris);"
            " S1, S1_conf, ST, ST_conf (Sobol); dgsm, dgsm_conf, vi, vi_std (DGSM). Needs the"
            ' extra gsa (pip install "tmeasy-sym[gsa]").',
            outputs_title="outputs (--outputs NAMES)",
            outputs=(*UNITS, "a plug-in's outputs (--plugin)"),
            parameters_title="parameters (--params NAMES; default: the model values but g"
            " and those that are 0)",
            parameters=(*default_names(paper_tire()), *HILL_INPUTS, *BRAKING_INPUTS),
            examples=(
                "tmeasy gsa --method morris --outputs stopping_distance_m --out runs/morris",
                "tmeasy gsa --method sobol --outputs creep_velocity_mm_s --params vN,cx,m"
                " --out runs/sobol",
                "tmeasy gsa --method dgsm --outputs stop_position_m --params vN,cx --out runs/d",
            ),
        ),
    )
    p.add_argument(
        "--method",
        required=True,
        choices=("morris", "sobol", "dgsm"),
        help="Morris elementary effects, Sobol indices (Saltelli) or DGSM's bound",
    )
    p.add_argument(
        "--outputs", required=True, metavar="NAMES", help="comma-separated outputs (see below)"
    )
    p.add_argument(
        "--params", metavar="NAMES", help="inputs (default: every model value but g; see below)"
    )
    p.add_argument("--ranges", metavar="FILE.toml", help="[inputs.NAME] bounds or distributions")
    size = p.add_mutually_exclusive_group()
    size.add_argument("--trajectories", type=int, metavar="N", help="Morris trajectories")
    size.add_argument("--samples", type=int, metavar="N", help="Sobol/DGSM base samples")
    p.add_argument("--seed", type=int, default=0, help="seed of the design (default 0)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, metavar="K", help="start a LocalCluster of K")
    where.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler")
    p.add_argument("--out", required=True, metavar="DIR", help="study directory")
    p.add_argument("--resume", action="store_true", help="finish the study in --out")
    p.add_argument("--batch-size", type=int, default=8, metavar="B", help="samples per task")
    p.add_argument(
        "--hill-method",
        default="auto",
        metavar="{auto,idas}",
        help="what integrates the hill's samples: the compiled RODAS where it builds"
        " (auto, default) or IDAS; DGSM's sensitivities are IDAS's under either",
    )
    p.add_argument(
        "--plugin", action="append", default=[], metavar="MODULE:NAME", help="output plug-in"
    )
    # --json: the {output: {param: indices}} map, with "version" and "wall_time_s"
    # beside the outputs as in every command's object (no output may take those names)
    p.set_defaults(func=run_gsa)


#: Keys of the --json object besides the outputs (tmeasy_sym.cli.main._print_json).
JSON_KEYS = ("version", "wall_time_s")


def _names(option: str, text: str | None) -> tuple[str, ...] | None:
    if text is None:
        return None
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    if not names:
        raise ParameterError(option, text, "must name at least one")
    return names


def load_plugin(spec: str):
    """The plug-in object named ``module:attribute`` (a class is instantiated)."""
    module, _, attr = spec.partition(":")
    try:
        obj = getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError, ValueError) as err:
        raise ParameterError("--plugin", spec, f"cannot be loaded: {err}") from None
    plugin = obj() if isinstance(obj, type) else obj
    check_plugin(plugin, "--plugin", spec)
    return plugin


def _size(args) -> int | None:
    if args.method == "morris" and args.samples is not None:
        raise ParameterError("--samples", args.samples, "Morris takes --trajectories")
    if args.method != "morris" and args.trajectories is not None:
        raise ParameterError("--trajectories", args.trajectories, f"{args.method} takes --samples")
    return args.trajectories if args.method == "morris" else args.samples


def require_gsa_extra(args) -> None:
    """Refuse to start without the extra ``gsa``: SALib and SciPy, and Dask
    distributed for ``--workers`` / ``--scheduler`` (one line, exit status 2)."""
    modules = ["scipy", "SALib"]  # SALib needs SciPy: name the first one missing
    if args.workers is not None or args.scheduler is not None:
        modules.append("distributed")
    for module in modules:
        require_extra(module, "gsa", NEEDS)


def build_study(args):
    """The checked study of the command's arguments."""
    from .gsa import make_study, read_ranges

    require_gsa_extra(args)
    outputs = _names("--outputs", args.outputs)
    for name in sorted(set(outputs) & set(JSON_KEYS)):
        raise ParameterError("--outputs", name, f"is a key of the --json object {JSON_KEYS}")
    tire, car, options = setup(args, (*HILL_INPUTS, *BRAKING_INPUTS))
    hill = {k: v for k, v in options.items() if k in HILL_INPUTS}
    braking = {BRAKING_INPUTS[k]: v for k, v in options.items() if k in BRAKING_INPUTS}
    if args.workers is not None and args.workers < 1:
        raise ParameterError("--workers", args.workers, "must be >= 1")
    if args.hill_method not in METHODS:
        raise ParameterError("--hill-method", args.hill_method, f"must be one of {METHODS}")
    return make_study(
        method=args.method,
        outputs=outputs,
        tire=tire,
        car=car,
        params=_names("--params", args.params),
        ranges=read_ranges(args.ranges) if args.ranges else None,
        n=_size(args),
        seed=args.seed,
        hill=hill,
        braking=braking,
        plugins=[load_plugin(s) for s in args.plugin],
        batch_size=args.batch_size,
        hill_method=args.hill_method,
    )


def run_gsa(args) -> dict:
    """Run the study; ``{output: {input: {index: value}}}``."""
    from .gsa import run_study, write_report

    study = build_study(args)
    try:
        result = run_study(
            study,
            args.out,
            workers=args.workers,
            scheduler=args.scheduler,
            resume=args.resume,
            progress=not (args.json or args.quiet),
        )
    except OSError as err:  # e.g. no scheduler at --scheduler
        where = ("--scheduler", args.scheduler) if args.scheduler else ("--out", args.out)
        raise ParameterError(*where, f"failed: {err}") from None
    for output, analysis in result.analyses.items():
        if analysis.failed or analysis.note:
            counts = result.status_counts[output]
            print(f"tmeasy gsa: {output}: {counts}; {analysis.note}", file=sys.stderr)
    if result.all_failed:
        print(f"tmeasy gsa: all {result.samples} samples failed", file=sys.stderr)
        raise SystemExit(3)
    report = write_report(study, result, args.out)
    if not args.json:
        _print(study, result)
        print(f"wrote {report}")
    return result.to_dict()


def _print(study, result) -> None:
    from .gsa.methods import RANK_KEY, ranking

    key = RANK_KEY[study.method]
    conf = {"mu_star": "mu_star_conf", "ST": "ST_conf", "dgsm": "dgsm_conf"}[key]
    for output, analysis in result.analyses.items():
        print(f"{output} (ranked by {key}):")
        for name in ranking(study.method, analysis.indices):
            idx = analysis.indices[name]
            if idx[key] is None:
                print(f"  {name:12s} -")
                continue
            print(f"  {name:12s} {idx[key]:12.4g} +- {idx[conf]:.2g}")
