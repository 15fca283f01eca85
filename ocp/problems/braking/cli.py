"""The ``tmeasy braking`` command: minimum-distance braking to stand-still.

Registered through the entry point ``braking = "ocp.problems.braking.cli:register"`` of the
group ``tmeasy.commands`` (see ``tmeasy_sym/cli/main.py``).
"""

from __future__ import annotations

import argparse
from dataclasses import fields, replace
from typing import Any

from tmeasy_sym.cli.helptext import command_help
from tmeasy_sym.cli.main import solver_outcome
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.overrides import apply_overrides, parse_sets
from tmeasy_sym.params.sets import paper_quarter_car
from tmeasy_sym.params.tires import load_tire

from ...core.limits import check_time_budget
from ...core.options import SolverOptions, TranscriptionOptions
from .problem import BrakingProblem
from .road import JUMP_WIDTH, mu_jump
from .robust import solve_braking

#: The vehicle of ``--vehicle`` this package stops; the others are the entry points of
#: the group ``tmeasy.braking_vehicles`` (pyproject.toml): modules with ``ONLY`` (their
#: options' dests and defaults, refused with the quarter car when changed),
#: ``TIME_BUDGET`` [s], ``add_arguments(parser)`` and ``run(args, time_budget)``.
QUARTER_CAR = "quarter-car"
VEHICLE_GROUP = "tmeasy.braking_vehicles"
#: Wall time [s] of ``tmeasy braking``'s search unless ``--time-budget`` says otherwise:
#: the search measured at 31 s (an idle machine) to 74 s (a loaded one) on the slowest known
#: case, whose adequate answer came after 3 s (issue 24); one solve takes 0.05 to 2 s.
DEFAULT_TIME_BUDGET = 30.0
#: Problem values ``--set`` may change besides tire and car values (numbers only).
PROBLEM_NAMES = tuple(f.name for f in fields(BrakingProblem) if f.name != "friction")


def vehicles() -> dict[str, Any]:
    """The other vehicles of ``--vehicle``, by name: their modules (loaded)."""
    from tmeasy_sym.extras import installed_entry_points

    return {entry.name: entry.load() for entry in installed_entry_points(VEHICLE_GROUP)}


