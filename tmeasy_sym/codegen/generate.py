"""Generated C code of the tire, the quarter car and its fixed-step integrator.

:func:`generate` writes, with CasADi's code generator,

- ``tmeasy.c`` / ``tmeasy.h``: ``tmeasy_tire`` (the tire function),
  ``tmeasy_quarter_car`` (right-hand side and outputs), ``tmeasy_rhs_jac``
  (right-hand side and its analytic Jacobian d ode/d state) and
  ``tmeasy_step`` (one step of :mod:`tmeasy_sym.codegen.fixed_step`), all in
  CasADi's calling convention; every tire and car value is an input;
  ``tmeasy_step_prepare`` / ``tmeasy_step_prepared`` and
  ``tmeasy_rhs_jac_prepare`` / ``tmeasy_rhs_jac_prepared``: the step and the
  right-hand side with their work on the fixed values (slope, tire and car
  values, step size) done once (:mod:`tmeasy_sym.codegen.hoist`), which the
  driver calls;
- ``main.c``: a driver that runs a scenario's torque program (the paper's
  hill maneuver) at a fixed step, with the chosen tire's values as defaults,
  writes the trajectory and measures the wall time of the loop;
- ``bench.c``: a timing loop over the generated functions.

:func:`build` compiles them (``-O2 -fno-math-errno``, :data:`C_FLAGS`; the library
with ``-shared -fPIC``),
:func:`external_functions` loads the library with ``casadi.external`` and
:func:`run_driver` runs the driver.
"""

from __future__ import annotations

import os
import subprocess
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from ..errors import SimulationError
from ..files import atomic_folder
from ..model.functions import quarter_car_function, tire_function
from ..notes import compiling
from ..params.parameters import QuarterCarParameters, TireParameters
from ..sim.results import SimulationResult
from ..sim.scenario import Scenario
from .c_sources import bench_source, driver_source
from .compiler import C_FLAGS, BuildError, required_compiler
from .compiler import MATH_FLAGS as MATH_FLAGS  # by their former home
from .compiler import find_compiler as find_compiler
from .compiler import optimization_flags as optimization_flags
from .fixed_step import (
    RHS_FIXED,
    STEP_FIXED,
    StepOptions,
    fixed_step_result,
    function_symbols,
    rhs_jacobian_function,
    step_count,
    step_function,
)
from .hoist import hoist

#: Names of the generated C functions, in file order.
FUNCTIONS = (
    "tmeasy_tire",
    "tmeasy_quarter_car",
    "tmeasy_rhs_jac",
    "tmeasy_step",
    "tmeasy_rhs_jac_prepare",
    "tmeasy_rhs_jac_prepared",
    "tmeasy_step_prepare",
    "tmeasy_step_prepared",
)
SOURCES = {"library": "tmeasy.c", "header": "tmeasy.h", "driver": "main.c", "bench": "bench.c"}
PROGRAMS = {"library": "libtmeasy.so", "driver": "tmeasy_hill", "bench": "tmeasy_bench"}
OBJECT = "tmeasy.o"


def _renamed(F: ca.Function, name: str) -> ca.Function:
    """``F`` as an SX Function called ``name``, common subexpressions merged."""
    args = function_symbols(F)
    return ca.Function(name, args, F(*args), F.name_in(), F.name_out(), {"cse": True})


def codegen_functions(
    tire: TireParameters, options: StepOptions | None = None
) -> dict[str, ca.Function]:
    """The Functions written to ``tmeasy.c``, by their C names (:data:`FUNCTIONS`)."""
    rhs, step = rhs_jacobian_function(tire), step_function(tire, options)
    # the prepared forms of these two (as prepared_rhs_jacobian and prepared_step
    # give them), each Function built once
    rhs_parts, step_parts = hoist(rhs, RHS_FIXED), hoist(step, STEP_FIXED)
    return {
        "tmeasy_tire": _renamed(tire_function(tire, "SX"), "tmeasy_tire"),
        "tmeasy_quarter_car": _renamed(quarter_car_function(tire, "SX"), "tmeasy_quarter_car"),
        "tmeasy_rhs_jac": rhs,
        "tmeasy_step": step,
        "tmeasy_rhs_jac_prepare": rhs_parts.prepare,
        "tmeasy_rhs_jac_prepared": rhs_parts.prepared,
        "tmeasy_step_prepare": step_parts.prepare,
        "tmeasy_step_prepared": step_parts.prepared,
    }


@dataclass(frozen=True, slots=True, kw_only=True)
class GeneratedCode:
    """What :func:`generate` wrote.

    Attributes
    ----------
    directory : Path
    files : dict
        Role (``library``, ``header``, ``driver``, ``bench``) -> path.
    options : StepOptions
        The scheme of ``tmeasy_step`` and the driver's step size.
    steps : int
        Number of steps the driver takes over its scenario.
    """

    directory: Path
    files: dict[str, Path]
    options: StepOptions
    steps: int


