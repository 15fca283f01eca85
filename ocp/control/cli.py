"""The ``tmeasy abs`` command: closed-loop braking with the NMPC or the slip controller.

Registered through the entry point ``abs = "ocp.control.cli:register"`` of
the group ``tmeasy.commands``.  Exit status as every command's: 0 success,
2 bad input (one line on stderr), 3 the closed loop failed (the car did not
stop, or did not hold; with ``--json`` the summary, ``success`` false, is
printed first).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import replace
from typing import Any

import numpy as np

from tmeasy_sym.cli.helptext import command_help
from tmeasy_sym.cli.main import print_json
from tmeasy_sym.errors import ParameterError, SimulationError, SolverError
from tmeasy_sym.params.overrides import apply_overrides, parse_sets
from tmeasy_sym.params.sets import paper_quarter_car
from tmeasy_sym.params.tires import load_tire

from ..core.options import SolverOptions
from ..problems.braking.problem import BrakingProblem
from ..problems.braking.road import JUMP_WIDTH, mu_jump
from .loop import run_abs
from .options import NmpcOptions

#: The keys of ``--json`` (besides version and wall_time_s).
OUTPUTS = (
    *("success", "status", "message", "controller", "stopping_distance_m"),
    *("open_loop_optimum_m", "slip_controller_m", "ratio_to_optimum"),
    *("median_step_us", "max_step_us", "sample_time_s", "horizon_s", "nodes"),
    *("mu_estimate_final", "wheel_lock_time_s", "held", "hold_drift_m", "noise", "mu_jump"),
)


def register(subparsers, common: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the ``abs`` sub-command (with the common --tire, --set, --json, --quiet)."""
    p = subparsers.add_parser(
        "abs",
        parents=[common],
        help="closed-loop braking on an unknown road: real-time NMPC or slip controller",
        **command_help(
            "Brake the quarter car from --v0 to stand-still in closed loop: the NMPC"
            " (one real-time iteration per sample, generated C, friction estimated online"
            " by an EKF) or the slip controller, against the IDAS plant on the true road,"
            " compared with the open-loop optimum that knows the road.",
            details="The road is --set mu=... or --mu-jump; the controller never sees it."
            " --noise SIGMA adds Gaussian noise to the measured state (a fraction of each"
            " state's scale). wheel_lock_time_s is the time with v > 1 m/s and |sxN| above"
            " the road's sliding slip; held says that the car stayed within 5 cm of its stop"
            " for 0.5 s after it.",
            outputs=OUTPUTS,
            parameters=("every TireParameters and QuarterCarParameters field",),
            examples=(
                "tmeasy abs --controller nmpc --v0 20 --mu-jump 10:1.0,0.3 --json",
                "tmeasy abs --v0 20 --set mu=0.5 --noise 0.02 --plot abs.png",
                "tmeasy abs --controller slip --v0 20 --slope-deg -10",
            ),
        ),
    )
    p.add_argument(
        "--controller",
        choices=("nmpc", "slip"),
        default="nmpc",
        help="the NMPC (default) or the slip controller of tmeasy braking, sampled alike",
    )
    p.add_argument("--v0", type=float, required=True, help="initial speed [m/s]")
    p.add_argument(
        "--slope-deg", type=float, default=0.0, help="slope [deg], positive uphill (default 0)"
    )
    p.add_argument("--tbmax", type=float, default=2000.0, help="brake capacity [N m]")
    p.add_argument(
        "--mu-jump",
        metavar="X:MU1,MU2[,WIDTH]",
        default=None,
        help="road friction MU1 before the distance X [m] and MU2 after it, a smooth step"
        f" WIDTH [m] long (default {JUMP_WIDTH:g} m)",
    )
    p.add_argument(
        "--noise",
        type=float,
        default=0.0,
        metavar="SIGMA",
        help="measurement noise, a fraction of each state's scale, in [0, 0.2] (default 0)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the noise (default 0)")
    p.add_argument("--sample-ms", type=float, default=2.0, help="sample time [ms] (default 2)")
    p.add_argument(
        "--horizon-s", type=float, default=0.05, help="prediction horizon [s] (default 0.05)"
    )
    p.add_argument(
        "--nodes", type=int, default=10, help="control intervals of the horizon (default 10)"
    )
    p.add_argument("--plot", metavar="FILE.png", default=None, help="plot the stop")
    p.set_defaults(func=run)
    return p


