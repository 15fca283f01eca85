"""Benchmark: the fixed-step C step near its limit, against IDAS, and the FMUs.

For each fixed-step scheme (and -O2 / -O3): the C cost of one step and of
one right-hand side with its Jacobian in the same C loop (``bench.c``; the
prepared Functions of :mod:`tmeasy_sym.codegen.hoist`, their baseline column
the plain ones that work on every fixed value at each call; the step taken
one after another as a simulation takes it, and in independent calls), the
real-time factor of the compiled 1 kHz driver on the paper's 100 s hill, the
same maneuver integrated by IDAS (``tm.simulate``, integrators built
beforehand, integration time only, 1 ms output grid) and the largest
position difference to it.  Targets (issue 13): step <= 2x rhs+Jacobian,
real-time factor >= 10,000 and >= 2x IDAS's.

Then the FMUs of ``tmeasy fmu`` under FMPy: one co-simulation doStep of
1 ms from Python (this INCLUDES FMPy's ctypes overhead, about all of it),
and one doStep of 0.1 s (100 internal steps, so the overhead is spread out:
close to the C step); the fastest of repeated blocks, the machine being
shared.  All in one process and one run.

Run: ``python benchmarks/bench_realtime.py`` (``--quick``: -O2 only, shorter loops).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from table import print_table, row

from tmeasy_sym.codegen.fixed_step import StepOptions
from tmeasy_sym.codegen.generate import build, generate, optimization_flags
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.params.sets.rill_hirschberg_2009_vertical import car as vertical_car
from tmeasy_sym.params.sets.rill_hirschberg_2009_vertical import tire as vertical_tire
from tmeasy_sym.sim.hill import hill_scenario
from tmeasy_sym.sim.measure import realtime_figures

SCHEMES = (
    StepOptions(scheme="linear_trapezoidal"),
    StepOptions(scheme="ros2"),
    StepOptions(scheme="trapezoidal", newton_iterations=2),
    StepOptions(scheme="explicit_euler"),
    StepOptions(scheme="heun"),
    StepOptions(scheme="explicit_rk4"),
)
TARGET_STEP_RATIO, TARGET_RTF, TARGET_IDAS_RATIO = 2.0, 10_000.0, 2.0


def label(options: StepOptions) -> str:
    if not options.iterates:
        return options.scheme
    return f"{options.scheme} ({options.newton_iterations} Newton)"


def scheme_rows(directory: Path, options: StepOptions, level: str, quick: bool) -> list[dict]:
    """Step cost, real-time factors and accuracy of one scheme at one -O level ("O2", "O3")."""
    tire, car, scenario = paper_tire(), paper_quarter_car(), hill_scenario()
    code = generate(directory, tire=tire, car=car, scenario=scenario, options=options)
    built = build(code, flags=optimization_flags(level))
    f = realtime_figures(
        code,
        built,
        tire=tire,
        car=car,
        scenario=scenario,
        repeats=2 if quick else 5,
        calls=200_000 if quick else 2_000_000,
    )
    name = f"{label(options)} -{level}"
    ratio, error = f["step_to_rhs_jacobian"], f["max_position_error_m"]
    rtf, idas = f["real_time_factor"], f["idas_real_time_factor"]
    targets = {"step": f"<= {TARGET_STEP_RATIO:g}x", "rtf": f">= {TARGET_RTF:g}"}
    targets["idas"] = f">= {TARGET_IDAS_RATIO:g}x"
    return [
        row(f"{name}: step (C loop, one after another)", f["ns_per_step"], "ns",
            f["plain_ns_per_step"], f["ns_per_step"] / f["plain_ns_per_step"]),
        row(f"{name}: step (C loop, independent calls)", f["independent_ns_per_step"], "ns"),
        row(f"{name}: rhs + Jacobian (C loop)", f["rhs_jacobian_ns"], "ns",
            f["plain_rhs_jacobian_ns"], f["rhs_jacobian_ns"] / f["plain_rhs_jacobian_ns"]),
        row(f"{name}: step / (rhs + Jacobian)", ratio, "x", target=targets["step"],
            met=ratio <= TARGET_STEP_RATIO),
        row(f"{name}: driver per step", f["driver_ns_per_step"], "ns"),
        row(f"{name}: real-time factor 1 kHz", rtf, "-", idas, rtf / idas, targets["rtf"],
            rtf >= TARGET_RTF),
        row(f"{name}: real-time factor over CPU time", f["cpu_real_time_factor"], "-"),
        row(f"{name}: real-time factor vs IDAS", rtf / idas, "x", target=targets["idas"],
            met=rtf / idas >= TARGET_IDAS_RATIO),
        row(f"{name}: max |x - x_IDAS|", error, "m", target="<= 1e-4 m", met=error <= 1e-4),
        row("IDAS hill: real-time factor (integration only)", idas, "-"),
    ]  # fmt: skip


def fmu_step_seconds(path: Path, communication_step: float, steps: int, repeats: int) -> float:
    """Wall time per doStep of ``communication_step`` [s] through FMPy's FMU2Slave.

    The fastest of ``repeats`` blocks of ``steps`` doSteps (the machine is shared).
    """
    import fmpy
    from fmpy.fmi2 import FMU2Slave

    description = fmpy.read_model_description(str(path))
    fmu = FMU2Slave(
        guid=description.guid,
        unzipDirectory=fmpy.extract(str(path), unzipdir=str(path.with_suffix(""))),
        modelIdentifier=description.coSimulation.modelIdentifier,
        instanceName="bench",
    )
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    t, wall = 0.0, float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(steps):
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=communication_step)
            t += communication_step
        wall = min(wall, (time.perf_counter() - start) / steps)
    fmu.terminate()
    fmu.freeInstance()
    return wall


def fmu_rows(directory: Path, quick: bool) -> list[dict]:
    """Co-simulation step cost of the FMUs under FMPy."""
    from tmeasy_sym.fmu import build_fmu, quarter_car_model, tire_model, vertical_car_model

    models = {
        "quarter car": quarter_car_model(paper_tire(), paper_quarter_car()),
        "tire": tire_model(paper_tire()),
        "vertical car": vertical_car_model(vertical_tire(), vertical_car()),
    }
    rows = []
    for name, model in models.items():
        path = build_fmu(directory / f"{model.identifier}.fmu", model)
        repeats = 5 if quick else 20
        one = fmu_step_seconds(path, 1e-3, 1000, repeats)
        many = fmu_step_seconds(path, 0.1, 1, repeats) / 100
        rows.append(
            row(
                f"FMU {name}: doStep 1 ms under FMPy (with its overhead)",
                1e9 * one,
                "ns",
                None,
                None,
            )
        )
        rows.append(
            row(
                f"FMU {name}: per internal step (doStep 0.1 s = 100 steps)",
                1e9 * many,
                "ns",
                1e9 * one,
                one / many,
            )
        )
    return rows


def run(quick: bool = False) -> list[dict]:
    """Rows {benchmark, value, unit, baseline, ratio, target, met}."""
    rows = []
    levels = ("O2",) if quick else ("O2", "O3")
    with tempfile.TemporaryDirectory() as tmp:
        for options in SCHEMES:
            for level in levels:
                directory = Path(tmp) / f"{options.scheme}-{level}"
                rows += scheme_rows(directory, options, level, quick)
        try:
            rows += fmu_rows(Path(tmp), quick)
        except ImportError:
            rows.append(row("FMU rows skipped: pip install fmpy", float("nan"), "-"))
    return rows


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    print_table(run(parser.parse_args().quick))
