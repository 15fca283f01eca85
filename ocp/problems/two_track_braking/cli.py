"""``tmeasy braking --vehicle two-track``: the two-track vehicle's optimal stop.

Found by the quarter car's command line through the entry point ``two-track =
"ocp.problems.two_track_braking.cli"`` of the group ``tmeasy.braking_vehicles``
(pyproject.toml): this module's :data:`ONLY`, :data:`TIME_BUDGET`,
:func:`add_arguments` and :func:`run` are what that command takes.

The vehicle is ``--vehicle-set`` (default ``hmmwv``, or a vehicle TOML file)
on its own tire set unless ``--tire`` is given; ``--set`` takes the tire's
and the vehicle's fields and the problem's (:class:`.problem.VehicleBrakingProblem`).
"""

from __future__ import annotations

from dataclasses import fields, replace
from typing import Any

from tmeasy_sym.cli.main import solver_outcome
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.overrides import apply_overrides, parse_sets
from tmeasy_sym.params.tires import load_tire
from tmeasy_sym.params.vehicles import load_vehicle

from ...core.two_track import vehicle_solver_options
from .problem import VehicleBrakingProblem
from .solve import DEFAULT_NODES, solve_vehicle_braking, vehicle_transcription

#: Wall time [s] of ``tmeasy braking --vehicle two-track``'s search unless
#: ``--time-budget`` says otherwise, twice the quarter car's: one solve of the HMMWV's
#: stop at 20 m/s took 7.7 s at the default N = 60 and 17 s at N = 100 (a warm kernel
#: cache, a loaded two-core machine; the first build on an empty cache compiles for about
#: 16 s more), a stop may take three starts and one refinement (N doubled), and issue 24
#: measured one mu-split stop at 78.6 s.
TIME_BUDGET = 60.0
#: This vehicle's options and their defaults (the quarter car refuses them when changed).
ONLY = {"vehicle_set": "hmmwv", "mu_split": None, "lane": 3.5, "curve_radius": None}
#: Problem values ``--set`` may change (numbers only).
PROBLEM_NAMES = tuple(f.name for f in fields(VehicleBrakingProblem) if f.name != "curve_radius")
#: Quarter-car options that have no meaning for the vehicle, with their defaults.
QUARTER_CAR_ONLY = {"slope_deg": 0.0, "tbmax": 2000.0, "rate": None, "mu_jump": None}


def add_arguments(p) -> None:
    """This vehicle's options of ``tmeasy braking`` (defaults: :data:`ONLY`)."""
    p.add_argument(
        "--vehicle-set",
        default=ONLY["vehicle_set"],
        metavar="NAME_OR_FILE",
        help="two-track only: built-in vehicle (hmmwv, paper) or vehicle TOML file, on its"
        " own tire set unless --tire is given (default hmmwv)",
    )
    p.add_argument(
        "--mu-split",
        metavar="L,R",
        default=ONLY["mu_split"],
        help="two-track only: friction factors of the road's left and right side (default 1,1)",
    )
    p.add_argument(
        "--lane",
        type=float,
        default=ONLY["lane"],
        help="two-track only: lane width [m] (default 3.5)",
    )
    p.add_argument(
        "--curve-radius",
        type=float,
        default=ONLY["curve_radius"],
        help="two-track only: stop in a left curve of this radius [m] (default: straight)",
    )


def mu_split(text: str | None) -> tuple[float, float]:
    """(left, right) friction factors of ``--mu-split L,R``; (1, 1) when not given."""
    if text is None:
        return 1.0, 1.0
    try:
        left, right = (float(v) for v in text.split(","))
    except ValueError:
        raise ParameterError("--mu-split", text, "must be two numbers L,R") from None
    return left, right