def build_case(args) -> tuple[BrakingProblem, Any, Any, NmpcOptions]:
    """Problem, tire, car and controller options from the arguments."""
    for flag in ("v0", "slope_deg", "tbmax", "noise", "sample_ms", "horizon_s"):
        value = getattr(args, flag)
        if not math.isfinite(value):
            raise ParameterError("--" + flag.replace("_", "-"), value, "must be finite")
    if not 0 <= args.noise <= 0.2:
        raise ParameterError("--noise", args.noise, "must be in [0, 0.2]")
    try:
        options = NmpcOptions(
            sample_s=args.sample_ms / 1e3, horizon_s=args.horizon_s, nodes=args.nodes
        )
    except ParameterError as err:
        flag = {"sample_s": "--sample-ms", "horizon_s": "--horizon-s", "nodes": "--nodes"}
        raise ParameterError(flag.get(err.field, err.field), err.value, err.rule) from None
    problem = BrakingProblem(v0=args.v0, slope_deg=args.slope_deg, TBmax=args.tbmax)
    tire, car, _ = apply_overrides(
        parse_sets(args.set), tire=load_tire(args.tire), car=paper_quarter_car()
    )
    friction = None if args.mu_jump is None else mu_jump(args.mu_jump, tire)
    return replace(problem, friction=friction), tire, car, options


def run(args) -> dict[str, Any]:
    """Run the closed loop and the open-loop optimum; print a summary or return the JSON dict.

    Raises
    ------
    ParameterError
        Bad input (exit 2).
    SolverError
        The car did not stop or did not hold (exit 3).
    """
    problem, tire, car, options = build_case(args)
    try:
        result = run_abs(
            problem,
            tire=tire,
            car=car,
            controller=args.controller,
            options=options,
            noise=args.noise,
            seed=args.seed,
        )
    except SimulationError as err:
        raise SolverError(f"{args.controller}: {err}") from None
    from ..problems.braking.robust import solve_braking

    optimum = solve_braking(problem, tire=tire, car=car, solver=SolverOptions(throw=False))
    summary = summarize(result, optimum, args)
    if args.plot:
        from .plotting import plot_abs

        plot_abs(result, optimum if optimum.success else None, args.plot)
    if args.json and not summary["success"]:
        print_json(args, summary)
    elif not args.json:
        print(human_summary(summary))
    if not summary["success"]:
        raise SolverError(f"{summary['status']}: {summary['message']}")
    return summary


def summarize(result, optimum, args) -> dict[str, Any]:
    """The JSON dict (:data:`OUTPUTS`)."""
    best = optimum.stopping_distance_m if optimum.success else None
    slip = optimum.baselines.get("slip controller")
    d = result.stopping_distance_m
    status = "stopped_and_held" if result.held else "not_held"
    message = (
        f"stopped at {d:.3f} m after {result.stopping_time_s:.3f} s"
        if result.held
        else f"the car moved {result.hold_drift_m:.3f} m after its stop"
    )
    return {
        "success": bool(result.held),
        "status": status,
        "message": message,
        "controller": result.controller,
        "stopping_distance_m": d,
        "stopping_time_s": result.stopping_time_s,
        "open_loop_optimum_m": best,
        "slip_controller_m": slip,
        "ratio_to_optimum": None if best is None else d / best,
        "median_step_us": float(np.median(result.step_us)),
        "max_step_us": float(np.max(result.step_us)),
        "sample_time_s": result.options.sample_s,
        "horizon_s": result.options.horizon_s,
        "nodes": result.options.nodes,
        "mu_estimate_final": float(result.outputs["mu estimate [-]"][-1]),
        "wheel_lock_time_s": result.wheel_lock_time_s,
        "held": bool(result.held),
        "hold_drift_m": result.hold_drift_m,
        "noise": args.noise,
        "mu_jump": args.mu_jump,
    }


def human_summary(s: dict[str, Any]) -> str:
    """A few lines of text."""

    def metres(v):
        return "not solved" if v is None else f"{v:.4f} m"

    ratio = "" if s["ratio_to_optimum"] is None else f" ({s['ratio_to_optimum']:.4f} x optimum)"
    return "\n".join(
        [
            f"abs ({s['controller']}): {s['status']}, {s['message']}",
            f"  stopping distance         {s['stopping_distance_m']:.4f} m{ratio}",
            f"  open-loop optimum         {metres(s['open_loop_optimum_m'])}",
            f"  slip controller           {metres(s['slip_controller_m'])}",
            f"  per-sample work           median {s['median_step_us']:.0f} us,"
            f" max {s['max_step_us']:.0f} us (sample {1e3 * s['sample_time_s']:g} ms)",
            f"  mu estimate at the end    {s['mu_estimate_final']:.3f}",
            f"  wheel locked (v > 1 m/s)  {s['wheel_lock_time_s']:.3f} s",
        ]
    )
