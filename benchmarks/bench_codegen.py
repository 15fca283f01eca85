"""Benchmark: the generated C code against CasADi's virtual machine.

For the tire function, the right-hand side with its Jacobian and one
fixed step: the cost per evaluation in CasADi's virtual machine (the
baseline, ``map`` over many points so that Python's call overhead is spread
out), the same through the compiled library (``casadi.external``, same
``map``) and a pure C loop (``bench.c``, -O2, 10^6 calls).  Then the
real-time factor (simulated s / wall s) of the 100 s hill maneuver at 1 kHz:
the compiled driver against the same fixed-step scheme in the VM, with IDAS
(variable step, not real-time capable) for context; the VM and IDAS are warmed
up once (their build is not timed) and, like the driver, timed best of k.  The ratio is the
speed-up over the baseline.  Everything runs in this process's machine.

Run: ``python benchmarks/bench_codegen.py`` (``--quick`` for shorter loops).
"""

from __future__ import annotations

import argparse
import subprocess
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np
from table import print_table, row

from tmeasy_sym.codegen.c_sources import BENCH_STATE, BENCH_TORQUES
from tmeasy_sym.codegen.fixed_step import simulate_fixed_step
from tmeasy_sym.codegen.generate import (
    build,
    codegen_functions,
    external_functions,
    generate,
    run_driver,
)
from tmeasy_sym.model.functions import car_vector, tire_vector
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.sim.hill import hill_scenario
from tmeasy_sym.sim.scenario import IntegratorOptions
from tmeasy_sym.sim.simulation import simulate

TARGET_RHS_JAC_NS, TARGET_REAL_TIME = 1000.0, 1000.0
LABELS = {"tmeasy_tire": "tire", "tmeasy_rhs_jac": "rhs + Jacobian", "tmeasy_step": "step"}


def bench_point(name, tire, car, alpha) -> list:
    """The inputs of ``bench.c`` for the function ``name``."""
    _, v, Omega, xe = BENCH_STATE
    if name == "tmeasy_tire":
        return [v, 0.0, Omega, car.m * car.g * np.cos(alpha), xe, 0.0, car.r, tire_vector(tire)]
    point = [np.array(BENCH_STATE), *BENCH_TORQUES, alpha, tire_vector(tire), car_vector(car)]
    return [*point, 1e-3] if name == "tmeasy_step" else point


def per_evaluation(F, point, n: int, repeats: int) -> float:
    """Seconds per evaluation of F, from ``F.map(n)`` on n perturbed copies.

    The inputs are converted to DM beforehand: converting NumPy arrays
    would cost more than the evaluations of the compiled code.
    """
    mapped = F.map(n)
    columns = [np.tile(np.atleast_1d(np.asarray(a, float))[:, None], (1, n)) for a in point]
    columns[0] = columns[0] * (1 + 1e-9 * np.arange(n))
    columns = [ca.DM(c) for c in columns]
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        mapped.call(columns)
        best = min(best, time.perf_counter() - start)
    return best / n


def c_loop(program: Path, n: int) -> dict[str, float]:
    """Nanoseconds per call from the C benchmark program."""
    done = subprocess.run([str(program), str(n)], capture_output=True, text=True, check=True)
    return {k[:-3]: float(v) for k, v in (line.split() for line in done.stdout.splitlines())}


def evaluation_rows(built, tire, car, alpha, quick: bool) -> list[dict]:
    """Cost per evaluation: VM (baseline), external() and the pure C loop."""
    n, repeats = (10_000, 2) if quick else (100_000, 5)
    vm, ext = codegen_functions(tire), external_functions(built["library"])
    loop = c_loop(built["bench"], 100_000 if quick else 1_000_000)
    rows = []
    for name, label in LABELS.items():
        point = bench_point(name, tire, car, alpha)
        base = 1e9 * per_evaluation(vm[name], point, n, repeats)
        compiled = {
            "external()": 1e9 * per_evaluation(ext[name], point, n, repeats),
            "C loop": loop[name],
        }
        for how, value in compiled.items():
            target = met = None
            if name == "tmeasy_rhs_jac":
                target, met = f"< {TARGET_RHS_JAC_NS:g} ns", value < TARGET_RHS_JAC_NS
            rows.append(row(f"{label}: {how}", value, "ns", base, base / value, target, met))
    return rows


def real_time_rows(built, tire, car, quick: bool) -> list[dict]:
    """Real-time factor of the hill maneuver at 1 kHz.

    Every side is timed by the same protocol: one warm-up call (which builds
    the VM's Functions and the IDAS integrators), then the best of k runs.
    """
    scenario = hill_scenario()
    k = 1 if quick else 5

    def best(run_once):
        run_once()  # warm-up: builds and caches
        return min(run_once() for _ in range(k))

    vm = best(lambda: simulate_fixed_step(scenario, tire=tire, car=car).stats["wall_time_s"])
    base = scenario.duration / vm
    summary = run_driver(built["driver"], repeats=k)
    value = summary["real_time_factor"]
    idas_options = IntegratorOptions(method="idas")
    idas = best(
        lambda: simulate(scenario, tire=tire, car=car, options=idas_options).stats["wall_time_s"]
    )
    idas_rtf = scenario.duration / idas
    target, met = f"> {TARGET_REAL_TIME:g}", value > TARGET_REAL_TIME
    return [
        row("hill 1 kHz: C driver, real-time factor", value, "-", base, value / base, target, met),
        row("hill 1 kHz: C driver, per step", summary["us_per_step"], "us", None, None),
        row("hill: IDAS (variable step), real-time factor", idas_rtf, "-", base, idas_rtf / base),
    ]


def run(quick: bool = False) -> list[dict]:
    """Rows {benchmark, value, unit, baseline, ratio, target, met}.

    The baseline is CasADi's virtual machine: ns per evaluation, or the
    real-time factor of the VM's fixed-step loop; ratio = speed-up over it.
    """
    tire, car = paper_tire(), paper_quarter_car()
    scenario = hill_scenario()
    with tempfile.TemporaryDirectory() as directory:
        built = build(generate(directory, tire=tire, car=car, scenario=scenario))
        return evaluation_rows(built, tire, car, scenario.alpha, quick) + real_time_rows(
            built, tire, car, quick
        )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    print_table(run(parser.parse_args().quick))
