"""Benchmark: the two-track vehicle under IDAS and through the fixed-step C generator.

In one run:

- the IDAS real-time factor (simulated time over integration wall time, the
  integrators built by a first call, the fastest of repeated runs) of the
  HMMWV's ``hill`` (100 s) and ``side-slope`` (60 s) maneuvers, DAE form;
- the C cost of one fixed step (filtered form, 24 states, four tires) and of
  one right-hand side with its Jacobian, per scheme (``-O2``), against the
  target of issue 13: below LFDM's 367 ns per step of its 18-DoF HMMWV with
  four tires.  The baseline, run in the same process so that the ratios do
  not depend on the load of the shared machine, is four quarter cars on the
  same tire (the quarter car's Heun step, one tire each); the vehicle's step
  on the paper's cheaper tire (isotropic, no load dependence) is given too;
- the lane kernel (:mod:`tmeasy_sym.codegen.vehicle_lanes`: the four tires
  in SIMD lanes, ``-O3``, AVX2 with FMA where the CPU has them): its
  explicit Euler and Heun steps against the prepared steps above (targets
  of issue 29: <= 180 ns and <= 367 ns; the best of 60 loops of calls/20),
  and its batch call of 4096 vehicles x 25 steps (blocks of four vehicles
  in structures of arrays) in vehicle-steps per second on one and two
  threads (target: >= 10 M/s with Heun on two; the ratio column is against
  one thread; the best of 25 calls).  Wall-clock times, like every C row: on
  a machine shared with other work the ratios are the figures to read, and
  the two-thread rows need a second idle core;
- the linearly implicit trapezoidal step with W solved by its four wheel
  blocks and the Schur complement of the rest (``solver="blocks"``,
  :func:`tmeasy_sym.codegen.fixed_step.schur_solver`) against the dense
  solve above (baseline; ratio = baseline / value; target of issue 29:
  <= 1 us), and the same step in the lane kernel (scheme
  ``linear_trapezoidal``: the tires' Jacobians and each wheel's block
  eliminated in the SIMD lanes, the 8 x 8 Schur complement scalar; the
  best of 60 loops of calls/20) against the CasADi step with W by its
  wheel blocks (baseline);
- the accuracy of the explicit schemes at 1 ms against IDAS on the hill
  (same filtered ODE, 1 ms output grid): the largest |X - X_IDAS|.

Run: ``python benchmarks/bench_vehicle.py`` (``--quick``: shorter loops, no accuracy runs).
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np
from table import print_table, row

from tmeasy_sym.codegen.fixed_step import StepOptions
from tmeasy_sym.codegen.generate import build, generate, optimization_flags
from tmeasy_sym.codegen.vehicle import bench_point, simulate_vehicle_fixed_step, vehicle_bench
from tmeasy_sym.codegen.vehicle_lanes import lanes_bench
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.params.tires import load_tire
from tmeasy_sym.params.vehicles import load_vehicle
from tmeasy_sym.sim.hill import hill_scenario
from tmeasy_sym.sim.measure import run_bench
from tmeasy_sym.sim.vehicle_maneuvers import maneuver
from tmeasy_sym.sim.vehicle_simulation import simulate_vehicle

SCHEMES = ("explicit_euler", "heun", "explicit_rk4", "linear_trapezoidal")
LFDM_NS = 367.0  # LFDM's 18-DoF HMMWV step with four tires (issue 13)
#: Targets of issue 29 (item 2) for the lane kernel: single steps [ns], the batch [1/s].
LANES_NS = {"explicit_euler": 180.0, "heun": 367.0}
BATCH_RATE = 10e6
#: Target of the linearly implicit step with W solved by its wheel blocks [ns].
BLOCKS_NS = 1000.0


def idas_rows(tire, vehicle, repeats: int) -> list[dict]:
    rows = []
    for name in ("hill", "side-slope"):
        scenario = maneuver(name, tire=tire, vehicle=vehicle)
        simulate_vehicle(scenario, tire=tire, vehicle=vehicle)  # builds the integrators
        wall = min(
            simulate_vehicle(scenario, tire=tire, vehicle=vehicle).stats["wall_time_s"]
            for _ in range(repeats)
        )
        duration = sum(p.duration for p in scenario.phases)
        rows.append(row(f"vehicle IDAS real-time factor, {name} ({duration:g} s)",
                        duration / wall, "x"))  # fmt: skip
    return rows


def quarter_car_ns(directory: Path, tire, calls: int) -> dict[str, float]:
    """The quarter car's C step (Heun) and rhs+Jacobian [ns] on ``tire``: the baseline."""
    options = StepOptions(scheme="heun")
    code = generate(
        directory, tire=tire, car=paper_quarter_car(), scenario=hill_scenario(), options=options
    )
    return run_bench(build(code)["bench"], calls)


