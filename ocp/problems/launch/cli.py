"""The ``tmeasy launch`` command: the standing start as an optimal control problem.

Registered through the entry point ``launch = "ocp.problems.launch.cli:register"``
of the group ``tmeasy.commands``.  Exit status as every command's: 0
success, 2 bad input or an impossible case (one line on stderr), 3 the
solver failed or the time budget ran out (with ``--json`` the summary,
``success`` false, is printed first).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import fields
from typing import Any

from tmeasy_sym.cli.helptext import command_help
from tmeasy_sym.cli.main import print_json
from tmeasy_sym.errors import ParameterError, SolverError
from tmeasy_sym.params.overrides import apply_overrides, parse_sets
from tmeasy_sym.params.sets import paper_quarter_car
from tmeasy_sym.params.tires import load_tire

from ...core.limits import check_time_budget
from .problem import LaunchProblem
from .solve import solve_launch
from .tire_bound import tire_dynamics_bound

#: Wall time [s] of the search unless ``--time-budget`` says otherwise.
DEFAULT_TIME_BUDGET = 30.0
#: Problem values ``--set`` may change besides tire and car values.
PROBLEM_NAMES = tuple(f.name for f in fields(LaunchProblem))
#: The keys of ``--json`` (besides version and wall_time_s).
OUTPUTS = (
    *("success", "status", "message", "distance_m or time_s", "bound_m or bound_s"),
    *("iterations", "solve_time_s", "nodes", "limit", "answer", "best_so_far", "baselines"),
    *("attempts", "replay_distance_m", "replay_error", "replay_tracking"),
    "tire_bound_m or tire_bound_s (with --tire-bound)",
)


def register(subparsers, common: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the ``launch`` sub-command (with the common --tire, --set, --json, --quiet)."""
    p = subparsers.add_parser(
        "launch",
        parents=[common],
        help="standing start: maximum distance in a time, or minimum time to a distance",
        **command_help(
            "Solve the standing start of the quarter car from rest as an optimal control"
            " problem (IPOPT on ocp.core's Radau collocation), |TD| <= --tdmax, against the"
            " point-mass bound, replayed with IDAS to check the mesh.",
            details="Exactly one of --time (maximize the distance in T s) and --distance"
            " (minimize the time to D m). The bound: the point mass at the smaller of the"
            " grip's mu/mu0*FxM(Fz)/m - g*sin(alpha) and the torque's"
            " (TDmax/r - m*g*sin(alpha))/(m + Theta/r^2).",
            outputs=OUTPUTS,
            parameters=("every TireParameters and QuarterCarParameters field", *PROBLEM_NAMES),
            examples=(
                "tmeasy launch --time 2 --tdmax 1500",
                "tmeasy launch --distance 20 --tire hmmwv --slope-deg 10 --json",
                "tmeasy launch --time 2 --rate 20000 --plot launch.png",
            ),
        ),
    )
    goal = p.add_mutually_exclusive_group(required=True)
    goal.add_argument("--time", type=float, help="maximize the distance in this time [s]")
    goal.add_argument("--distance", type=float, help="minimize the time to this distance [m]")
    p.add_argument("--tdmax", type=float, default=1500.0, help="largest |TD| [N m]")
    p.add_argument("--rate", type=float, default=None, help="limit of |dTD/dt| [N m/s]")
    p.add_argument(
        "--slope-deg", type=float, default=0.0, help="slope [deg], positive uphill (default 0)"
    )
    p.add_argument(
        "--nodes",
        type=int,
        default=None,
        help="mesh intervals N (default 20 per second of the launch, 40 to 400)",
    )
    p.add_argument(
        "--time-budget",
        type=float,
        default=None,
        metavar="S",
        help=f"wall time [s] of the search, > 0 and finite (default {DEFAULT_TIME_BUDGET:g});"
        " past it the best adequate answer so far, status Time_Budget, exit 3",
    )
    p.add_argument(
        "--tire-bound",
        action="store_true",
        help="also the bound with the tire's force build-up (the wheel speed free, by dynamic"
        " programming, a few seconds): tire_bound_m or tire_bound_s",
    )
    p.add_argument("--plot", metavar="FILE.png", default=None, help="plot the trajectories")
    p.set_defaults(func=run)
    return p


