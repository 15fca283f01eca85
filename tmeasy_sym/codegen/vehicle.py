"""The two-track vehicle through the fixed-step generator of :mod:`.fixed_step`.

IDAS cannot be code-generated, and the fixed-step schemes need an ODE: the
vehicle enters in its filtered form (``load_transfer="filtered"``: the
accelerations that load the wheels are two lag states, 24 states in all),
with open-loop inputs (steering, driving torques, brake capacities).
:func:`vehicle_step_function` is :func:`~tmeasy_sym.codegen.fixed_step.step_of`
of it, the same generator as the quarter car's and the vertical car's;
:func:`simulate_vehicle_fixed_step` runs it in CasADi's virtual machine and
:func:`vehicle_bench` compiles it and times one step and one right-hand
side with its Jacobian in C.
"""

from __future__ import annotations

import math
import os
import subprocess
import time
from pathlib import Path
from string import Template
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ..errors import ParameterError, SimulationError
from ..files import atomic_folder
from ..model.functions import tire_vector
from ..model.vehicle import CONTROLS, ROAD_LAYOUT, STATES
from ..model.vehicle_functions import two_track_function
from ..notes import compiling, size_text
from ..params.parameters import TireParameters
from ..params.vehicles import TwoTrackParameters, vehicle_vector
from .c_sources import TIMING_C
from .compiler import required_compiler
from .fixed_step import (
    StepOptions,
    block_solver,
    function_symbols,
    schur_solver,
    step_of,
    with_jacobian,
)
from .generate import C_FLAGS, BuildError
from .hoist import hoist

if TYPE_CHECKING:  # an annotation only: the scenario is the simulation's
    from ..sim.vehicle_simulation import VehicleScenario

#: Names of the generated C functions.
VEHICLE_FUNCTIONS = ("tmeasy_vehicle", "tmeasy_vehicle_rhs_jac", "tmeasy_vehicle_step")
#: Inputs of the vehicle's step that stay fixed over a run (:mod:`.hoist`).
VEHICLE_FIXED = ("road", "p_tire", "p_vehicle", "h")


def vehicle_ode_function(tire: TireParameters) -> ca.Function:
    """``tmeasy_vehicle(x, u, road, p_tire, p_vehicle) -> (ode, Fz)``: the filtered form as an ODE.

    ``x`` has the 22 states of :data:`~tmeasy_sym.model.vehicle.STATES` and the
    two filter states ax_f, ay_f [m/s^2]; ``u`` is
    :data:`~tmeasy_sym.model.vehicle.CONTROLS` (brake capacities); ``Fz`` are the
    four wheel loads [N].
    """
    F = two_track_function(tire, "SX", load_transfer="filtered")
    x, z, u, road, pt, pv = function_symbols(F)
    out = F(x, z, u, road, pt, pv)
    names = ["x", "u", "road", "p_tire", "p_vehicle"]
    # two outputs: the generator's users take output 0 of a call's tuple
    return ca.Function(
        "tmeasy_vehicle", [x, u, road, pt, pv], [out[0], out[2]], names, ["ode", "Fz"]
    )


def vehicle_rhs_jacobian(tire: TireParameters) -> ca.Function:
    """``(x, u, road, p_tire, p_vehicle) -> (ode, jac)`` with jac = d ode/d x (24 x 24)."""
    return with_jacobian(vehicle_ode_function(tire), "tmeasy_vehicle_rhs_jac")


#: The wheels' states (Omega, xe, ye, psie of each wheel): the blocks of W that
#: :func:`~.fixed_step.schur_solver` inverts one by one.
WHEEL_BLOCKS = tuple((6 + i, 10 + i, 14 + i, 18 + i) for i in range(4))
#: How the linearly implicit steps solve W (``solver`` of :func:`vehicle_step_function`).
SOLVERS = ("dense", "blocks")


def vehicle_step_function(
    tire: TireParameters, options: StepOptions | None = None, solver: str = "dense"
):
    """One fixed step ``(x, u, road, p_tire, p_vehicle, h) -> x_next`` (:func:`step_of`).

    ``solver`` of the linearly implicit schemes: ``"dense"``, the block
    triangular form of W (one 20 x 20 block, factored by QR, written out), or
    ``"blocks"``, the four wheel blocks (4 x 4) and the Schur complement of
    the rest (8 x 8, :func:`~.fixed_step.schur_solver`): the same W, the same
    step to rounding.
    """
    if solver not in SOLVERS:
        raise ParameterError("solver", solver, f"must be one of {', '.join(SOLVERS)}")
    solve = block_solver if solver == "dense" else lambda W: schur_solver(W, WHEEL_BLOCKS)
    return step_of(vehicle_ode_function(tire), options, "tmeasy_vehicle_step", solve)


