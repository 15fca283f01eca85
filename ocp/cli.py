"""The ``tmeasy braking`` command: minimum-distance braking to stand-still.

Registered through the entry point ``braking = "ocp.cli:register"`` of the
group ``tmeasy.commands`` (see ``tmeasy_sym/cli/main.py``).
"""

from __future__ import annotations

import argparse
from dataclasses import fields, replace
from typing import Any

from tmeasy_sym.params.overrides import apply_overrides, parse_sets
from tmeasy_sym.params.sets import paper_quarter_car
from tmeasy_sym.params.tires import load_tire

from .baselines import locked_wheel, lower_bound_distance, slip_controller
from .options import SolverOptions, TranscriptionOptions
from .problem import BrakingProblem
from .solve import solve_braking

#: Problem values ``--set`` may change besides tire and car values.
PROBLEM_NAMES = tuple(f.name for f in fields(BrakingProblem))


def register(subparsers, common: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the ``braking`` sub-command (``parents=[common]``: --tire, --set, --json)."""
    p = subparsers.add_parser(
        "braking",
        parents=[common],
        help="minimum-distance braking to stand-still (optimal control, IPOPT)",
        description=__doc__.splitlines()[0],
    )
    p.add_argument("--v0", type=float, required=True, help="initial speed [m/s]")
    p.add_argument(
        "--slope-deg", type=float, default=0.0, help="slope [deg], positive uphill (default 0)"
    )
    p.add_argument("--nodes", type=int, default=60, help="mesh intervals N (default 60)")
    p.add_argument("--tbmax", type=float, default=2000.0, help="brake capacity [N m]")
    p.add_argument("--rate", type=float, default=None, help="limit of |dTB/dt| [N m/s]")
    p.add_argument("--plot", metavar="FILE.png", default=None, help="plot the trajectories")
    p.set_defaults(func=run)
    return p


def build_case(args) -> tuple[BrakingProblem, Any, Any]:
    """Problem, tire and car from the arguments (``--set`` applied last)."""
    problem = BrakingProblem(
        v0=args.v0, slope_deg=args.slope_deg, TBmax=args.tbmax, rate=args.rate
    )
    tire, car, changes = apply_overrides(
        parse_sets(args.set),
        tire=load_tire(args.tire),
        car=paper_quarter_car(),
        scenario_names=PROBLEM_NAMES,
    )
    return replace(problem, **changes), tire, car


def run(args) -> dict[str, Any]:
    """Solve, simulate the baselines, print a summary; returns the JSON dict."""
    problem, tire, car = build_case(args)
    result = solve_braking(
        problem,
        tire=tire,
        car=car,
        transcription=TranscriptionOptions(nodes=args.nodes),
        solver=SolverOptions(throw=False),
    )
    locked = locked_wheel(problem, tire=tire, car=car)
    slip = slip_controller(problem, tire=tire, car=car)
    summary = {
        **result.summary(),
        "lower_bound_m": lower_bound_distance(problem, tire=tire, car=car),
        "locked_wheel_distance_m": locked.stopping_distance_m,
        "slip_controller_distance_m": slip.stopping_distance_m,
    }
    if args.plot:
        from .plotting import plot_braking

        plot_braking(result, [locked, slip], args.plot)
    if not args.json:
        print(human_summary(summary, problem))
    return summary


def human_summary(summary: dict[str, Any], problem: BrakingProblem) -> str:
    """The summary as a few lines of text."""
    lb = summary["lower_bound_m"]
    d = summary["stopping_distance_m"]
    lines = [
        f"braking from {problem.v0:g} m/s on {problem.slope_deg:g} deg: "
        f"{summary['status']} in {summary['iterations']} iterations, "
        f"{summary['solve_time_s']:.3f} s (N = {summary['nodes']})",
        f"  optimal stopping distance {d:.4f} m in {summary['stopping_time_s']:.4f} s"
        f" ({100 * (d / lb - 1):+.2f} % against the point-mass bound {lb:.4f} m)",
        f"  locked wheel              {summary['locked_wheel_distance_m']:.4f} m",
        f"  slip controller           {summary['slip_controller_distance_m']:.4f} m",
    ]
    return "\n".join(lines)
