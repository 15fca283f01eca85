"""The ``tmeasy`` commands of the studies: ``sensitivity``, ``sweep``, ``study``.

Registered through the entry-point group ``tmeasy.commands`` (see
:mod:`tmeasy_sym.cli.main`).  ``--set NAME=VALUE`` sets tire and car values, the
hill options of ``tmeasy hill`` (``alpha_deg``, ``TD``, ``TBmax``, ...) and
the braking options ``v0`` [m/s], ``slope_deg`` [deg], ``braking_TBmax``
[N m] and ``rate`` [N m/s] (default: from 20 m/s on a flat road).
"""

from __future__ import annotations

import argparse
import math
import sys

from tmeasy_sym.cli.commands import HILL_OPTIONS, setup
from tmeasy_sym.cli.helptext import command_help
from tmeasy_sym.errors import ParameterError, SolverError
from tmeasy_sym.files import atomic_path
from tmeasy_sym.sim.hill import hill_scenario

_DESCRIPTION = (
    "--set NAME=VALUE sets tire and car values, the hill options of 'tmeasy hill' ("
    + ", ".join(HILL_OPTIONS)
    + ") and the braking options v0 [m/s], slope_deg [deg], braking_TBmax [N m] and"
    " rate [N m/s] (default: braking from 20 m/s on a flat road)."
)

#: Braking options of --set and the BrakingProblem fields they set.
BRAKING_OPTIONS = {"v0": "v0", "slope_deg": "slope_deg", "braking_TBmax": "TBmax", "rate": "rate"}
#: Hill outputs the sensitivity command reports, in this order.
HILL_REPORT = (
    "creep_velocity_mm_s",
    "hold_force_N_at_90s",
    "stop_position_m",
    "oscillation_frequency_hz",
    "stop_time_s",
    "creep_distance_mm",
    "linearized_frequency_hz",
    "decay_rate_1_s",
    "damping_ratio",
)


def _names(text: str) -> tuple[str, ...]:
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    if not names:
        raise ParameterError("--wrt", text, "must name at least one parameter")
    return names


#: Most values of one sweep.
MAX_VALUES = 1000


def _floats(text: str) -> list[float]:
    items = [v.strip() for v in text.split(",")]
    if "" in items:
        where = items.index("") + 1
        raise ParameterError("--values", text, f"item {where} is empty: V1,V2,... without gaps")
    try:
        values = [float(v) for v in items]
    except ValueError:
        raise ParameterError("--values", text, "must be comma-separated numbers") from None
    if not all(math.isfinite(v) for v in values):
        raise ParameterError("--values", text, "must be finite numbers")
    if len(values) > MAX_VALUES:
        raise ParameterError("--values", f"{len(values)} values", f"at most {MAX_VALUES}")
    return values


def study_setup(args):
    """(tire, car, hill scenario, braking options) from ``--tire`` and ``--set``."""
    tire, car, options = setup(args, (*HILL_OPTIONS, *BRAKING_OPTIONS))
    hill = {k: v for k, v in options.items() if k in HILL_OPTIONS}
    braking = {BRAKING_OPTIONS[k]: v for k, v in options.items() if k in BRAKING_OPTIONS}
    return tire, car, hill_scenario(**hill), braking


def register_sensitivity(sub, common: argparse.ArgumentParser) -> None:
    """Add ``tmeasy sensitivity``."""
    p = sub.add_parser(
        "sensitivity",
        parents=[common],
        help="derivatives of the hill outputs and the optimal stopping distance",
        **command_help(
            "Compute the exact derivatives (IDAS forward sensitivities, the OCP's"
            " post-optimal sensitivity) of the hill outputs and of the optimal stopping"
            " distance with respect to the --wrt parameters.",
            details=_DESCRIPTION,
            outputs_title="outputs (--json: hill and braking, each {output: {value, unit,"
            " d_dNAME, elasticity_NAME}})",
            outputs=(*HILL_REPORT, "stopping_distance_m (braking)"),
            parameters_title="parameters (--wrt NAMES and --set NAME=VALUE)",
            parameters=(
                "every tire and car value of the model (vN, cx, dFx0, FxM, m, ...)",
                *HILL_OPTIONS,
                *BRAKING_OPTIONS,
            ),
            examples=(
                "tmeasy sensitivity --wrt vN,cx,m",
                "tmeasy sensitivity --wrt vN --no-braking --json",
            ),
        ),
    )
    p.add_argument("--wrt", default="vN,cx", metavar="NAMES", help="parameters, comma-separated")
    p.add_argument("--no-braking", action="store_true", help="skip the braking OCP")
    p.set_defaults(func=run_sensitivity)


