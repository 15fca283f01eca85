"""``tmeasy lane-change``: the ISO 3888-2 double lane change of the two-track vehicle.

Registered through the entry point ``lane-change =
"ocp.problems.lane_change.cli:register"`` of the group ``tmeasy.commands``
(pyproject.toml), as ``braking`` is: ``tmeasy`` finds the commands of the
packages beside ``tmeasy_sym`` only in the installed package's entry-point
metadata (``tmeasy_sym/cli/main.py``), so an installation made before this
entry existed lists it after ``pip install -e .`` again.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import replace
from typing import Any

from ocp.core.two_track import vehicle_solver_options
from tmeasy_sym.cli.helptext import command_help
from tmeasy_sym.cli.main import solver_outcome
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.overrides import apply_overrides, parse_sets
from tmeasy_sym.params.tires import load_tire
from tmeasy_sym.params.vehicles import load_vehicle

from .nlp import OBJECTIVES
from .solve import DEFAULT_NODES, LaneChangeProblem, solve_lane_change

#: Wall time [s] of the search unless ``--time-budget`` says otherwise.  The searches of
#: the default mesh measured in :mod:`.solve` took 12 to 74 s on a quiet 2-core machine
#: with a warm kernel cache (max-entry-speed 12 s; the slowest, then min-time at 20 m/s,
#: 74 s), and 33 to 166 s on one about three times slower (the slowest min-time at
#: 22.1 m/s, four solves); on a loaded machine the times were up to three times as long.
DEFAULT_TIME_BUDGET = 300.0
#: Problem values ``--set`` may change besides the tire's and the vehicle's.
PROBLEM_NAMES = ("gate_margin",)
#: The keys of ``--json`` (besides ``version`` and ``wall_time_s``), listed in the help.
OUTPUTS = ("success", "status", "message", "objective", "entry_speed_m_s", "time_s",
           "max_lateral_acceleration_m_s2", "max_slip_angle_deg", "max_tire_slip_angle_deg",
           "max_gate_violation_m", "iterations", "solve_time_s", "nodes",
           "replay_max_gate_violation_m", "replay_time_s", "attempts", "time_budget_s",
           "vehicle_width_m", "lanes", "vehicle", "tire")  # fmt: skip


def register(subparsers, common: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the ``lane-change`` sub-command (its own copy of the common options: ``--tire``
    defaults to the vehicle's own set)."""
    from tmeasy_sym.cli.main import common_parser

    common = common_parser()
    for action in common._actions:
        if action.dest == "tire":
            action.help = "tire set or file (default: the vehicle's own set)"
    p = subparsers.add_parser(
        "lane-change",
        parents=[common],
        help="ISO 3888-2 double lane change of the two-track vehicle (optimal control, IPOPT)",
        **command_help(
            "Drive the two-track vehicle through the ISO 3888-2 double lane change (lanes"
            " from the vehicle's width, the whole body inside them) as an optimal control"
            " problem: the largest entry speed, or the least time at a given entry speed;"
            " no drive torque, brakes and steering free; replayed with IDAS through the gates.",
            details="max-entry-speed gives entry_speed_m_s, min-time (with --v0) time_s, the"
            " time of the centre of gravity from X = 0 to X = 61 m.  An entry speed the course"
            " cannot take is status Infeasible_Entry_Speed (exit 3).",
            outputs=OUTPUTS,
            parameters=("every TireParameters and TwoTrackParameters field", *PROBLEM_NAMES),
            examples=(
                "tmeasy lane-change --plot lane_change.png",
                "tmeasy lane-change --objective min-time --v0 15 --json",
            ),
        ),
    )
    p.add_argument("--vehicle", default="hmmwv", metavar="NAME_OR_FILE",
                   help="built-in vehicle (hmmwv, paper) or vehicle TOML file")  # fmt: skip
    p.add_argument("--objective", choices=OBJECTIVES, default="max-entry-speed",
                   help="the largest entry speed, or the least time at --v0")  # fmt: skip
    p.add_argument("--v0", type=float, default=None,
                   help="entry speed [m/s] of --objective min-time")  # fmt: skip
    p.add_argument("--nodes", type=int, default=None,
                   help=f"about this many mesh intervals (default {DEFAULT_NODES})")  # fmt: skip
    p.add_argument("--time-budget", type=float, default=None, metavar="S",
                   help="wall time [s] of the whole search, > 0 and finite (default"
                   f" {DEFAULT_TIME_BUDGET:g}); past it status Time_Budget, exit 3 (the"
                   " search ends at its first adequate answer: a cut one has none)")  # fmt: skip
    p.add_argument("--plot", metavar="FILE.png", default=None,
                   help="plot the course, the cones, the path and the body's outline")  # fmt: skip
    p.set_defaults(func=run, tire=None)
    return p


