"""``tmeasy codegen --out DIR``: write (and optionally build and run) the C code.

A plugin of the ``tmeasy`` command line (entry-point group ``tmeasy.commands``).
``--tire`` and ``--set`` choose the tire, car and hill-maneuver values that
become the defaults of the generated driver.
"""

from __future__ import annotations

import argparse

from ..codegen.fixed_step import SCHEMES, StepOptions
from ..codegen.generate import build, build_commands, generate, optimization_flags
from ..sim.hill import hill_scenario
from ..sim.measure import realtime_figures
from .helptext import command_help
from .options import HILL_OPTIONS, setup

#: Optimization levels offered for the build (the first is the default).
OPT_LEVELS = ("O2", "O3")


def register(subparsers, common: argparse.ArgumentParser) -> None:
    """Add the ``codegen`` command to the sub-parsers."""
    parser = subparsers.add_parser(
        "codegen",
        parents=[common],
        help="C code of the tire, the quarter car and a fixed-step integrator",
        **command_help(
            "Write (and optionally build and run) the C code of the tire, the quarter car"
            " and a fixed-step integrator of the hill maneuver.",
            details="--tire and --set choose the values that become the defaults of the"
            " generated driver (tire, car and hill-maneuver values). With --run the JSON also"
            " holds the timing figures (ns_per_step, rhs_jacobian_ns, real_time_factor,"
            " idas_real_time_factor, max_position_error_m, ...).",
            outputs=(
                "directory",
                "files",
                "scheme",
                "newton_iterations",
                "step_s",
                "steps",
                "build_commands",
                "built (with --build or --run)",
            ),
            parameters=("every TireParameters and QuarterCarParameters field", *HILL_OPTIONS),
            examples=(
                "tmeasy codegen --out generated",
                "tmeasy codegen --out generated --run --json",
            ),
        ),
    )
    parser.add_argument(
        "--out",
        required=True,
        metavar="DIR",
        help="folder to write into (created; filled atomically, other files kept)",
    )
    default = StepOptions()
    parser.add_argument(
        "--scheme", choices=tuple(SCHEMES), default=default.scheme, help="integration scheme"
    )
    parser.add_argument(
        "--newton", type=int, default=default.newton_iterations, help="Newton iterations per step"
    )
    parser.add_argument("--step", type=float, default=default.step, help="step size [s]")
    parser.add_argument("--build", action="store_true", help="compile with the C compiler")
    parser.add_argument(
        "--run",
        action="store_true",
        help="build, run the benchmark and the driver, and IDAS on the same maneuver",
    )
    parser.add_argument(
        "--opt", choices=OPT_LEVELS, default=OPT_LEVELS[0],
        help="optimization level (cc -O2, -O3; with -fno-math-errno)",
    )  # fmt: skip
    parser.set_defaults(func=run)


def run(args) -> dict:
    """Write the sources; returns what was written (and built, and run).

    With ``--run`` the summary holds the figures of
    :func:`~tmeasy_sym.sim.measure.realtime_figures` at the top level
    (``ns_per_step``, ``rhs_jacobian_ns``, ``real_time_factor``,
    ``idas_real_time_factor``, ``max_position_error_m``, ``steps``, ``scheme``
    and more).
    """
    tire, car, hill_options = setup(args, HILL_OPTIONS)
    options = StepOptions(scheme=args.scheme, newton_iterations=args.newton, step=args.step)
    scenario = hill_scenario(**hill_options)
    code = generate(args.out, tire=tire, car=car, scenario=scenario, options=options)
    flags = optimization_flags(args.opt)
    summary = {
        "directory": str(code.directory),
        "files": {role: str(path) for role, path in code.files.items()},
        "scheme": options.scheme,
        "newton_iterations": options.newton_iterations if options.iterates else None,
        "step_s": options.step,
        "steps": code.steps,
        "build_commands": {role: " ".join(c) for role, c in build_commands(flags=flags).items()},
    }
    if args.build or args.run:
        built = build(code, flags=flags)
        summary["built"] = {role: str(path) for role, path in built.items()}
    if args.run:
        summary.update(realtime_figures(code, built, tire=tire, car=car, scenario=scenario))
    if not args.json:
        for kind in ("files", "built"):
            for role, path in summary.get(kind, {}).items():
                print(f"{kind} {role:8s} {path}")
        for key, value in summary.items():
            if isinstance(value, float):
                print(f"{key:22s} {value:.6g}")
    return summary