def c_rows(tire, vehicle, calls: int) -> list[dict]:
    """C costs; the ratio column is the vehicle's cost over four quarter cars' (one tire each)."""
    target = f"< {LFDM_NS:g} ns"
    rows = []
    prepared = {}
    with tempfile.TemporaryDirectory() as tmp:
        base = quarter_car_ns(Path(tmp) / "quarter", tire, 5 * calls)
        four = 4 * base["tmeasy_step"]
        name = f"quarter car C step, heun, {tire.name} tire (baseline)"
        rows.append(row(name, base["tmeasy_step"], "ns"))
        for scheme in SCHEMES:
            options = StepOptions(scheme=scheme)
            ns = vehicle_bench(
                Path(tmp) / scheme, tire=tire, vehicle=vehicle, options=options, calls=calls
            )
            step, rhs = ns["tmeasy_vehicle_step"], ns["tmeasy_vehicle_rhs_jac"]
            if scheme == "linear_trapezoidal":
                dense_lt = step
            name = f"vehicle C step, {scheme} (4 tires, 24 states)"
            rows.append(row(name, step, "ns", four, step / four, target, step < LFDM_NS))
            step = prepared[scheme] = ns["tmeasy_vehicle_step_prepared"]
            name = f"vehicle C step, {scheme}, prepared (fixed part once)"
            rows.append(row(name, step, "ns", four, step / four, target, step < LFDM_NS))
        for scheme in ("explicit_euler", "heun"):  # built as LFDM was, with -O3
            ns = vehicle_bench(
                Path(tmp) / f"{scheme}-O3",
                tire=tire,
                vehicle=vehicle,
                options=StepOptions(scheme=scheme),
                calls=calls,
                flags=optimization_flags("O3"),
            )
            step = ns["tmeasy_vehicle_step"]
            name = f"vehicle C step, {scheme}, -O3 (4 tires, 24 states)"
            rows.append(row(name, step, "ns", four, step / four, target, step < LFDM_NS))
        lane_rows, lane_ns = lanes_rows(Path(tmp) / "lanes", tire, vehicle, calls, prepared)
        rows += lane_rows
        ns = vehicle_bench(Path(tmp) / "blocks", tire=tire, vehicle=vehicle,
                           options=StepOptions(scheme="linear_trapezoidal"), calls=calls // 10,
                           solver="blocks")  # fmt: skip
        for key, label, dense in (
            ("tmeasy_vehicle_step", "", dense_lt),
            ("tmeasy_vehicle_step_prepared", ", prepared", prepared["linear_trapezoidal"]),
        ):
            name = f"vehicle C step, linear_trapezoidal{label}, W by wheel blocks"
            rows.append(row(name, ns[key], "ns", dense, None, f"<= {BLOCKS_NS:g} ns",
                            ns[key] <= BLOCKS_NS))  # fmt: skip
        step, blocks = lane_ns["tmeasy_lanes_linear_trapezoidal"], ns["tmeasy_vehicle_step"]
        name = "vehicle lanes C step, linear_trapezoidal, W by wheel blocks (in lanes)"
        rows.append(row(name, step, "ns", blocks, None, f"<= {BLOCKS_NS:g} ns",
                        step <= BLOCKS_NS))  # fmt: skip
        four_rhs = 4 * base["tmeasy_rhs_jac"]
        rows.append(row("vehicle C rhs + Jacobian (24 x 24)", rhs, "ns", four_rhs, rhs / four_rhs))
        paper = vehicle_bench(
            Path(tmp) / "paper",
            tire=paper_tire(),
            vehicle=vehicle,
            options=StepOptions(scheme="heun"),
            calls=calls,
        )["tmeasy_vehicle_step"]
        name = "vehicle C step, heun, paper tire (isotropic, no load dependence)"
        rows.append(row(name, paper, "ns", target=target, met=paper < LFDM_NS))
    return rows


