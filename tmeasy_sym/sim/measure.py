"""Real-time figures of the compiled fixed-step code against IDAS, in one run.

:func:`realtime_figures` times the compiled functions (``bench.c``), runs the
compiled driver over its scenario, integrates the same scenario with IDAS
(:func:`~tmeasy_sym.sim.simulation.simulate`, its integrators built by a
first call so that only the integration is timed) and compares the two
trajectories.  ``tmeasy codegen --run`` and ``benchmarks/bench_realtime.py``
report these figures.
"""

from __future__ import annotations

import subprocess
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..codegen.generate import GeneratedCode, read_driver_csv, run_driver
from ..errors import SimulationError
from ..params.parameters import QuarterCarParameters, TireParameters
from .scenario import IntegratorOptions, Scenario
from .simulation import simulate


def run_bench(program: str | Path, calls: int = 1_000_000) -> dict[str, float]:
    """Nanoseconds per call of the generated functions from ``tmeasy_bench``.

    Returns ``{"tmeasy_tire": ns, "tmeasy_rhs_jac": ns, "tmeasy_step": ns,
    "tmeasy_rhs_jac_prepared": ns, "tmeasy_step_prepared": ns,
    "tmeasy_step_chained": ns, "tmeasy_step_prepared_chained": ns}`` (each
    the best of three loops of ``calls`` calls; the prepared ones with their
    fixed part computed before the loop; the chained ones each step from the
    last one's result, the others independent calls).
    """
    done = subprocess.run(
        [str(Path(program).resolve()), str(int(calls))], capture_output=True, text=True
    )
    if done.returncode != 0:
        raise SimulationError(f"the benchmark failed ({done.returncode}): {done.stderr.strip()}")
    return {k.removesuffix("_ns"): float(v) for k, v in map(str.split, done.stdout.splitlines())}


def idas_run(scenario: Scenario, tire: TireParameters, car: QuarterCarParameters, repeats: int):
    """IDAS on ``scenario``: the result and its fastest integration wall time [s].

    A first call builds (and caches) the integrators; ``repeats`` timed calls
    follow.  IDAS is asked for by name (``simulate``'s default may be RODAS).
    """
    options = IntegratorOptions(method="idas")
    result = simulate(scenario, tire=tire, car=car, options=options)
    wall = min(
        simulate(scenario, tire=tire, car=car, options=options).stats["wall_time_s"]
        for _ in range(repeats)
    )
    return result, wall


def realtime_figures(
    code: GeneratedCode,
    built: dict[str, Path],
    *,
    tire: TireParameters,
    car: QuarterCarParameters,
    scenario: Scenario,
    repeats: int = 3,
    calls: int = 1_000_000,
) -> dict:
    """The figures of ``tmeasy codegen --run --json``.

    Returns
    -------
    dict with ``ns_per_step`` (``tmeasy_step_prepared``, the step the driver
    takes, steps one after another as in a simulation) and ``rhs_jacobian_ns``
    (``tmeasy_rhs_jac_prepared``, the right-hand side with its Jacobian
    treated alike, independent calls), both from the C benchmark loop [ns],
    ``step_to_rhs_jacobian`` (their ratio), ``independent_ns_per_step`` (the
    prepared step in independent calls), ``plain_ns_per_step`` and
    ``plain_rhs_jacobian_ns`` (``tmeasy_step`` one after another and
    ``tmeasy_rhs_jac``: every fixed value worked on at each call),
    ``driver_ns_per_step`` (the
    driver's loop with its torque program and trajectory [ns]),
    ``real_time_factor`` (of the driver, wall time), ``cpu_real_time_factor``
    (the same over the driver's CPU time: what it ran on a shared machine),
    ``idas_real_time_factor`` and
    ``idas_integration_s`` (IDAS on the same maneuver, output grid = the
    driver's step, integration only), ``max_position_error_m`` (max |x - x_IDAS|
    over the grid), ``steps``, ``step_s`` and ``scheme``.
    """
    h = code.options.step
    timings = run_bench(built["bench"], calls)
    with tempfile.TemporaryDirectory() as directory:
        csv = Path(directory) / "trajectory.csv"
        driver = run_driver(built["driver"], csv=csv, repeats=repeats)
        ours, _ = read_driver_csv(csv, scenario, tire=tire, car=car, step=h)
    idas, wall = idas_run(replace(scenario, output_step=h), tire, car, repeats)
    x, x_ref = ours.outputs["x [m]"], idas.outputs["x [m]"]
    if x.shape != x_ref.shape or not np.allclose(ours.t, idas.t, rtol=0, atol=1e-9):
        x = np.interp(idas.t, ours.t, x)
    return {
        "scheme": code.options.scheme,
        "steps": int(driver["steps"]),
        "step_s": h,
        "ns_per_step": timings["tmeasy_step_prepared_chained"],
        "rhs_jacobian_ns": timings["tmeasy_rhs_jac_prepared"],
        "step_to_rhs_jacobian": timings["tmeasy_step_prepared_chained"]
        / timings["tmeasy_rhs_jac_prepared"],
        "independent_ns_per_step": timings["tmeasy_step_prepared"],
        "plain_ns_per_step": timings["tmeasy_step_chained"],
        "plain_rhs_jacobian_ns": timings["tmeasy_rhs_jac"],
        "driver_ns_per_step": 1e3 * driver["us_per_step"],
        "real_time_factor": driver["real_time_factor"],
        "cpu_real_time_factor": driver["cpu_real_time_factor"],
        "idas_real_time_factor": scenario.duration / wall,
        "idas_integration_s": wall,
        "max_position_error_m": float(np.max(np.abs(x - x_ref))),
    }