def build_case(args):
    """Problem, tire and vehicle from the arguments (``--set`` applied last)."""
    for name, default in QUARTER_CAR_ONLY.items():
        if getattr(args, name, default) != default:
            flag = "--" + name.replace("_", "-")
            raise ParameterError(flag, getattr(args, name), "is a quarter-car option only")
    left, right = mu_split(args.mu_split)
    problem = VehicleBrakingProblem(
        v0=args.v0,
        mu_left=left,
        mu_right=right,
        lane_width=args.lane,
        curve_radius=args.curve_radius,
    )
    vehicle = load_vehicle(args.vehicle_set)
    tire = load_tire(args.tire if args.tire is not None else vehicle.tire)
    tire, vehicle, changes = apply_overrides(
        parse_sets(args.set), tire=tire, car=vehicle, scenario_names=PROBLEM_NAMES
    )
    return replace(problem, **changes), tire, vehicle


def run(args, time_budget: float | None = None) -> dict[str, Any]:
    """Solve within ``time_budget`` [s] (``--time-budget``, checked by
    :mod:`ocp.problems.braking.cli`) and print the summary; returns the JSON dict (exit 3
    when not solved or past the budget)."""
    problem, tire, vehicle = build_case(args)
    nodes = DEFAULT_NODES if args.nodes is None else args.nodes
    result = solve_vehicle_braking(
        problem,
        tire=tire,
        vehicle=vehicle,
        transcription=vehicle_transcription(nodes),
        solver=vehicle_solver_options(),
        time_budget=time_budget,
    )
    summary = {
        "vehicle": "two-track",
        "vehicle_set": vehicle.name,
        "tire": tire.name,
        "mu_split": [problem.mu_left, problem.mu_right],
        "lane_width_m": problem.lane_width,
        "curve_radius_m": problem.curve_radius,
        **result.summary(),
    }
    if args.plot and result.t.size:
        from .plotting import plot_vehicle_braking

        plot_vehicle_braking(result, args.plot)
    return solver_outcome(args, summary, result, human_summary(summary))


def human_summary(s: dict[str, Any]) -> str:
    """The summary as a few lines of text."""
    d, lb = s["stopping_distance_m"], s["lower_bound_m"]
    road = (
        "a straight road" if s["curve_radius_m"] is None else f"a {s['curve_radius_m']:g} m curve"
    )
    base = s["abs_distance_m"]
    word = "optimal" if s["success"] else "NOT SOLVED, last iterate's"
    if s.get("best_so_far"):
        word = "NOT SOLVED (time budget), best adequate answer so far:"
    head = f"two-track stop on {road}, mu {s['mu_split'][0]:g} left / {s['mu_split'][1]:g} right:"
    if d is None or d != d:  # no answer (nan, null in JSON)
        return f"{head} {s['status']}, no answer\n  {s['message']}"
    lines = [
        f"{head} {s['status']} in {s['iterations']} iterations, {s['solve_time_s']:.3f} s"
        f" (N = {s['nodes']}, from the {s['start']} guess)",
        f"  {word} stopping distance {d:.4f} m in {s['stopping_time_s']:.4f} s"
        f" ({100 * (d / lb - 1):+.2f} % against the point-mass bound {lb:.4f} m)",
        "  ABS (slip controller)     "
        + ("did not stop" if base is None else f"{base:.4f} m ({100 * (d / base - 1):+.2f} %)"),
        f"  largest lane offset       {s['max_lateral_offset_m']:.4f} m"
        f" (lane {s['lane_width_m']:g} m)",
        "  (distances along the lane's centre line; path lengths"
        f" {s['path_length_m']:.4f} m"
        + ("" if base is None else f", ABS {s['abs_path_length_m']:.4f} m")
        + ")",
    ]
    if s["mesh"]:
        lines.append(
            f"  replayed with IDAS        {s['replay_distance_m']:.4f} m"
            f" (relative difference {s['replay_relative_error']:.1e}, largest lane offset"
            f" {s['replay_max_lateral_offset_m']:.4f} m, largest interval defect"
            f" {s['replay_defect']:.1e}; mesh"
            f" {'adequate' if s['mesh']['adequate'] else 'INADEQUATE'})"
        )
    if not s["success"]:
        lines.append(f"  {s['message']}")
    return "\n".join(lines)