def build_case(args):
    """Problem, tire and vehicle from the arguments (``--set`` applied last)."""
    if args.objective == "min-time" and args.v0 is None:
        raise ParameterError("--v0", None, "is needed by --objective min-time")
    if args.objective == "max-entry-speed" and args.v0 is not None:
        raise ParameterError("--v0", args.v0, "applies to --objective min-time only")
    if args.v0 is not None and not math.isfinite(args.v0):
        raise ParameterError("--v0", args.v0, "must be a finite speed in m/s")
    vehicle = load_vehicle(args.vehicle)
    tire = load_tire(args.tire if args.tire is not None else vehicle.tire)
    tire, vehicle, changes = apply_overrides(
        parse_sets(args.set), tire=tire, car=vehicle, scenario_names=PROBLEM_NAMES
    )
    try:
        problem = LaneChangeProblem(objective=args.objective, v0=args.v0)
    except ParameterError as err:
        raise ParameterError(f"--{err.field}", err.value, err.rule) from None
    return replace(problem, **changes), tire, vehicle


def time_budget(args) -> float:
    """``--time-budget`` [s] (DEFAULT_TIME_BUDGET where not given), checked.

    Raises
    ------
    ParameterError
        Naming --time-budget, the value and the rule (exit 2).
    """
    from ocp.core.limits import check_time_budget

    value = DEFAULT_TIME_BUDGET if args.time_budget is None else args.time_budget
    return check_time_budget(value, "--time-budget")


def run(args) -> dict[str, Any]:
    """Solve and print the summary; returns the JSON dict (exit 3 when not solved)."""
    problem, tire, vehicle = build_case(args)
    nodes = DEFAULT_NODES if args.nodes is None else args.nodes
    if isinstance(nodes, bool) or not 8 <= nodes <= 2000:
        raise ParameterError("--nodes", nodes, "must be an integer in [8, 2000]")
    budget = time_budget(args)
    result = solve_lane_change(problem, tire=tire, vehicle=vehicle, nodes=nodes,
                               solver=vehicle_solver_options(), time_budget=budget)  # fmt: skip
    summary = {**result.summary(), "vehicle": vehicle.name, "tire": tire.name}
    if args.plot and result.t.size:
        from .plotting import plot_lane_change

        plot_lane_change(result, args.plot)
    return solver_outcome(args, summary, result, human_summary(summary))


def human_summary(s: dict[str, Any]) -> str:
    """The summary as a few lines of text."""
    word = "" if s["success"] else "NOT SOLVED, last iterate's "
    lines = [
        f"ISO 3888-2 double lane change ({s['objective']}, vehicle {s['vehicle']}, tire"
        f" {s['tire']}, width {s['vehicle_width_m']:.4g} m): {s['status']} in"
        f" {s['iterations']} iterations, {s['solve_time_s']:.2f} s (N = {s['nodes']})",
        f"  {word}entry speed {s['entry_speed_m_s']:.4f} m/s"
        f" ({3.6 * s['entry_speed_m_s']:.2f} km/h), time X = 0 to 61 m {s['time_s']:.4f} s",
        f"  largest lateral acceleration {s['max_lateral_acceleration_m_s2']:.3f} m/s^2,"
        f" side-slip angle {s['max_slip_angle_deg']:.2f} deg, tire slip angle"
        f" {s['max_tire_slip_angle_deg']:.2f} deg",
    ]
    replayed = s["replay_max_gate_violation_m"]
    if replayed is None or not math.isfinite(replayed):
        lines.append("  not replayed (no adequate answer to replay)")
    else:
        lines.append(f"  replayed with IDAS: largest gate violation {replayed:.4f} m,"
                     f" time {s['replay_time_s']:.4f} s")  # fmt: skip
    if not s["success"]:
        lines.append(f"  {s['message']}")
    return "\n".join(lines)