def generate(
    directory: str | os.PathLike,
    *,
    tire: TireParameters,
    car: QuarterCarParameters,
    scenario: Scenario,
    options: StepOptions | None = None,
) -> GeneratedCode:
    """Write the C sources into ``directory`` (created with its parents if missing).

    The sources are written into a temporary sibling folder that then
    replaces ``directory`` (other files in it are kept): a failure leaves
    the old content as it was.

    Parameters
    ----------
    directory : path
    tire, car : parameters; their values become the driver's defaults
    scenario : the driver's torque program, e.g. ``hill_scenario()``
    options : StepOptions, optional
        Scheme of ``tmeasy_step`` (:data:`~tmeasy_sym.codegen.fixed_step.SCHEMES`,
        Newton iterations of the theta methods); the driver's step [s].

    Returns
    -------
    GeneratedCode
    """
    options = options or StepOptions()
    steps = step_count(scenario, options.step)
    out = Path(directory)
    out.parent.mkdir(parents=True, exist_ok=True)
    # Fill a temporary sibling folder first: a failing step leaves the old
    # content of ``directory`` intact, never half a set of files.
    with atomic_folder(out) as temp:
        gen = ca.CodeGenerator(SOURCES["library"], {"with_header": True})
        for F in codegen_functions(tire, options).values():
            gen.add(F)
        gen.generate(str(temp) + os.sep)
        (temp / SOURCES["driver"]).write_text(driver_source(tire, car, scenario, options))
        (temp / SOURCES["bench"]).write_text(bench_source(tire, car, scenario, options))
    files = {role: out / name for role, name in SOURCES.items()}
    return GeneratedCode(directory=out, files=files, options=options, steps=steps)


def build_commands(compiler: str = "cc", flags: tuple[str, ...] = C_FLAGS) -> dict:
    """Compiler command lines by role, to run in the generated directory.

    The model is compiled once (position independent) and linked into the
    shared library, the driver and the benchmark.
    """
    return {
        "object": [compiler, *flags, "-fPIC", "-c", "-o", OBJECT, SOURCES["library"]],
        "library": [compiler, *flags, "-shared", "-o", PROGRAMS["library"], OBJECT, "-lm"],
        "driver": [compiler, *flags, "-o", PROGRAMS["driver"], SOURCES["driver"], OBJECT, "-lm"],
        "bench": [compiler, *flags, "-o", PROGRAMS["bench"], SOURCES["bench"], OBJECT, "-lm"],
    }


def build(
    code: GeneratedCode, *, compiler: str | None = None, flags: tuple[str, ...] = C_FLAGS
) -> dict[str, Path]:
    """Compile the shared library, the driver and the benchmark of ``code``.

    Returns role -> path of what was built.  Raises :class:`ParameterError`
    when no compiler is found and :class:`BuildError` with the compiler's
    messages when a command fails.
    """
    compiler = required_compiler(compiler)
    commands = build_commands(compiler, flags)
    with compiling("the generated C code", f"{len(commands)} compiler commands"):
        for role, command in commands.items():
            done = subprocess.run(command, cwd=code.directory, capture_output=True, text=True)
            if done.returncode != 0:
                raise BuildError(f"building the {role} failed: {done.stderr.strip()}")
    return {role: code.directory / name for role, name in PROGRAMS.items()}


def external_functions(library: str | os.PathLike) -> dict[str, ca.Function]:
    """The compiled Functions of ``libtmeasy.so``, loaded with ``casadi.external``."""
    return {name: ca.external(name, str(library)) for name in FUNCTIONS}


def run_driver(
    program: str | os.PathLike,
    *,
    csv: str | os.PathLike | None = None,
    every: int = 1,
    repeats: int = 1,
    sets: dict[str, float] | None = None,
) -> dict[str, float]:
    """Run the compiled driver and return its summary.

    Parameters
    ----------
    program : path of ``tmeasy_hill``
    csv : path, optional
        Where the driver writes the trajectory (every ``every``-th step).
    repeats : int
        Integrate this many times; ``wall_s`` is the fastest [s].
    sets : dict, optional
        Tire or car values by name (``cx``, ``m``, ...) that replace the defaults.

    Returns
    -------
    dict with ``steps``, ``step_s``, ``simulated_s``, ``wall_s``,
    ``us_per_step``, ``real_time_factor``, ``cpu_s``,
    ``cpu_real_time_factor`` and the final state ``x_m``,
    ``v_m_s``, ``Omega_rad_s``, ``xe_m``.
    """
    command = [str(Path(program).resolve()), "-e", str(every), "-r", str(repeats)]
    if csv is not None:
        command += ["-o", str(csv)]
    for name, value in (sets or {}).items():
        command += ["-s", f"{name}={float(value)!r}"]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise SimulationError(f"the driver failed ({done.returncode}): {done.stderr.strip()}")
    return {
        key: float(value) for key, value in (line.split() for line in done.stdout.splitlines())
    }


def read_driver_csv(
    path: str | os.PathLike,
    scenario: Scenario,
    *,
    tire: TireParameters,
    car: QuarterCarParameters,
    step: float,
    every: int = 1,
) -> tuple[SimulationResult, np.ndarray]:
    """The driver's trajectory as a SimulationResult, and its raw table.

    Outputs are evaluated from the driver's states by CasADi (so they have
    the same names as :func:`~tmeasy_sym.sim.simulation.simulate`'s); the raw
    table has the driver's own columns t, x, v, Omega, xe, Fx, TB.
    """
    table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    result = fixed_step_result(scenario, tire, car, table[:, 1:5].T, step, every=every)
    return result, table