def input_program(scenario: VehicleScenario, step: float) -> np.ndarray:
    """Open-loop inputs u (9 x N) held over each step, at the step midpoints.

    Raises
    ------
    ParameterError
        A phase uses a closed loop (ABS, driver, speed control): the C step
        takes open-loop inputs only.
    """
    n = round(sum(p.duration for p in scenario.phases) / step)
    t = (np.arange(n) + 0.5) * step
    U = np.zeros((len(CONTROLS), n))
    start = 0.0
    for phase in scenario.phases:
        if phase.abs or phase.driver or phase.speed is not None or phase.until_stop:
            raise ParameterError("phase", phase.label, "uses a closed loop; open loops only")
        v = phase.values()
        m = (t >= start) & (t < start + phase.duration)
        tau = (t[m] - start) / phase.duration
        U[0, m] = v["delta0"] + (v["delta1"] - v["delta0"]) * tau
        U[1:5, m] = v["TD0"] + (v["TD1"] - v["TD0"]) * tau
        U[5:9, m] = v["TBmax0"] + (v["TBmax1"] - v["TBmax0"]) * tau
        start += phase.duration
    return U


def road_vector(scenario: VehicleScenario) -> np.ndarray:
    """The road values of the scenario (:data:`~tmeasy_sym.model.vehicle.ROAD`)."""
    return ROAD_LAYOUT.pack({
        "alpha": math.radians(scenario.alpha_deg), "beta": math.radians(scenario.beta_deg),
        "mu_left": scenario.mu_left, "mu_right": scenario.mu_right,
    })  # fmt: skip


def simulate_vehicle_fixed_step(
    scenario: VehicleScenario,
    *,
    tire: TireParameters,
    vehicle: TwoTrackParameters,
    options: StepOptions | None = None,
) -> tuple[np.ndarray, np.ndarray, float]:
    """The open-loop scenario with the fixed step in CasADi's virtual machine.

    Returns (t [s] on the step grid, states X (24 x N+1), wall time [s]).
    """
    options = options or StepOptions()
    U = input_program(scenario, options.step)
    step = vehicle_step_function(tire, options)
    x = np.array([*scenario.x0, 0.0, 0.0])
    args = (road_vector(scenario), tire_vector(tire), vehicle_vector(vehicle), options.step)
    states, size = [x[:, None]], min(5000, U.shape[1])
    chunk = step.mapaccum(size)
    start = time.perf_counter()
    for k in range(0, U.shape[1], size):
        u = U[:, k : k + size]
        F = chunk if u.shape[1] == size else step.mapaccum(u.shape[1])
        states.append(np.array(F(x, u, *args)))
        x = states[-1][:, -1]
    wall = time.perf_counter() - start
    X = np.hstack(states)
    return np.arange(X.shape[1]) * options.step, X, wall


_BENCH = Template("""\
/* bench_vehicle.c: nanoseconds per call of the vehicle's generated functions
 * (best of 3 loops of N calls).  Written by tmeasy-sym.  Prints "NAME_ns VALUE". */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "vehicle.h"

static casadi_int iw[$iw];
static casadi_real w[$w];
$timing
int main(int argc, char **argv) {
  long n = argc > 1 ? atol(argv[1]) : 200000L;
  double x[$nx] = {$x};
  double u[9] = {$u};
  double road[4] = {$road};
  double p_tire[$nt] = {$p_tire};
  double p_vehicle[$nv] = {$p_vehicle};
  double h = $h;
  static double out[$nout], q[$nq];
  const casadi_real *arg[6] = {x, u, road, p_tire, p_vehicle, &h};
  const casadi_real *fixed_arg[4] = {road, p_tire, p_vehicle, &h};
  const casadi_real *prepared_arg[3] = {x, u, q};
  casadi_real *res[2] = {out, out + $nx}, *q_res[1] = {q};
  if (tmeasy_vehicle_step_prepare(fixed_arg, q_res, iw, w, 0)) return 1;
  printf("tmeasy_vehicle_rhs_jac_ns %.6g\\n",
         1e9 * per_call(tmeasy_vehicle_rhs_jac, arg, res, x + 3, out, n));
  printf("tmeasy_vehicle_step_ns %.6g\\n",
         1e9 * per_call(tmeasy_vehicle_step, arg, res, x + 3, out, n));
  printf("tmeasy_vehicle_step_prepared_ns %.6g\\n",
         1e9 * per_call(tmeasy_vehicle_step_prepared, prepared_arg, res, x + 3, out, n));
  return sink == 12345.678;
}
""")


