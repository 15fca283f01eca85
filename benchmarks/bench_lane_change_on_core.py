"""Benchmark: the double lane change on the core (ocp.problems.lane_change.on_core).

Run: ``python benchmarks/bench_lane_change_on_core.py [--nodes 50] [--cases all]
[--jit] [--out rows.json]``.

HMMWV on its tires, mu 1: max-entry-speed and min-time at 20 and 21.78 m/s, on
one mesh placed in X (:func:`~ocp.problems.lane_change.course.mesh_points` of
``--nodes``, about that many intervals), by both:

- the baseline: the lane change's own NLP (:mod:`ocp.problems.lane_change.nlp`,
  its solver of :func:`~ocp.problems.lane_change.solve.lane_change_solver`, its
  kernels compiled) from its centre-path start (:func:`~.nlp.path_guess`);
- ours: :func:`~ocp.problems.lane_change.on_core.lane_change_ocp` solved by
  :class:`ocp.core.CoreSolver` (the same solver options,
  :func:`ocp.core.two_track.vehicle_solver_options`; uncompiled unless
  ``--jit``) from the same start (the baseline's initial point as
  trajectories, :func:`~ocp.problems.lane_change.on_core.answer_guess_of`) and,
  to tell a different NLP from a different local optimum, again from the
  baseline's answer.

Printed per case: the two figures (entry speed [m/s] or the time on the timed
stretch [s]) and their relative difference (ours - baseline, positive: the
entry speed higher or the time longer), the core's from the baseline's answer,
iterations and IPOPT seconds.  A single solve, not the search
(:func:`~ocp.problems.lane_change.solve.solve_lane_change`, which continues
from a coarse mesh and refines): the measure of whether the search can move
onto the core.  No target.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
from table import print_table, row

from ocp.core import CoreSolver
from ocp.core.limits import V0_MAX, V0_MIN
from ocp.core.two_track import numeric_vehicle, vehicle_solver_options
from ocp.problems.lane_change.course import mesh_points
from ocp.problems.lane_change.nlp import path_guess
from ocp.problems.lane_change.on_core import answer_guess_of, lane_change_ocp
from ocp.problems.lane_change.result import answer, trajectories
from ocp.problems.lane_change.solve import (
    GUESS_SPEED,
    LaneChangeProblem,
    case_of,
    lane_change_solver,
)
from tmeasy_sym.files import atomic_write
from tmeasy_sym.params.tires import load_tire
from tmeasy_sym.params.vehicles import load_vehicle

#: (label, objective, v0).
CASES = (
    ("max-entry-speed", "max-entry-speed", None),
    ("min-time 20", "min-time", 20.0),
    ("min-time 21.78", "min-time", 21.78),
)


def figure(problem: LaneChangeProblem, entry: float, seconds: float) -> float:
    return entry if problem.objective == "max-entry-speed" else seconds


def core_figure(problem, case, sol) -> tuple[float, float]:
    """(entry speed [m/s], time on the timed stretch [s]) of a core solution."""
    X, t = sol.state("X"), sol.t
    course = case.course
    times = np.interp([course.lanes[0].x_start, course.x_end], X, t)
    return float(sol.state("vx")[0]), float(times[1] - times[0])


def compare(label, problem, tire, vehicle, nodes, jit) -> dict:
    case = case_of(problem, tire, vehicle)
    pts = mesh_points(case.course, case.body, nodes)
    opts = vehicle_solver_options()
    bs = lane_change_solver(tire, case.course, case.body, pts, problem.objective,
                            problem.gate_margin, opts)  # fmt: skip
    sc, vp = bs.numeric_scales(case.P), numeric_vehicle(vehicle)
    speed = GUESS_SPEED * case.v_ref
    w0 = path_guess(bs.layout, case.course, pts, speed, sc, vp)
    vx0 = (V0_MIN, V0_MAX if problem.v0 is None else problem.v0)
    w, stats = bs.solve(case.P, w0, vx0, vehicle.delta_max)
    base = answer(bs, case, w, stats, True, str(stats["return_status"]), problem, tire,
                  vehicle, sc, vp)  # fmt: skip
    start = time.perf_counter()
    ocp, tr = lane_change_ocp(problem.objective, tire, vehicle, case, pts, v0=problem.v0,
                              margin=problem.gate_margin)  # fmt: skip
    core = CoreSolver(ocp, tr, vehicle_solver_options(jit=jit))
    build = time.perf_counter() - start
    t, out, _ = trajectories(bs, case, w0, sc, vp, tire)
    ours = core.solve(answer_guess_of(t, out))
    t, out, _ = trajectories(bs, case, w, sc, vp, tire)
    again = core.solve(answer_guess_of(t, out))
    b = figure(problem, base.entry_speed_m_s, base.time_s)
    o = figure(problem, *core_figure(problem, case, ours))
    a = figure(problem, *core_figure(problem, case, again))
    entries = (base.entry_speed_m_s, core_figure(problem, case, ours)[0],
               core_figure(problem, case, again)[0])  # fmt: skip
    return {
        "case": label,
        "intervals": int(pts.size - 1),
        "baseline": {"status": base.status, "figure": b, "iterations": base.iterations,
                     "ipopt_s": base.solve_time_s},
        "core": {"status": ours.status, "figure": o, "iterations": ours.iterations,
                 "ipopt_s": ours.solve_time_s, "build_s": build},
        "core_from_baseline": {"status": again.status, "figure": a,
                               "iterations": again.iterations, "ipopt_s": again.solve_time_s},
        "entry_speeds_m_s": entries,
        "relative": (o - b) / b,
        "relative_from_baseline": (a - b) / b,
    }  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nodes", type=int, default=50)
    parser.add_argument("--cases", default="all", help="comma-separated labels, or all")
    parser.add_argument("--jit", action="store_true", help="compile the core's kernels")
    parser.add_argument("--out", default=None, help="write the rows as JSON")
    args = parser.parse_args()
    tire, vehicle = load_tire("hmmwv"), load_vehicle("hmmwv")
    wanted = None if args.cases == "all" else set(args.cases.split(","))
    results, table = [], []
    for label, objective, v0 in CASES:
        if wanted is not None and label not in wanted:
            continue
        r = compare(label, LaneChangeProblem(objective=objective, v0=v0), tire, vehicle,
                    args.nodes, args.jit)  # fmt: skip
        results.append(r)
        b, c, a = r["baseline"], r["core"], r["core_from_baseline"]
        unit = "m/s" if objective == "max-entry-speed" else "s"
        n = r["intervals"]
        table += [
            row(f"{label}, N = {n}: core vs own ({c['status'][:14]})", c["figure"], unit,
                b["figure"], ratio=r["relative"]),
            row(f"{label}: core from own's answer ({a['status'][:14]})", a["figure"], unit,
                b["figure"], ratio=r["relative_from_baseline"]),
            row(f"{label}: iterations core vs own", c["iterations"], "", b["iterations"]),
            row(f"{label}: iterations from own's answer", a["iterations"], ""),
            row(f"{label}: IPOPT s core vs own", c["ipopt_s"], "s", b["ipopt_s"]),
            row(f"{label}: core build s", c["build_s"], "s"),
        ]  # fmt: skip
        print(f"{label}: done", flush=True)
    print_table(table, title="lane change on the core (ratio column: relative difference"
                " for figures, own/core for iterations and times)")  # fmt: skip
    if args.out:
        with atomic_write(args.out) as f:
            json.dump(results, f, indent=1)


if __name__ == "__main__":
    main()