def register(subparsers, common: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the ``braking`` sub-command (--tire, --set, --json of the common options).

    It gets its own copy of the common options (``common_parser()``) whose
    ``--tire`` defaults to None: the quarter car's tire is then ``paper``, the
    two-track vehicle's its own set (argparse shares a parent's option
    objects among its children, so ``common`` itself is left alone).
    """
    from tmeasy_sym.cli.main import common_parser

    others = vehicles()
    common = common_parser()
    for action in common._actions:
        if action.dest == "tire":
            action.help = "tire set or file (default: paper)"
    p = subparsers.add_parser(
        "braking",
        parents=[common],
        help="minimum-distance braking to stand-still (optimal control, IPOPT)",
        **command_help(
            "Solve the minimum-distance braking to stand-still from --v0 as an optimal"
            " control problem (IPOPT) and compare it with the locked wheel, a slip controller"
            " and the point-mass bound, replayed with IDAS to check the mesh.",
            details="--vehicle two-track stops the two-track vehicle instead (four brake"
            " torques and the steering angle, the lane as a path constraint) against its ABS"
            " run; its JSON holds vehicle, vehicle_set, tire, mu_split, lane_width_m,"
            " curve_radius_m, stopping_distance_m, lower_bound_m, abs_distance_m,"
            " time_budget_s, best_so_far and the solver's success, status and message.",
            outputs=(
                "success",
                "status",
                "message",
                "stopping_distance_m",
                "stopping_time_s",
                "iterations",
                "solve_time_s",
                "nodes",
                "lower_bound_m",
                "limit",
                "locked_wheel_distance_m",
                "slip_controller_distance_m",
                "replay_distance_m",
                "replay_error",
                "replay_defect",
                "start",
                "answer",
                "attempts",
                "time_budget_s",
                "best_so_far",
                "skipped_starts",
                "mu_jump",
            ),
            parameters=("every TireParameters and QuarterCarParameters field", *PROBLEM_NAMES),
            examples=(
                "tmeasy braking --v0 20 --plot braking.png",
                "tmeasy braking --v0 15 --slope-deg -5 --mu-jump 10:1.0,0.4 --json",
                "tmeasy braking --vehicle two-track --v0 20 --mu-split 1,0.5",
            ),
        ),
    )
    p.add_argument("--v0", type=float, required=True, help="initial speed [m/s]")
    p.add_argument(
        "--slope-deg", type=float, default=0.0, help="slope [deg], positive uphill (default 0)"
    )
    p.add_argument(
        "--nodes",
        type=int,
        default=None,
        help="mesh intervals N (default: from the stop time, see"
        " ocp.problems.braking.replay.default_nodes)",
    )
    p.add_argument("--tbmax", type=float, default=2000.0, help="brake capacity [N m]")
    p.add_argument("--rate", type=float, default=None, help="limit of |dTB/dt| [N m/s]")
    p.add_argument(
        "--mu-jump",
        metavar="X:MU1,MU2[,WIDTH]",
        default=None,
        help="road friction MU1 before the distance X [m] and MU2 after it, a smooth step"
        f" WIDTH [m] long (default {JUMP_WIDTH:g} m) centred at X"
        " (ocp.problems.braking.road.mu_jump)",
    )
    p.add_argument(
        "--time-budget",
        type=float,
        default=None,
        metavar="S",
        help="wall time [s] of the search, > 0 and finite (default"
        f" {DEFAULT_TIME_BUDGET:g}"
        + "".join(f", {m.TIME_BUDGET:g} with --vehicle {n}" for n, m in others.items())
        + "); past it the best adequate answer so far (best_so_far), status Time_Budget,"
        " exit 3",
    )
    p.add_argument("--plot", metavar="FILE.png", default=None, help="plot the trajectories")
    add_vehicle_arguments(p, others)
    p.set_defaults(func=run, tire=None)
    return p


def add_vehicle_arguments(p: argparse.ArgumentParser, others: dict[str, Any]) -> None:
    """``--vehicle`` and the options of the other vehicles (:func:`vehicles`)."""
    p.add_argument(
        "--vehicle",
        choices=(QUARTER_CAR, *others),
        default=QUARTER_CAR,
        help="the quarter car (default) or the two-track vehicle (four brake torques and"
        " the steering angle as controls)",
    )
    for module in others.values():
        module.add_arguments(p)


def build_case(args) -> tuple[BrakingProblem, Any, Any]:
    """Problem, tire and car from the arguments (``--set`` applied last)."""
    for vehicle, module in vehicles().items():
        for name, default in module.ONLY.items():
            if getattr(args, name, default) != default:
                flag = "--" + name.replace("_", "-")
                raise ParameterError(flag, getattr(args, name), f"needs --vehicle {vehicle}")
    problem = BrakingProblem(
        v0=args.v0, slope_deg=args.slope_deg, TBmax=args.tbmax, rate=args.rate
    )
    tire, car, changes = apply_overrides(
        parse_sets(args.set),
        tire=load_tire(args.tire if args.tire is not None else "paper"),
        car=paper_quarter_car(),
        scenario_names=PROBLEM_NAMES,
    )
    spec = getattr(args, "mu_jump", None)
    friction = None if spec is None else mu_jump(spec, tire)
    return replace(problem, friction=friction, **changes), tire, car


def run(args) -> dict[str, Any]:
    """Solve (with baselines and replay), print a summary; returns the JSON dict.

    Raises
    ------
    CannotStopError, ParameterError
        A car that cannot stop or bad input (exit 2), before solving.
    SolverError
        No adequate answer no worse than the baselines (exit 3); with ``--json``
        the summary (``success`` false) is printed first.
    """
    vehicle = getattr(args, "vehicle", QUARTER_CAR)
    if vehicle != QUARTER_CAR:
        module = vehicles()[vehicle]
        return module.run(args, time_budget(args, module.TIME_BUDGET))
    budget = time_budget(args)
    problem, tire, car = build_case(args)
    transcription = None if args.nodes is None else TranscriptionOptions(nodes=args.nodes)
    result = solve_braking(
        problem,
        tire=tire,
        car=car,
        transcription=transcription,
        solver=SolverOptions(throw=False),
        time_budget=budget,
    )
    summary = {**summarize(result), "mu_jump": getattr(args, "mu_jump", None)}
    if args.plot and result.t.size:
        from .plotting import plot_braking

        plot_braking(result, list(result.stats.get("baseline_runs", {}).values()), args.plot)
    return solver_outcome(args, summary, result, human_summary(summary, problem))


def time_budget(args, default: float = DEFAULT_TIME_BUDGET) -> float:
    """``--time-budget`` [s] (``default`` where not given: DEFAULT_TIME_BUDGET, the quarter
    car's, or the other vehicle's TIME_BUDGET), checked.

    Raises
    ------
    ParameterError
        Naming --time-budget, the value and the rule (exit 2).
    """
    value = getattr(args, "time_budget", None)
    return check_time_budget(default if value is None else value, "--time-budget")


def summarize(result) -> dict[str, Any]:
    """The JSON dict of a result: outcome, mesh, bound, baselines and replay."""
    baselines = result.baselines
    return {
        **result.summary(),
        "message": result.message,
        "lower_bound_m": result.lower_bound_m,
        "limit": result.limit,
        "locked_wheel_distance_m": baselines.get("locked wheel"),
        "slip_controller_distance_m": baselines.get("slip controller"),
        "replay_distance_m": result.replay_distance_m,
        "replay_error": result.replay_error,
        "replay_defect": result.replay_defect,
        "start": result.stats.get("start"),
        "answer": result.stats.get("answer", "nlp"),
        "attempts": result.stats.get("attempts", []),
        "time_budget_s": result.stats.get("time_budget_s"),
        "best_so_far": result.stats.get("best_so_far", False),
        "skipped_starts": result.stats.get("skipped_starts", []),
    }


def human_summary(summary: dict[str, Any], problem: BrakingProblem) -> str:
    """The summary as a few lines of text ("optimal" only for a solved problem)."""
    lb = summary["lower_bound_m"]
    d = summary["stopping_distance_m"]
    word = "optimal" if summary["success"] else "NOT SOLVED, last iterate's"
    if summary.get("best_so_far"):
        word = "NOT SOLVED (time budget), best adequate answer so far:"
    if d is None or d != d:  # no answer (nan, null in JSON)
        return "\n".join(
            [
                f"braking from {problem.v0:g} m/s on {problem.slope_deg:g} deg:"
                f" {summary['status']}, no answer",
                f"  {summary['message']}",
            ]
        )
    lines = [
        f"braking from {problem.v0:g} m/s on {problem.slope_deg:g} deg: "
        f"{summary['status']} in {summary['iterations']} iterations, "
        f"{summary['solve_time_s']:.3f} s (N = {summary['nodes']})",
        f"  {word} stopping distance {d:.4f} m in {summary['stopping_time_s']:.4f} s"
        f" ({100 * (d / lb - 1):+.2f} % against the point-mass bound {lb:.4f} m,"
        f" {summary['limit']}-limited)",
        f"  replayed with IDAS        {summary['replay_distance_m']:.4f} m"
        f" (largest interval defect {summary['replay_defect']:.1e})",
    ]
    for name in ("locked_wheel", "slip_controller"):
        value = summary[f"{name}_distance_m"]
        text = "did not stop" if value is None else f"{value:.4f} m"
        lines.append(f"  {name.replace('_', ' '):<26}{text}")
    if summary.get("answer", "nlp") != "nlp":
        lines.append(
            f"  the answer is the {summary['answer']} run: it stops shorter than the"
            " discrete optimum (within the mesh's error)"
        )
    if not summary["success"]:
        lines.append(f"  {summary['message']}")
    return "\n".join(lines)