def _numbers(values) -> str:
    return ", ".join(repr(float(v)) for v in values)


def bench_point(vehicle: TwoTrackParameters) -> tuple[list[float], list[float]]:
    """The state (24) and controls (9) the vehicle's C benchmarks time: a braking
    HMMWV-like point, 20 m/s, wheels slipping by 10 %, tires deflected, steering
    0.05 rad, the brakes at 2000 N m."""
    v0 = 20.0
    x = [0.0, 0.0, 0.0, v0, 0.1, 0.05, *([0.9 * v0 / vehicle.rD] * 4)]
    x += [-0.01, -0.01, -0.008, -0.008, 0.002, 0.002, 0.001, 0.001]
    x += [0.001, -0.001, 0.0005, -0.0005, -4.0, 0.5]  # psie, then the filter states ax, ay
    u = [0.05, 0.0, 0.0, 0.0, 0.0, 2000.0, 2000.0, 2000.0, 2000.0]
    return x, u


def vehicle_bench(
    directory: str | os.PathLike,
    *,
    tire: TireParameters,
    vehicle: TwoTrackParameters,
    options: StepOptions | None = None,
    flags: tuple[str, ...] = C_FLAGS,
    calls: int = 200_000,
    solver: str = "dense",
) -> dict[str, float]:
    """Generate, compile and time the vehicle's step and rhs+Jacobian in C [ns per call].

    Keys ``tmeasy_vehicle_rhs_jac``, ``tmeasy_vehicle_step`` and
    ``tmeasy_vehicle_step_prepared`` (the step with its work on the road,
    tire and vehicle values and h done once, :func:`~.hoist.hoist`), at
    :func:`bench_point` (a braking HMMWV-like point).  ``solver``: how a
    linearly implicit step solves W (:func:`vehicle_step_function`).

    Raises
    ------
    ParameterError
        No C compiler.
    BuildError
        The compiler failed.
    """
    options = options or StepOptions()
    compiler = required_compiler()
    out = Path(directory)
    step = vehicle_step_function(tire, options, solver)
    prepared = hoist(step, VEHICLE_FIXED)
    functions = [vehicle_rhs_jacobian(tire), step, prepared.prepare, prepared.prepared]
    sizes = [f.sz_w() for f in functions], [f.sz_iw() for f in functions]
    x, u = bench_point(vehicle)
    nx = len(x)
    with atomic_folder(out) as temp:
        gen = ca.CodeGenerator("vehicle.c", {"with_header": True})
        for F in functions:
            gen.add(F)
        gen.generate(str(temp) + os.sep)
        (temp / "bench_vehicle.c").write_text(_BENCH.substitute(
            timing=TIMING_C, iw=max(1, *sizes[1]), w=max(1, *sizes[0]),
            x=_numbers(x), u=_numbers(u),
            road=_numbers([0.0, 0.0, 1.0, 1.0]), nt=len(tire_vector(tire)),
            p_tire=_numbers(tire_vector(tire)), nv=len(vehicle_vector(vehicle)),
            p_vehicle=_numbers(vehicle_vector(vehicle)), h=repr(options.step),
            nq=prepared.size, nx=nx, nout=nx * (nx + 1),
        ))  # fmt: skip
    command = [compiler, *flags, "-o", "bench_vehicle", "bench_vehicle.c", "vehicle.c", "-lm"]
    size = sum((out / name).stat().st_size for name in ("bench_vehicle.c", "vehicle.c"))
    with compiling("the vehicle benchmark", f"{size_text(size)} of C"):
        done = subprocess.run(command, cwd=out, capture_output=True, text=True)
    if done.returncode != 0:
        raise BuildError(f"building the vehicle benchmark failed: {done.stderr.strip()}")
    run = subprocess.run([str(out / "bench_vehicle"), str(calls)], capture_output=True, text=True)
    if run.returncode != 0:
        raise SimulationError(f"the vehicle benchmark failed: {run.stderr.strip()}")
    return {k.removesuffix("_ns"): float(v) for k, v in map(str.split, run.stdout.splitlines())}


__all__ = [
    "SOLVERS",
    "STATES",
    "VEHICLE_FIXED",
    "VEHICLE_FUNCTIONS",
    "WHEEL_BLOCKS",
    "bench_point",
    "input_program",
    "simulate_vehicle_fixed_step",
    "vehicle_bench",
    "vehicle_ode_function",
    "vehicle_rhs_jacobian",
    "vehicle_step_function",
]
