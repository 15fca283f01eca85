"""Benchmark: the two-track stop on the core (ocp.problems.two_track_braking.on_core).

Run: ``python benchmarks/bench_two_track_on_core.py [--nodes 30] [--speeds 10,20]
[--jit] [--out rows.json]``.

HMMWV on its tires, each case (uniform roads 1.0 and 0.5, mu-split 0.8/0.2 and
0.2/0.8, left curves of 60 and 150 m radius on 1.0) at each speed, by both:

- the baseline: :func:`~ocp.problems.two_track_braking.solve.solve_vehicle_braking`
  on one mesh, without the replay (``check_mesh=False``): its own NLP
  (:mod:`ocp.problems.two_track_braking.nlp`), its default starts (the ABS run, the
  mirror image on 0.2/0.8), its kernels compiled;
- ours: :func:`~ocp.problems.two_track_braking.on_core.vehicle_braking_ocp` solved
  by :class:`ocp.core.CoreSolver` on the same mesh from the same ABS run
  (:func:`~ocp.problems.two_track_braking.on_core.abs_guess`), one build per path
  (every case a new parameter vector P), uncompiled unless ``--jit``; and,
  to tell a different NLP from a different local optimum, again from the
  baseline's answer.

Printed: per case the two distances and their relative difference, the core's
from the baseline's answer, iterations and IPOPT seconds; then the counts of
cases equal within 1e-6, shorter and longer on the core.  The measure of
whether the stop's search can move onto the core.  No target.
"""

from __future__ import annotations

import argparse
import json
import time
from types import SimpleNamespace

from table import print_table, row

from ocp.core import CoreSolver, SolverOptions
from ocp.problems.two_track_braking import VehicleBrakingProblem, solve_vehicle_braking
from ocp.problems.two_track_braking.nlp import along
from ocp.problems.two_track_braking.on_core import (
    abs_guess,
    core_transcription,
    vehicle_braking_ocp,
)
from ocp.problems.two_track_braking.problem import OffLaneStartError
from ocp.problems.two_track_braking.solve import _case, vehicle_transcription
from tmeasy_sym.files import atomic_write
from tmeasy_sym.params.tires import load_tire
from tmeasy_sym.params.vehicles import load_vehicle

#: Relative difference within which two distances count as equal.
EQUAL = 1e-6
#: (label, mu_left, mu_right, curve radius or None).
CASES = (
    ("uniform 1.0", 1.0, 1.0, None),
    ("uniform 0.5", 0.5, 0.5, None),
    ("split 0.8/0.2", 0.8, 0.2, None),
    ("split 0.2/0.8", 0.2, 0.8, None),
    ("curve R 60", 1.0, 1.0, 60.0),
    ("curve R 150", 1.0, 1.0, 150.0),
)


def distance(sol, problem: VehicleBrakingProblem, P) -> float:
    """The core answer's distance along the centre line (the baseline's measure)."""
    radius = problem.curve_radius or 0.0
    end = along(sol.state("X")[-1], sol.state("Y")[-1], radius, problem.path)
    return float(end) - float(along(P[3], P[4], radius, problem.path))