def lanes_rows(
    directory: Path, tire, vehicle, calls: int, prepared: dict
) -> tuple[list[dict], dict[str, float]]:
    """The lane kernel (codegen.vehicle_lanes, the four tires in SIMD lanes): its explicit
    single steps against the prepared CasADi steps above (baseline; ratio = baseline /
    value), and its batch call in vehicle-steps per second (4096 vehicles, 25 steps
    each); and all its figures (:func:`~tmeasy_sym.codegen.vehicle_lanes.lanes_bench`)."""
    x, u = bench_point(vehicle)
    ns = lanes_bench(directory, tire=tire, vehicle=vehicle, x=x, u=u, calls=calls)
    rows = []
    for scheme, key in (("explicit_euler", "euler"), ("heun", "heun")):
        step, limit = ns[f"tmeasy_lanes_{key}"], LANES_NS[scheme]
        name = f"vehicle lanes C step, {scheme} (4 tires in SIMD lanes)"
        rows.append(row(name, step, "ns", prepared[scheme], None, f"<= {limit:g} ns",
                        step <= limit))  # fmt: skip
    for scheme, key in (("explicit_euler", "euler"), ("heun", "heun")):
        one = ns[f"batch_{key}_1"]
        for threads in (1, 2):
            rate = ns[f"batch_{key}_{threads}"]
            name = f"vehicle lanes batch, {scheme}, {threads} thread{'s' * (threads > 1)}"
            target = met = None
            if scheme == "heun" and threads == 2:
                target, met = f">= {BATCH_RATE / 1e6:g} M/s", rate >= BATCH_RATE
            rows.append(row(name, rate / 1e6, "M/s", one / 1e6, rate / one, target, met))
    return rows, ns


def accuracy_rows(tire, vehicle) -> list[dict]:
    scenario = maneuver("hill", tire=tire, vehicle=vehicle, load_transfer_filtered=1.0,
                        output_step=0.001)  # fmt: skip
    ref = simulate_vehicle(scenario, tire=tire, vehicle=vehicle)
    rows = []
    for scheme in ("explicit_euler", "heun", "explicit_rk4"):
        t, X, _ = simulate_vehicle_fixed_step(scenario, tire=tire, vehicle=vehicle,
                                              options=StepOptions(scheme=scheme))  # fmt: skip
        error = float(np.max(np.abs(X[0] - np.interp(t, ref.t, ref.outputs["X [m]"]))))
        rows.append(row(f"vehicle hill at 1 ms, {scheme}: max |X - X_IDAS|", error, "m"))
    return rows


def run(quick: bool = False) -> list[dict]:
    vehicle = load_vehicle("hmmwv")
    tire = load_tire(vehicle.tire)
    rows = idas_rows(tire, vehicle, 1 if quick else 3)
    rows += c_rows(tire, vehicle, 20_000 if quick else 200_000)
    if not quick:
        rows += accuracy_rows(tire, vehicle)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    print_table(run(parser.parse_args().quick), title="two-track vehicle")


if __name__ == "__main__":
    main()
