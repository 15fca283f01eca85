"""Benchmark: batched tire evaluations per second (tm.steady_forces, tm.tire_forces).

Baseline: a Python loop of single calls of the CasADi Function (over the
physical slips for the steady-state forces; what a
fitting loop does without batching), on fewer points and scaled to a rate.
Contenders through the public calls (input checks included), one process,
one run: ``Function.map`` serial and with 2 threads, and the compiled C loop
(``backend="c"``, OpenMP) on 1 and 2 threads.  Each rate is the best of k
calls (k = 5, 2 with ``--quick``); the ratio is against the loop.  Target
(issue 13): at least 20 million tire evaluations per second in C on this
machine (2 cores), on the steady-state forces of the paper tire.

Run: ``python benchmarks/bench_batch.py`` (``--quick``: fewer points).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from table import print_table, row

import tmeasy_sym as tm
from tmeasy_sym.codegen.generate import find_compiler
from tmeasy_sym.model.batch import physical_steady_force_function
from tmeasy_sym.model.functions import tire_function, tire_vector

TARGET_RATE = 20e6
#: Repetitions and points of the loop, the maps and the C loop (full run).
SIZES = (5, 10_000, 200_000, 2_000_000)


def steady_points(tire, n: int) -> list[np.ndarray]:
    rng = np.random.default_rng(1)
    return [rng.normal(0, 0.3, n), rng.normal(0, 0.3, n), rng.uniform(0.2, 2, n) * tire.FzN]


def tire_points(tire, n: int) -> list[np.ndarray]:
    rng = np.random.default_rng(2)
    return [
        rng.normal(0, 8, n),
        rng.normal(0, 1, n),
        rng.normal(0, 25, n),
        rng.uniform(0.2, 2, n) * tire.FzN,
        rng.normal(0, 2e-3, n),
        rng.normal(0, 2e-3, n),
        np.full(n, 0.45),
    ]


def rate(k: int, n: int, fn) -> float:
    """Evaluations per second: n over the fastest of k calls of ``fn``."""
    best = np.inf
    for _ in range(k):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return n / best


def loop_rate(F, points, p, n: int) -> float:
    """Single calls of ``F`` from Python, one per point (the baseline)."""
    start = time.perf_counter()
    for i in range(n):
        F(*(a[i] for a in points), p)
    return n / (time.perf_counter() - start)


def case_rows(name, F, call, points_of, tire, quick: bool) -> list[dict]:
    k, n_loop, n_map, n_c = (2, 2_000, 50_000, 500_000) if quick else SIZES
    base = loop_rate(F, points_of(tire, n_loop), tire_vector(tire), n_loop)
    rows = [row(f"{name}: Python loop of single calls", base, "1/s", base, 1.0)]
    contenders = [("map", "Function.map, serial", 1, n_map)]
    contenders += [("thread", "Function.map, 2 threads", 2, n_map)]
    if find_compiler() is not None:
        contenders += [("c", "compiled C, 1 thread", 1, n_c)]
        contenders += [("c", "compiled C, 2 threads", 2, n_c)]
    else:
        print(f"[batch: no C compiler, {name}: the compiled rows are skipped]")
    for backend, label, threads, n in contenders:
        points = points_of(tire, n)
        call(*points, tire=tire, backend=backend, threads=threads)  # builds (compiles) and warms
        value = rate(
            k, n, lambda p=points, b=backend, t=threads: call(*p, tire=tire, backend=b, threads=t)
        )
        target = met = None
        if backend == "c" and name.startswith("steady forces, paper"):
            target, met = f">= {TARGET_RATE:.0e} /s", value >= TARGET_RATE
        rows.append(row(f"{name}: {label}", value, "1/s", base, value / base, target, met))
    return rows


def run(quick: bool = False) -> list[dict]:
    """Rows {benchmark, value, unit, baseline, ratio, target, met}."""
    paper, hmmwv = tm.load_tire("paper"), tm.load_tire("hmmwv")
    rows = []
    for label, tire in (("paper", paper), ("hmmwv", hmmwv)):
        F, name = physical_steady_force_function(tire), f"steady forces, {label}"
        rows += case_rows(name, F, tm.steady_forces, steady_points, tire, quick)
    F = tire_function(hmmwv)
    rows += case_rows("dynamic tire, hmmwv", F, tm.tire_forces, tire_points, hmmwv, quick)
    return rows


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    print_table(run(parser.parse_args().quick))
