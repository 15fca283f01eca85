"""Benchmark: the NMPC's per-sample work (estimator + real-time iteration), plant excluded.

The closed loop of ``tmeasy abs`` (:func:`ocp.control.run_abs`) on the paper
tire from 20 m/s, flat: uniform mu = 1 and the 1.0 -> 0.3 jump at 10 m.
Each sample's controller work (the generated C through ctypes, the copies
in and out included) is timed with ``perf_counter_ns``; the median and
the largest over the stop and its hold are reported.  Baseline: the same
Function in CasADi's VM, on the first 300 samples of the uniform stop.
A last pair of rows times the C step alone, called again and again on one
sample's inputs (ctypes only): its minimum is the kernel's cost without the
scheduler.  Targets (issue 27): median <= 200 us, max <= 1 ms.  On a shared machine
the max is the scheduler's as much as the kernel's: the machine's load
(``uptime``) is printed with the figures.

Run: ``python benchmarks/bench_nmpc.py`` (``--quick``: the uniform stop only).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
from table import print_table, row

from ocp.control import run_abs
from ocp.control.loop import Controller
from ocp.control.options import EstimatorOptions, NmpcOptions
from ocp.problem import BrakingProblem
from ocp.road import mu_jump
from tmeasy_sym.params.sets import paper_quarter_car
from tmeasy_sym.params.tires import load_tire

MEDIAN_TARGET_US, MAX_TARGET_US = 200.0, 1000.0


def vm_median_us(tire, car, samples: int = 300) -> float:
    """Median [us] of the step in CasADi's VM along a replayed stop."""
    problem = BrakingProblem(v0=20.0, slope_deg=0.0, TBmax=2000.0)
    run = run_abs(problem, tire=tire, car=car, hold_s=0.0)
    law = Controller(problem, tire, car, NmpcOptions(), EstimatorOptions(), 0.0, compiled=False)
    X = np.vstack([run.outputs[k] for k in ("x [m]", "v [m/s]")])
    omega = run.outputs["r*Omega [m/s]"] / car.r
    states = np.vstack([X, omega, run.outputs["xe [m]"]]).T
    times = []
    for y in states[:samples]:
        t0 = time.perf_counter_ns()
        law(y)
        times.append((time.perf_counter_ns() - t0) / 1e3)
    return float(np.median(times))


def kernel_alone_us(tire, car, repeats: int = 3000) -> tuple[float, float]:
    """(min, median) [us] of the compiled step called again and again on one sample's
    inputs (mid-stop, the slip at its bound): the kernel without the loop around it."""
    problem = BrakingProblem(v0=20.0, slope_deg=0.0, TBmax=2000.0)
    law = Controller(problem, tire, car, NmpcOptions(), EstimatorOptions(), 0.0)
    run = run_abs(problem, tire=tire, car=car, hold_s=0.0)
    k = run.t.size // 2
    y = np.array([run.outputs[key][k] for key in ("x [m]", "v [m/s]", "r*Omega [m/s]", "xe [m]")])
    y[2] /= car.r
    for _ in range(50):  # a warm start on this state
        law(y)
    step = law.step
    step.load(y, law.capacity, law.z, law.P, law.u, law.par)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter_ns()
        step.run()
        times.append((time.perf_counter_ns() - t0) / 1e3)
    return float(np.min(times)), float(np.median(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    tire, car = load_tire("paper"), paper_quarter_car()
    cases = [("uniform mu = 1", None)]
    if not args.quick:
        cases.append(("jump 1.0 -> 0.3 at 10 m", mu_jump("10:1.0,0.3", tire)))
    run_abs(BrakingProblem(v0=5.0, slope_deg=0.0, TBmax=2000.0), tire=tire, car=car)  # warm-up
    vm = vm_median_us(tire, car)
    rows = []
    for name, friction in cases:
        problem = BrakingProblem(v0=20.0, slope_deg=0.0, TBmax=2000.0, friction=friction)
        run = run_abs(problem, tire=tire, car=car)
        median, worst = float(np.median(run.step_us)), float(np.max(run.step_us))
        rows += [
            row(f"{name}: median step ({run.step_us.size} samples)", median, "us", vm,
                target=f"<= {MEDIAN_TARGET_US:g} us", met=median <= MEDIAN_TARGET_US),
            row(f"{name}: max step", worst, "us", target=f"<= {MAX_TARGET_US:g} us",
                met=worst <= MAX_TARGET_US),
            row(f"{name}: 99th percentile", float(np.percentile(run.step_us, 99)), "us"),
        ]  # fmt: skip
    best, median = kernel_alone_us(tire, car)
    rows += [
        row("the C step alone, one input, 3000 calls: min", best, "us"),
        row("the C step alone, one input, 3000 calls: median", median, "us",
            target=f"<= {MEDIAN_TARGET_US:g} us", met=median <= MEDIAN_TARGET_US),
    ]  # fmt: skip
    print_table(rows, title="NMPC per-sample work (baseline: the same Function in CasADi's VM)")
    print(f"load average (1, 5, 15 min): {', '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
