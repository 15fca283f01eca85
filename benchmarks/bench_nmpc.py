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

``--fmu`` adds the rows of the NMPC as a co-simulation FMU (``tmeasy fmu
--model nmpc-abs``, :mod:`ocp.control.fmu`, built at the command's flags into
a temporary folder; its compile time is a row): FMPy drives it against the
same IDAS plant on the uniform stop beside the kernel-path step of
:func:`~ocp.control.run_abs` (its ``Controller``), both given the same
measured state at each sample (the plant takes the kernel path's command):
each sample's ``fmi2DoStep`` (FMPy's ctypes call included) and its set,
doStep and get are timed, the baseline of each row is the same statistic of
the kernel-path step over the same samples (timed just before), and the
largest difference of the two paths' commands is a row; a last pair of rows
times doStep alone, as the C step alone above (mid-stop, 3000 calls on one
input, the state of the instance carried on), against those rows.  The first sample
of either path also touches its work arrays for the first time: the max
after it is a row of its own.  ``--nodes N`` sets the horizon's nodes of
every row (default 10, the controller's default).

The process is pinned to one CPU (``--cpu N``, default the first it may run
on; ``--cpu -1`` leaves it to the scheduler), as a real-time task is: on this
2-core machine, quiet, each of three unpinned runs had one of the two stops'
medians at 221 to 225 us (the other 138 to 145 us), four pinned runs 141 to
159 us; the pinned CPU is printed with the figures.

Run: ``python benchmarks/bench_nmpc.py`` (``--quick``: the uniform stop only;
``--fmu``: the FMU's rows too).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
from table import print_table, row

from ocp.control import run_abs
from ocp.control.fmu import build_abs_fmu
from ocp.control.loop import HOLD_S, Controller
from ocp.control.options import EstimatorOptions, NmpcOptions
from ocp.control.plant import Plant
from ocp.problems.braking.problem import BrakingProblem, free_rolling_state
from ocp.problems.braking.road import mu_jump
from tmeasy_sym.params.sets import paper_quarter_car
from tmeasy_sym.params.tires import load_tire

MEDIAN_TARGET_US, MAX_TARGET_US = 200.0, 1000.0


def vm_median_us(tire, car, options: NmpcOptions, samples: int = 300) -> float:
    """Median [us] of the step in CasADi's VM along a replayed stop."""
    problem = BrakingProblem(v0=20.0, slope_deg=0.0, TBmax=2000.0)
    run = run_abs(problem, tire=tire, car=car, options=options, hold_s=0.0)
    law = Controller(problem, tire, car, options, EstimatorOptions(), 0.0, compiled=False)
    X = np.vstack([run.outputs[k] for k in ("x [m]", "v [m/s]")])
    omega = run.outputs["r*Omega [m/s]"] / car.r
    states = np.vstack([X, omega, run.outputs["xe [m]"]]).T
    times = []
    for y in states[:samples]:
        t0 = time.perf_counter_ns()
        law(y)
        times.append((time.perf_counter_ns() - t0) / 1e3)
    return float(np.median(times))


def kernel_alone_us(tire, car, options: NmpcOptions, repeats: int = 3000) -> tuple[float, float]:
    """(min, median) [us] of the compiled step called again and again on one sample's
    inputs (mid-stop, the slip at its bound): the kernel without the loop around it."""
    problem = BrakingProblem(v0=20.0, slope_deg=0.0, TBmax=2000.0)
    law = Controller(problem, tire, car, options, EstimatorOptions(), 0.0)
    run = run_abs(problem, tire=tire, car=car, options=options, hold_s=0.0)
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


def fmu_rows(tire, car, options: NmpcOptions, alone: tuple[float, float]) -> list[dict]:
    """The FMU's rows (module docstring): doStep per sample against the kernel path,
    both fed the same measured state at each sample of one stop (paired timings), and
    doStep alone against ``alone``, the (min, median) of :func:`kernel_alone_us`."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    problem = BrakingProblem(v0=20.0, slope_deg=0.0, TBmax=2000.0)
    law = Controller(problem, tire, car, options, EstimatorOptions(), 0.0)  # kernel path
    folder = Path(tempfile.mkdtemp(prefix="bench_nmpc_fmu_"))
    try:
        t0 = time.perf_counter()
        path = build_abs_fmu(folder / "abs.fmu", problem, tire, car, options)
        build_s = time.perf_counter() - t0
        description = read_model_description(str(path))
        vr = {v.name: v.valueReference for v in description.modelVariables}
        fmu = FMU2Slave(
            guid=description.guid,
            unzipDirectory=extract(str(path), str(folder / "unzipped")),
            modelIdentifier=description.coSimulation.modelIdentifier,
            instanceName="nmpc",
        )
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        plant = Plant(tire, car, problem.friction, problem.alpha, options.sample_s)
        x = free_rolling_state(problem, tire, car)
        inputs, command = [vr[n] for n in ("x", "v", "Omega", "xe")], [vr["TB_command"]]
        kernel_us, step_us, sample_us, difference, states = [], [], [], 0.0, []
        Ts, k, stop = options.sample_s, 0, None
        while stop is None or (k - stop) * Ts < HOLD_S:  # the loop's stop and hold
            t0 = time.perf_counter_ns()
            cap, _ = law(x)
            t1 = time.perf_counter_ns()
            fmu.setReal(inputs, list(x))
            t2 = time.perf_counter_ns()
            fmu.doStep(k * Ts, Ts)
            t3 = time.perf_counter_ns()
            cap_fmu = fmu.getReal(command)[0]
            t4 = time.perf_counter_ns()
            kernel_us.append((t1 - t0) / 1e3)
            step_us.append((t3 - t2) / 1e3)
            sample_us.append((t4 - t1) / 1e3)
            difference = max(difference, abs(cap_fmu - cap))
            states.append(x)
            x = plant.step(x, cap)
            k += 1
            if stop is None and x[1] <= 0.0:
                stop = k
        # doStep alone, as kernel_alone_us: mid-stop, 50 samples of warm start, 3000 calls
        fmu.reset()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.setReal(inputs, list(states[stop // 2]))
        for j in range(50):
            fmu.doStep(j * Ts, Ts)
        alone_us = []
        for j in range(50, 3050):
            t0 = time.perf_counter_ns()
            fmu.doStep(j * Ts, Ts)
            alone_us.append((time.perf_counter_ns() - t0) / 1e3)
        fmu.terminate()
        fmu.freeInstance()
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    kernel_us, step_us, sample_us = np.array(kernel_us), np.array(step_us), np.array(sample_us)
    n = step_us.size

    def stat(label, f, values, base, target=None):
        value = float(f(values))
        met = None if target is None else value <= target
        shown = None if target is None else f"<= {target:g} us"
        return row(f"FMU {label}", value, "us", float(f(base)), target=shown, met=met)

    first = int(np.argmax(step_us))
    return [
        row(f"FMU build (generated C, -O2 compile), N = {options.nodes}", build_s, "s"),
        stat(f"doStep: median ({n} samples, mu = 1)", np.median, step_us, kernel_us,
             MEDIAN_TARGET_US),
        stat(f"doStep: max (at sample {first})", np.max, step_us, kernel_us, MAX_TARGET_US),
        stat("doStep: max after the first sample", np.max, step_us[1:], kernel_us[1:],
             MAX_TARGET_US),
        stat("doStep: 99th percentile", lambda v: np.percentile(v, 99), step_us, kernel_us),
        stat("set + doStep + get: median", np.median, sample_us, kernel_us),
        stat("set + doStep + get: max", np.max, sample_us, kernel_us),
        row("FMU vs kernel path: largest command difference", difference, "N m"),
        row("FMU doStep alone, one input, 3000 calls: min", float(np.min(alone_us)), "us",
            alone[0]),
        row("FMU doStep alone, one input, 3000 calls: median", float(np.median(alone_us)),
            "us", alone[1], target=f"<= {MEDIAN_TARGET_US:g} us",
            met=float(np.median(alone_us)) <= MEDIAN_TARGET_US),
    ]  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--fmu", action="store_true", help="the FMU's rows too")
    parser.add_argument("--nodes", type=int, default=NmpcOptions().nodes)
    allowed = sorted(os.sched_getaffinity(0))
    parser.add_argument("--cpu", type=int, default=allowed[0], help="the CPU to pin to (-1: none)")
    args = parser.parse_args()
    if args.cpu >= 0:
        if args.cpu not in allowed:
            parser.error(f"--cpu {args.cpu}: must be -1 or one of {allowed}")
        os.sched_setaffinity(0, {args.cpu})
    options = dataclasses.replace(NmpcOptions(), nodes=args.nodes)
    tire, car = load_tire("paper"), paper_quarter_car()
    cases = [("uniform mu = 1", None)]
    if not args.quick:
        cases.append(("jump 1.0 -> 0.3 at 10 m", mu_jump("10:1.0,0.3", tire)))
    warm = BrakingProblem(v0=5.0, slope_deg=0.0, TBmax=2000.0)
    run_abs(warm, tire=tire, car=car, options=options)  # warm-up (and the compile)
    vm = vm_median_us(tire, car, options)
    rows = []
    for name, friction in cases:
        problem = BrakingProblem(v0=20.0, slope_deg=0.0, TBmax=2000.0, friction=friction)
        run = run_abs(problem, tire=tire, car=car, options=options)
        median, worst = float(np.median(run.step_us)), float(np.max(run.step_us))
        rows += [
            row(f"{name}: median step ({run.step_us.size} samples)", median, "us", vm,
                target=f"<= {MEDIAN_TARGET_US:g} us", met=median <= MEDIAN_TARGET_US),
            row(f"{name}: max step", worst, "us", target=f"<= {MAX_TARGET_US:g} us",
                met=worst <= MAX_TARGET_US),
            row(f"{name}: 99th percentile", float(np.percentile(run.step_us, 99)), "us"),
        ]  # fmt: skip
    best, median = kernel_alone_us(tire, car, options)
    rows += [
        row("the C step alone, one input, 3000 calls: min", best, "us"),
        row("the C step alone, one input, 3000 calls: median", median, "us",
            target=f"<= {MEDIAN_TARGET_US:g} us", met=median <= MEDIAN_TARGET_US),
    ]  # fmt: skip
    print_table(rows, title="NMPC per-sample work (baseline: the same Function in CasADi's VM)")
    if args.fmu:
        title = "NMPC as a co-simulation FMU (baseline: the kernel-path step, the same stop)"
        rows = fmu_rows(tire, car, options, (best, median))
        print_table(rows, title=f"{title}, N = {options.nodes}")
    pinned = f"pinned to CPU {args.cpu}" if args.cpu >= 0 else "not pinned"
    print(f"load average (1, 5, 15 min): {', '.join(f'{x:.2f}' for x in os.getloadavg())};",
          pinned)  # fmt: skip


if __name__ == "__main__":
    main()