def build_case(args) -> tuple[LaunchProblem, Any, Any]:
    """Problem, tire and car from the arguments (``--set`` applied last)."""
    for flag, value in (
        ("--time", args.time),
        ("--distance", args.distance),
        ("--tdmax", args.tdmax),
        ("--rate", args.rate),
        ("--slope-deg", args.slope_deg),
    ):
        if value is not None and not math.isfinite(value):
            raise ParameterError(flag, value, "must be finite")
    if args.nodes is not None and not 2 <= args.nodes <= 5000:
        raise ParameterError("--nodes", args.nodes, "must be an integer from 2 to 5000")
    tire, car, changes = apply_overrides(
        parse_sets(args.set),
        tire=load_tire(args.tire),
        car=paper_quarter_car(),
        scenario_names=PROBLEM_NAMES,
    )
    values = {
        "time": args.time,
        "distance": args.distance,
        "TDmax": args.tdmax,
        "rate": args.rate,
        "slope_deg": args.slope_deg,
        **changes,
    }
    return LaunchProblem(**values), tire, car


def run(args) -> dict[str, Any]:
    """Solve, print a summary (or return the JSON dict).

    Raises
    ------
    ParameterError
        Bad input or a car that cannot start up the slope (exit 2).
    SolverError
        No adequate answer within the budget (exit 3).
    """
    value = getattr(args, "time_budget", None)
    budget = check_time_budget(DEFAULT_TIME_BUDGET if value is None else value, "--time-budget")
    problem, tire, car = build_case(args)
    result = solve_launch(problem, tire=tire, car=car, nodes=args.nodes, time_budget=budget)
    summary = result.summary()
    if getattr(args, "tire_bound", False):
        tb = tire_dynamics_bound(problem, tire, car)
        if problem.maximize_distance:
            summary["tire_bound_m"] = tb.distance_m
        else:
            summary["tire_bound_s"] = tb.time_s
    if args.plot and result.t.size:
        from .plotting import plot_launch

        plot_launch(result, args.plot)
    if args.json and not result.success:
        print_json(args, summary)
    elif not args.json:
        print(human_summary(summary, problem))
    if not result.success:
        raise SolverError(f"{result.drive.status}: {result.drive.message}")
    return summary


def human_summary(summary: dict[str, Any], problem: LaunchProblem) -> str:
    """A few lines of text."""
    iterations = summary["iterations"]
    effort = "no solve" if iterations is None else f"{iterations} iterations"
    head = (
        f"launch on {problem.slope_deg:g} deg, |TD| <= {problem.TDmax:g} N m: "
        f"{summary['status']} after {effort}, "
        f"{summary['solve_time_s'] or 0:.3f} s (N = {summary['nodes']})"
    )
    word = "" if summary["success"] else "NOT SOLVED, last iterate's "
    if summary.get("best_so_far"):
        word = "NOT SOLVED (time budget), best adequate answer so far: "
    if problem.maximize_distance:
        value, bound, unit = summary["distance_m"], summary["bound_m"], "m"
        what = f"distance in {problem.time:g} s"
    else:
        value, bound, unit = summary["time_s"], summary["bound_s"], "s"
        what = f"time to {problem.distance:g} m"
    if value is None:
        return f"{head}\n  no answer: {summary['message']}"
    lines = [
        head,
        f"  {word}{what}: {value:.4f} {unit} ({value / bound:.4f} of the point-mass bound"
        f" {bound:.4f} {unit}, {summary['limit']}-limited)",
        f"  replayed with IDAS: x(T) = {summary['replay_distance_m']:.4f} m"
        f" (relative error {summary['replay_error'] or 0:.1e})",
    ]
    tracking = summary.get("replay_tracking")
    if tracking:
        lines.append(
            f"  (the replay follows the plan's wheel speed, gain {tracking['gain']:g} N m s/rad:"
            f" TD moved by at most {tracking['max_correction']:.2g} N m)"
        )
    tire_bound = summary.get("tire_bound_m", summary.get("tire_bound_s"))
    if tire_bound is not None:
        lines.append(
            f"  the bound with the tire's build-up: {tire_bound:.4f} {unit}"
            f" ({value / tire_bound:.4f} of it)"
        )
    for name, v in summary["baselines"].items():
        lines.append(f"  {name:<18}{'not reached' if v is None else f'{v:.4f} {unit}'}")
    if summary["answer"] != "nlp":
        lines.append(f"  the answer is the {summary['answer']} run: {summary['message']}")
    return "\n".join(lines)
