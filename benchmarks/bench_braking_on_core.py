"""Benchmark: the quarter car's stop on the core (ocp.problems.braking.on_core) against its NLP.

Run: ``python benchmarks/bench_braking_on_core.py [--tires paper,chrono]
[--speeds 1,5,20,40,60] [--out rows.json]``.

Over the envelope's grid (:mod:`ocp.problems.braking.envelope`: v0, slope,
road mu, TBmax, rate limit; the paper tire and Chrono's hmmwv set), each
case the physics allows (:func:`~ocp.problems.braking.problem.check_can_stop`;
the refused ones are counted apart) is solved once on the default mesh
(N = 60) from the slip controller's start (the linear one where the
controller's car does not stop, as the search does) by both:

- the baseline: :class:`~ocp.problems.braking.solve.BrakingSolver` (the
  braking's own structured NLP, built once per tire structure and rate
  limit, its kernels compiled);
- ours: :func:`~ocp.problems.braking.on_core.braking_ocp` solved by
  :class:`ocp.core.CoreSolver` (the core's transcription, its kernels
  compiled), built once per tire and rate limit too: every case is a new
  parameter vector P of the one NLP.  The build times are printed apart.

Printed per tire: the cases where both succeed and their distances agree
within 1e-6 relative, where the core's is shorter or longer by more, where
only one succeeds; iterations and IPOPT time (median, p90) of each, and the
ratio of the medians.  This is one solve, not the search
(:func:`~ocp.problems.braking.robust.solve_braking`, which tries further
starts and meshes): the measure of whether the search can move onto the
core.  No target: it is a step of issue 24's move.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
from table import print_table, row

from ocp.core import CoreSolver, SolverOptions
from ocp.problems.braking.envelope import grid, with_mu
from ocp.problems.braking.on_core import braking_ocp, core_guess, core_transcription
from ocp.problems.braking.problem import CannotStopError, check_can_stop, parameter_vector
from ocp.problems.braking.solve import BrakingSolver
from tmeasy_sym.errors import SimulationError
from tmeasy_sym.files import atomic_write
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.params.tires import load_tire

#: Relative difference within which two distances count as equal.
EQUAL = 1e-6


def compare(case, tire, car, solvers: dict) -> dict:
    """One case by both formulations (a dict of figures; ``refused`` where it cannot stop)."""
    problem, tire = case.problem, with_mu(tire, case.mu)
    out = {"case": case.label, "tire": case.tire}
    try:
        check_can_stop(problem, tire, car)
    except CannotStopError as err:
        return {**out, "refused": err.limit}
    key = (case.tire, problem.rate_limited)
    if key not in solvers:  # one of each per tire structure and rate limit, as the search has
        started = time.perf_counter()
        own = BrakingSolver(tire, rate_limited=problem.rate_limited)
        middle = time.perf_counter()
        core = CoreSolver(braking_ocp(problem, tire, car), core_transcription(), SolverOptions())
        solvers[key] = (own, core, middle - started, time.perf_counter() - middle)
    own, core, *_ = solvers[key]
    kind = "slip_controller"
    try:
        r = own.solve(problem, tire=tire, car=car, guess=kind)
    except SimulationError:  # the controller's car did not stop: the linear start, as the search
        kind = "linear"
        r = own.solve(problem, tire=tire, car=car, guess=kind)
    P = parameter_vector(problem, tire, car)
    sol = core.solve(core_guess(problem, tire, car, kind), P=P)
    return {
        **out,
        "start": kind,
        "braking": {"success": bool(r.success), "status": r.status, "iterations": r.iterations,
                    "solve_s": r.solve_time_s, "distance_m": r.stopping_distance_m},
        "core": {"success": bool(sol.success), "status": sol.status, "iterations": sol.iterations,
                 "solve_s": sol.solve_time_s, "distance_m": float(sol.state("x")[-1])},
    }  # fmt: skip


def _q(values) -> tuple[float, float]:
    return float(np.median(values)), float(np.percentile(values, 90))


def summary(rows: list[dict]) -> list[dict]:
    """Table rows per tire (module docstring)."""
    out = []
    for tire in sorted({r["tire"] for r in rows}):
        mine = [r for r in rows if r["tire"] == tire]
        refused = sum("refused" in r for r in mine)
        run = [r for r in mine if "refused" not in r]
        both = [r for r in run if r["braking"]["success"] and r["core"]["success"]]
        rel = [r["core"]["distance_m"] / r["braking"]["distance_m"] - 1.0 for r in both]
        equal = sum(abs(e) <= EQUAL for e in rel)
        shorter = sum(e < -EQUAL for e in rel)
        longer = [r["case"] for r, e in zip(both, rel, strict=True) if e > EQUAL]
        only_b = [r["case"] for r in run if r["braking"]["success"] and not r["core"]["success"]]
        only_c = [r["case"] for r in run if r["core"]["success"] and not r["braking"]["success"]]
        label = f"{tire}: {len(run)} cases ({refused} refused)"
        out += [
            row(f"{label}: both solved, equal within {EQUAL:g}", equal, "cases"),
            row(f"{tire}: core shorter by more", shorter, "cases"),
            row(f"{tire}: core longer by more", len(longer), "cases"),
            row(f"{tire}: only the braking's NLP solved", len(only_b), "cases"),
            row(f"{tire}: only the core solved", len(only_c), "cases"),
        ]
        if both:
            it_b, it_c = (_q([r[k]["iterations"] for r in both]) for k in ("braking", "core"))
            t_b, t_c = (_q([r[k]["solve_s"] for r in both]) for k in ("braking", "core"))
            worst = max(rel, key=abs)
            out += [
                row(f"{tire}: iterations, median (p90 {it_c[1]:g} vs {it_b[1]:g})", it_c[0], "it",
                    it_b[0], it_b[0] / it_c[0]),
                row(f"{tire}: IPOPT s, median (p90 {t_c[1]:.3f} vs {t_b[1]:.3f})", t_c[0], "s",
                    t_b[0]),
                row(f"{tire}: largest relative difference", worst, "-"),
            ]  # fmt: skip
        for name, cases in (("longer", longer), ("braking only", only_b), ("core only", only_c)):
            if cases:
                print(f"{tire} {name}: {', '.join(cases)}")
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tires", default="paper,chrono", help="of paper, chrono (hmmwv)")
    parser.add_argument("--speeds", default=None, help="comma-separated v0 (default the grid's)")
    parser.add_argument("--out", default=None, help="write the rows as JSON")
    args = parser.parse_args()
    sets = {"paper": paper_tire(), "chrono": load_tire("hmmwv")}
    names = [n for n in args.tires.split(",") if n]
    speeds = None if args.speeds is None else {float(v) for v in args.speeds.split(",")}
    car = paper_quarter_car()
    cases = [c for c in grid(tuple(names)) if speeds is None or c.problem.v0 in speeds]
    solvers: dict = {}
    rows = []
    started = time.perf_counter()
    for i, case in enumerate(cases):
        rows.append(compare(case, sets[case.tire], car, solvers))
        if (i + 1) % 20 == 0:
            print(
                f"  {i + 1}/{len(cases)} cases, {time.perf_counter() - started:.0f} s", flush=True
            )
    if args.out:
        with atomic_write(args.out) as f:
            json.dump(rows, f, indent=1, default=str)
    builds = [
        row(f"{tire} {'rate limit' if rated else 'no rate limit'}: build s", core_s, "s", own_s)
        for (tire, rated), (_, _, own_s, core_s) in solvers.items()
    ]
    title = "braking on the core vs its own NLP (one solve, N = 60)"
    print_table(summary(rows) + builds, title=title)
    print(f"{len(cases)} cases in {time.perf_counter() - started:.0f} s")


if __name__ == "__main__":
    main()
