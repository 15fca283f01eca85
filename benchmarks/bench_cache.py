"""Benchmark: the bounded cache keeps memory flat; locks versus per-thread instances.

Run: ``python benchmarks/bench_cache.py [--solves 60] [--nodes 60] [--calls 16]``.

1. **Memory.**  ``--solves`` braking OCP solves (:func:`ocp.problems.braking.solve.solve_mesh`),
   each with a tire of its own structure (shape, load dependence, lateral
   data, eps_v and eps_s vary), so every solve builds a new IPOPT solver,
   torque Function, free-rolling rootfinder and slip-controller integrator.
   RSS (VmRSS of /proc/self/status) is printed after every 10 solves, as it is
   and after glibc's ``malloc_trim(0)`` (memory freed with the evicted
   solvers but kept by the allocator does not count there); once
   the caches are full (:data:`tmeasy_sym.cache.DEFAULT_SIZE` structures) it
   must stay flat: the ratio RSS(last)/RSS(at full) is the figure.
   ``--maxsize`` sets every cache's bound first (e.g. 1000 to see the growth
   without a bound).
2. **Threads.**  ``--calls`` hill simulations (two tire structures), serial
   and from 4 threads: (a) the shipped policy, one cached integrator per
   structure held under :func:`tmeasy_sym.cache.call_lock`; (b) per-thread
   instances (a thread-local cache, no lock), built on each thread's first
   call.  Ratios are against the serial run in the same process.
"""

from __future__ import annotations

import argparse
import contextlib
import ctypes
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace

from table import print_table, row

import tmeasy_sym.sim.simulation as simulation
from ocp.core.options import TranscriptionOptions
from ocp.problems.braking.problem import BrakingProblem
from ocp.problems.braking.solve import solve_mesh
from tmeasy_sym.cache import _REGISTRY as REGISTRY
from tmeasy_sym.cache import DEFAULT_SIZE, cache_info, clear_caches
from tmeasy_sym.params.parameters import TireParameters
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.sim.hill import hill_scenario


def trim() -> None:
    """Hand memory the allocator keeps after frees back to the system (glibc only)."""
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL("libc.so.6").malloc_trim(0)


def rss_mb() -> float:
    """Resident set size of this process [MB] (VmRSS)."""
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    raise RuntimeError("no VmRSS in /proc/self/status")


def lateral_load_tire() -> TireParameters:
    """A load-dependent tire with lateral data (Chrono HMMWV-like values), r0 = 0.3 m."""
    p = paper_tire()
    return replace(
        p,
        name="lateral, load-dependent",
        **{f"{n}_2": 1.8 * getattr(p, n) for n in ("dFx0", "FxM", "FxS")},
        sxM_2=0.12,
        sxS_2=0.45,
        dFy0=80_000.0,
        FyM=3000.0,
        syM=0.15,
        FyS=2900.0,
        syS=0.5,
        dFy0_2=144_000.0,
        FyM_2=5400.0,
        syM_2=0.17,
        FyS_2=5200.0,
        syS_2=0.55,
    )