def compare(problem, tire, vehicle, nodes: int, solvers: dict, options) -> dict:
    """One case by both (a dict of figures; ``refused`` where the stop is refused)."""
    try:
        own = solve_vehicle_braking(problem, tire=tire, vehicle=vehicle,
                                    transcription=vehicle_transcription(nodes),
                                    check_mesh=False, refine=False)  # fmt: skip
    except OffLaneStartError as err:
        return {"refused": str(err)}
    if problem.path not in solvers:
        started = time.perf_counter()
        ocp = vehicle_braking_ocp(problem, tire, vehicle)
        solvers[problem.path] = (
            CoreSolver(ocp, core_transcription(vehicle_transcription(nodes)), options),
            time.perf_counter() - started,
        )
    core, _ = solvers[problem.path]
    case = _case(problem, tire, vehicle)
    out = {"own": {"success": bool(own.success), "status": own.status, "start": own.start,
                   "iterations": own.iterations, "solve_s": own.solve_time_s,
                   "distance_m": own.stopping_distance_m}}  # fmt: skip
    if case.run is not None:
        sol = core.solve(abs_guess(case.run, case.t0, case.base["stopping_time_s"]), P=case.P)
        out["core"] = {"success": bool(sol.success), "status": sol.status,
                       "iterations": sol.iterations, "solve_s": sol.solve_time_s,
                       "distance_m": distance(sol, problem, case.P)}  # fmt: skip
    if own.success:
        run = SimpleNamespace(t=own.t, outputs=own.outputs)
        sol = core.solve(abs_guess(run, 0.0, own.stopping_time_s), P=case.P)
        out["core from own"] = {"success": bool(sol.success), "iterations": sol.iterations,
                                "distance_m": distance(sol, problem, case.P)}  # fmt: skip
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nodes", type=int, default=30)
    parser.add_argument("--speeds", default="10,20", help="comma-separated v0 [m/s]")
    parser.add_argument("--jit", action="store_true", help="compile the core's interval block")
    parser.add_argument("--out", default=None, help="write the rows as JSON")
    args = parser.parse_args()
    tire, vehicle = load_tire("hmmwv"), load_vehicle("hmmwv")
    options = SolverOptions(jit=args.jit)
    solvers: dict = {}
    rows, table = [], []
    for v0 in (float(v) for v in args.speeds.split(",")):
        for label, left, right, radius in CASES:
            problem = VehicleBrakingProblem(v0=v0, mu_left=left, mu_right=right,
                                            curve_radius=radius)  # fmt: skip
            both = compare(problem, tire, vehicle, args.nodes, solvers, options)
            figures = {"case": f"{label}, {v0:g} m/s", **both}
            rows.append(figures)
            if "refused" in figures:
                print(f"{figures['case']:24s} refused: {figures['refused']}", flush=True)
                continue
            own, core = figures["own"], figures.get("core")
            again = figures.get("core from own")
            print(
                f"{figures['case']:24s} own {own['distance_m']:.9g} m {own['iterations']:3d} it"
                f" {own['solve_s']:6.2f} s ({own['status']})"
                + (f" | core {core['distance_m']:.9g} m {core['iterations']:3d} it"
                   f" {core['solve_s']:6.2f} s ({core['status']}),"
                   f" {core['distance_m'] / own['distance_m'] - 1:+.2e}" if core else "")
                + (f" | from own {again['distance_m'] / own['distance_m'] - 1:+.1e}"
                   f" in {again['iterations']} it" if again else ""),
                flush=True,
            )  # fmt: skip
    everything, rows = rows, [r for r in rows if "refused" not in r]
    both = [r for r in rows if r["own"]["success"] and r.get("core", {}).get("success")]
    rel = [r["core"]["distance_m"] / r["own"]["distance_m"] - 1 for r in both]
    same = [r["core from own"]["distance_m"] / r["own"]["distance_m"] - 1
            for r in rows if "core from own" in r and r["core from own"]["success"]]  # fmt: skip
    table += [
        row(f"N = {args.nodes}: cases both solved", len(both), "cases"),
        row(f"equal within {EQUAL:g}", sum(abs(e) <= EQUAL for e in rel), "cases"),
        row("core shorter by more", sum(e < -EQUAL for e in rel), "cases"),
        row("core longer by more", sum(e > EQUAL for e in rel), "cases"),
        row("core from the baseline's answer: largest |rel. difference|",
            max(map(abs, same), default=float("nan")), "-"),
        row("core build (uncompiled)" if not args.jit else "core build (compiled)",
            sum(b for _, b in solvers.values()), "s"),
    ]  # fmt: skip
    print_table(table, title="two-track stop: the core against its own NLP")
    if args.out:
        with atomic_write(args.out) as f:
            json.dump(everything, f, indent=1)


if __name__ == "__main__":
    main()