def register_sweep(sub, common: argparse.ArgumentParser) -> None:
    """Add ``tmeasy sweep``."""
    p = sub.add_parser(
        "sweep",
        parents=[common],
        help="sweep one tire or car value",
        **command_help(
            "Sweep one tire or car value over --values and compute the hill outputs, their"
            " derivatives and closed-form predictions, and the optimal stopping distance at"
            " each.",
            details=_DESCRIPTION,
            outputs_title="outputs (--json: parameter, values, columns, units; the columns)",
            outputs=(
                *HILL_REPORT[:6],
                "d_OUTPUT_dNAME of each",
                *HILL_REPORT[6:],
                "predicted_creep_velocity_mm_s",
                "standstill_time_constant_s",
                "predicted_frequency_hz",
                "predicted_decay_rate_1_s",
                "sticking_frequency_hz",
                "stopping_distance_m",
                "d_stopping_distance_m_dNAME",
            ),
            parameters_title="parameters (--param NAME and --set NAME=VALUE)",
            parameters=(
                "every tire and car value of the model (vN, cx, dFx0, FxM, m, ...)",
                *HILL_OPTIONS,
                *BRAKING_OPTIONS,
            ),
            examples=(
                "tmeasy sweep --param vN --values 0.02,0.05,0.1 --plot sweep.png",
                "tmeasy sweep --param cx --values 1e5,2e5 --no-braking --csv sweep.csv",
            ),
        ),
    )
    p.add_argument("--param", required=True, metavar="NAME", help="tire or car value to sweep")
    p.add_argument("--values", required=True, metavar="V1,V2,...", help="its values")
    p.add_argument("--csv", metavar="FILE", help="write the sweep's columns")
    p.add_argument("--plot", metavar="FILE.png", help="write the sweep's figure (PNG)")
    p.add_argument("--no-braking", action="store_true", help="skip the braking OCP")
    p.set_defaults(func=run_sweep)


def register_study(sub, common: argparse.ArgumentParser) -> None:
    """Add ``tmeasy study``."""
    p = sub.add_parser(
        "study",
        parents=[common],
        help="the vN and cx study: figures and report",
        **command_help(
            "Run the vN and cx study (sweeps, sensitivities, the creep limit and the optimal"
            " stopping distance) and write its figures, tables and a Markdown report to --out.",
            details=_DESCRIPTION,
            outputs=("report", "files", "the numbers of the report (its answers)"),
            parameters=(
                "every tire and car value of the model (vN, cx, dFx0, FxM, m, ...)",
                *HILL_OPTIONS,
                *BRAKING_OPTIONS,
            ),
            examples=("tmeasy study --out study", "tmeasy study --out study --quick --json"),
        ),
    )
    p.add_argument(
        "--out", required=True, metavar="DIR", help="folder of the report (filled atomically)"
    )
    p.add_argument("--quick", action="store_true", help="fewer sweep points")
    p.set_defaults(func=run_study)


def run_sensitivity(args) -> dict:
    """Hill and braking outputs with d/dp; ``{"hill": {...}, "braking": {...}}``."""
    tire, car, scenario, braking_options = study_setup(args)
    names = _names(args.wrt)
    from .hill_sensitivity import hill_sensitivities

    hill = hill_sensitivities(tire=tire, car=car, scenario=scenario, parameters=names)
    summary = {"hill": {k: hill.outputs[k].as_dict() for k in HILL_REPORT}, "braking": {}}
    if not args.no_braking:
        summary["braking"] = _braking(tire, car, names, braking_options)
    if not args.json:
        _print_sensitivities(summary, names)
    return summary


def _braking(tire, car, names, options) -> dict:
    try:
        from .braking import braking_problem, braking_sensitivities

        result = braking_sensitivities(
            tire=tire, car=car, problem=braking_problem(**options), parameters=names
        )
    except (ImportError, SolverError) as err:  # the OCP is optional for the hill part
        print(f"tmeasy sensitivity: braking skipped: {err}", file=sys.stderr)
        return {"error": str(err)}
    return {k: v.as_dict() for k, v in result.outputs.items()}


def _print_sensitivities(summary: dict, names) -> None:
    head = "".join(f"{'d/d' + n:>14s}" for n in names)
    for part, outputs in summary.items():
        if not outputs:
            continue
        print(f"{part}:")
        if "error" in outputs:
            print(f"  (not computed: {outputs['error']})")
            continue
        print(f"  {'output':28s} {'value':>14s}{head}")
        for key, out in outputs.items():
            row = "".join(f"{out[f'd_d{n}']:14.6g}" for n in names)
            print(f"  {key:28s} {out['value']:14.6g}{row}")


def run_sweep(args) -> dict:
    """Sweep ``--param`` over ``--values``; returns the sweep's columns."""
    tire, car, scenario, braking_options = study_setup(args)
    values = _floats(args.values)
    from .sweep import sweep

    braking = None
    if not args.no_braking:
        from .report import braking_hook

        braking, reason = braking_hook(braking_options)
        if braking is None:
            print(f"tmeasy sweep: braking skipped: {reason}", file=sys.stderr)
    result = sweep(
        args.param,
        values,
        tire=tire,
        car=car,
        scenario=scenario,
        braking=braking,
        progress=not (args.json or args.quiet),
    )
    if args.csv:
        with atomic_path(args.csv) as path:
            result.write_csv(path)
    if args.plot:
        from .plots import plot_sweep

        with atomic_path(args.plot) as path:
            plot_sweep(result, path)
    if not args.json:
        _print_sweep(result)
    return result.as_dict()


def _print_sweep(result) -> None:
    wanted = ("creep_velocity_mm_s", "oscillation_frequency_hz", "damping_ratio")
    keys = [k for k in (*wanted, "stop_position_m", "stopping_distance_m") if k in result.columns]
    print(f"{result.parameter:>12s}" + "".join(f"{k:>26s}" for k in keys))
    for i, value in enumerate(result.values):
        print(f"{value:12.5g}" + "".join(f"{result.columns[k][i]:26.6g}" for k in keys))


def run_study(args) -> dict:
    """Write the study's figures, tables and Markdown report to ``--out``."""
    tire, car, scenario, braking_options = study_setup(args)
    from .report import write_study

    summary = write_study(
        args.out,
        tire=tire,
        car=car,
        scenario=scenario,
        braking_options=braking_options,
        quick=args.quick,
        progress=not (args.json or args.quiet),
    )
    if not args.json:
        print(f"wrote {summary['report']}")
    return summary