def distinct_tires(n: int) -> list[TireParameters]:
    """``n`` tires with pairwise different structures."""
    bases = [paper_tire(), lateral_load_tire()]
    tires = []
    for k in range(n):
        base = bases[k % 2]
        tires.append(
            replace(
                base,
                shape=("cubic", "parabolic")[(k // 2) % 2],
                eps_v=1e-3 * (1.0 + 0.01 * k),
                eps_s=1e-4 * (1.0 + 0.005 * (k % 7)),
            )
        )
    return tires


def memory(solves: int, nodes: int) -> list[dict]:
    car = paper_quarter_car()
    problem = BrakingProblem(v0=20.0, slope_deg=0.0)
    transcription = TranscriptionOptions(nodes=nodes)
    rows, marks = [], {}
    full = DEFAULT_SIZE + 4  # a few solves after the caches filled
    start = time.perf_counter()
    for k, tire in enumerate(distinct_tires(solves), start=1):
        solve_mesh(problem, tire=tire, car=car, transcription=transcription)
        if k % 10 == 0 or k == full:
            raw = rss_mb()
            trim()
            marks[k] = rss_mb()
            took = time.perf_counter() - start
            print(f"  after {k:3d} solves: RSS {raw:7.1f} MB, trimmed {marks[k]:7.1f} MB", end="")
            print(f" ({took:.0f} s)")
    for k, value in sorted(marks.items()):
        rows.append(row(f"RSS after {k} distinct-structure OCP solves, trimmed", value, "MB"))
    last = max(marks)
    if full in marks and last > full:
        ratio = marks[last] / marks[full]
        rows.append(
            row(
                f"RSS({last}) / RSS({full}), caches full at {DEFAULT_SIZE}",
                ratio,
                "-",
                target="<= 1.10",
                met=ratio <= 1.10,
            )
        )
    for info in cache_info():
        if info.size:
            print(f"  {info.name:50s} {info.size:3d} / {info.maxsize}")
    return rows


def _hill_jobs(calls: int):
    car = paper_quarter_car()
    tires = [paper_tire(), lateral_load_tire()]
    scenario = hill_scenario()
    return [
        (lambda tire=tires[k % 2]: simulation.simulate(scenario, tire=tire, car=car))
        for k in range(calls)
    ]


def _timed(jobs, threads: int) -> float:
    start = time.perf_counter()
    if threads == 1:
        for job in jobs:
            job()
    else:
        with ThreadPoolExecutor(max_workers=threads) as pool:
            list(pool.map(lambda job: job(), jobs))
    return time.perf_counter() - start


@contextlib.contextmanager
def per_thread_instances():
    """Give every thread its own integrators (thread-local cache) and no call lock."""
    build = simulation.car_phase_integrator.build
    local = threading.local()

    def per_thread(F, n, options, max_tau=None):
        cache = local.__dict__.setdefault("integrators", {})
        key = (F, n, options, max_tau)
        if key not in cache:
            cache[key] = build(F, n, options, max_tau)
        return cache[key]

    saved = simulation.car_phase_integrator, simulation.call_lock
    simulation.car_phase_integrator = per_thread
    simulation.call_lock = lambda obj: contextlib.nullcontext()
    try:
        yield
    finally:
        simulation.car_phase_integrator, simulation.call_lock = saved


def threads(calls: int) -> list[dict]:
    jobs = _hill_jobs(calls)
    _timed(jobs[:2], 1)  # build the two structures' Functions and integrators
    serial = _timed(jobs, 1)
    locked = _timed(jobs, 4)
    with per_thread_instances():
        per_thread_first = _timed(jobs, 4)  # includes each thread's integrator builds
        per_thread_warm = _timed(jobs, 4)
    label = f"{calls} hill simulations (2 structures)"
    return [
        row(f"{label}, serial", serial, "s"),
        row(f"{label}, 4 threads, shared + call_lock", locked, "s", baseline=serial),
        row(f"{label}, 4 threads, per-thread, 1st run", per_thread_first, "s", baseline=serial),
        row(f"{label}, 4 threads, per-thread, warm", per_thread_warm, "s", baseline=serial),
    ]


def run(quick: bool) -> list[dict]:
    """Rows for ``run_all.py`` (quick: 24 solves at N = 30, 8 simulations)."""
    rows = threads(8 if quick else 16)
    clear_caches()
    return rows + memory(24 if quick else 60, 30 if quick else 60)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--solves", type=int, default=60)
    parser.add_argument("--nodes", type=int, default=60)
    parser.add_argument("--calls", type=int, default=16)
    parser.add_argument("--maxsize", type=int, default=None, help="bound of every cache")
    args = parser.parse_args()
    if args.maxsize is not None:
        for cache in REGISTRY:
            cache.maxsize = args.maxsize
    print_table(threads(args.calls), title="threads (ratio = serial / this)")
    clear_caches()
    print("\n== memory")
    print_table(memory(args.solves, args.nodes), title="memory over distinct-structure solves")


if __name__ == "__main__":
    main()
