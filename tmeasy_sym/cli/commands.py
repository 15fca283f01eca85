"""``tmeasy hill``: the paper's Fig. 5 maneuver.

The setup the commands share is :mod:`tmeasy_sym.cli.options`; its names are
kept here by their former home.
"""

from __future__ import annotations

import argparse

from ..errors import ParameterError
from ..sim.hill import check_holdable, hill_scenario, hill_summary, hold_linearization
from ..sim.plotting import plot_hill
from ..sim.scenario import METHODS, IntegratorOptions
from ..sim.simulation import simulate
from .forces import characteristic_curves
from .helptext import command_help
from .options import HILL_OPTIONS, add_convention_option, apply_convention, setup
from .paths import saved_figure
from .road import run_vertical_hill

#: The keys of ``tmeasy hill --json`` (besides version and wall_time_s).
HILL_OUTPUTS = (
    "stop_time_s",
    "stop_position_m",
    "oscillation_frequency_hz",
    "hold_force_N_at_10s",
    "hold_force_N_at_90s",
    "position_m_at_10s",
    "position_m_at_90s",
    "creep_velocity_mm_s",
    "creep_window_s",
    "velocity_m_s_at_100s",
    "downhill_force_N",
    "linearized_frequency_hz",
    "sticking_frequency_hz",
    "method",
    "integration_wall_time_s",
    "build_wall_time_s",
)

SET_HELP = (
    "Values --set may change: every field of TireParameters and QuarterCarParameters"
    " (vN, cx, m, ...) and the options of the hill maneuver: " + ", ".join(HILL_OPTIONS) + "."
)


def register(sub, common: argparse.ArgumentParser) -> None:
    """Add ``hill`` to the sub-parsers."""
    hill = sub.add_parser(
        "hill",
        parents=[common],
        help="the paper's Fig. 5 maneuver (drive, brake, hold on a slope)",
        **command_help(
            "Simulate the quarter car driving up the paper's 15 deg slope, braking to"
            " stand-still and holding (Rill & Hirschberg 2009, Fig. 5), and print the stop,"
            " hold, creep and oscillation figures.",
            details=SET_HELP,
            outputs=HILL_OUTPUTS,
            parameters=("every TireParameters and QuarterCarParameters field", *HILL_OPTIONS),
            examples=(
                "tmeasy hill --plot hill.png",
                "tmeasy hill --set vN=0.02 --set alpha_deg=10 --json",
            ),
        ),
    )
    hill.add_argument("--plot", metavar="FILE.png", help="write the Fig. 5 figure (PNG)")
    hill.add_argument("--csv", metavar="FILE.csv", help="write t and every output as columns")
    hill.add_argument("--vertical", action="store_true", help="quarter car with vertical dynamics")
    hill.add_argument(
        "--road",
        metavar="SPEC",
        help="road of the vertical car (implies it), laid on the hill's slope alpha_deg:"
        " --road bump:0.02,1@25 is slope:15+bump:0.02,1@25; a SPEC with slope:DEG or flat"
        " gives the slope itself (--set alpha_deg must agree)",
    )
    hill.add_argument(
        "--method",
        choices=METHODS,
        default="auto",
        help="integrator: auto (default: rodas where a C compiler builds it, else idas),"
        " rodas (compiled variable-step RODAS4, about 10x faster than idas) or idas"
        " (SUNDIALS IDAS, the reference); the vertical car integrates with IDAS"
        " (its auto); the JSON's method says which ran",
    )
    add_convention_option(hill)
    hill.set_defaults(func=run_hill)


def run_hill(args) -> dict:
    """Simulate the hill maneuver; print or return its summary."""
    if args.vertical or args.road:
        if args.method == "rodas":
            raise ParameterError(
                "--method", args.method, "the vertical car integrates with idas (or auto)"
            )

        return run_vertical_hill(args)
    tire, car, options = setup(args, HILL_OPTIONS)
    scenario = hill_scenario(**options)
    check_holdable(tire, car, alpha_deg=scenario.alpha_deg, TBmax=scenario.phases[2].TBmax)
    integrator = IntegratorOptions(method=args.method)
    result = simulate(scenario, tire=tire, car=car, options=integrator)
    summary = hill_summary(result, car, tire=tire)
    lin = hold_linearization(
        tire,
        car,
        alpha_deg=result.scenario.alpha_deg,
        TBmax=result.scenario.phases[2].TBmax,
    )
    summary["linearized_frequency_hz"] = lin.frequency_hz
    summary["sticking_frequency_hz"] = lin.sticking_frequency_hz
    if args.plot:
        with saved_figure(args.plot) as path:
            plot_hill(result, path)
    if args.csv:
        result.write_csv(args.csv)
    if not args.json:
        for key, value in summary.items():  # None and notes where the car does not hold
            print(f"{key:28s} {value:.6g}" if isinstance(value, float) else f"{key:28s} {value}")
    return summary


__all__ = [
    "HILL_OPTIONS",
    "add_convention_option",
    "apply_convention",
    "characteristic_curves",
    "register",
    "run_hill",
    "setup",
]
