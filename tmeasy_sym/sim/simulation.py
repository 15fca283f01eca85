"""Integration of the quarter car over a phased scenario: :func:`simulate`, :func:`integrate`.

The phased problem (:class:`~tmeasy_sym.sim.phases.PhaseProblem`) is
integrated by :func:`integrate` with IDAS (:func:`integrate_phases`), the
compiled RODAS or a fixed-step scheme.  One IDAS integrator is built per tire
structure and output-grid length and reused: every number (tire, car, slope,
torques, phase duration) enters as a parameter.  Each phase is integrated on
the normalized time tau in [0, 1] with dt = T*dtau, so the phase duration T
is a parameter too (:mod:`tmeasy_sym.sim.phases`).
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from ..cache import DEFAULT_SIZE, cached, call_lock
from ..codegen.fixed_phases import integrate_phases_fixed
from ..codegen.fixed_step import StepOptions
from ..codegen.kernel_cache import KernelBuildError, fallback_note
from ..codegen.variable_step import integrate_phases_rodas
from ..errors import IntegratorError, ParameterError, TMeasyError
from ..model.batch import evaluate_outputs, quarter_car_sx
from ..model.functions import car_vector, tire_vector
from ..model.quarter_car import STATES
from ..params.layout import TireStructure
from ..params.parameters import QuarterCarParameters, TireParameters
from ..road.friction import FrictionProfile
from ..sundials import captured, failure
from .phases import (
    PHASE_LAYOUT,
    PHASE_PARAMETERS,
    PhaseProblem,
    PhaseRun,
    car_phase_dae,
    intervals,
    phase_inputs,
    phase_parameters,
)
from .results import SimulationResult
from .scenario import METHODS, IntegratorOptions, Scenario

#: The module's names and, by their former home, those of :mod:`.phases` and
#: :func:`~tmeasy_sym.model.batch.evaluate_outputs`.
__all__ = [
    "PHASE_LAYOUT",
    "PHASE_PARAMETERS",
    "PhaseProblem",
    "PhaseRun",
    "call_into_numpy",
    "car_phase_dae",
    "car_phase_integrator",
    "evaluate_outputs",
    "integrate",
    "integrate_phases",
    "intervals",
    "options_method",
    "phase_dae",
    "phase_inputs",
    "phase_parameters",
    "simulate",
    "structure_key",
]


def structure_key(tire: TireParameters) -> TireStructure:
    """What fixes the symbolic structure of the tire model (not its values)."""
    return TireStructure.of(tire)


def phase_dae(tire: TireParameters) -> dict:
    """The rigid quarter car as an IDAS problem on normalized phase time
    (:func:`car_phase_dae` of :func:`quarter_car_function`)."""
    return car_phase_dae(quarter_car_sx(TireStructure.of(tire)))


@cached(maxsize=4 * DEFAULT_SIZE)
def car_phase_integrator(
    F: ca.Function, n: int, options: IntegratorOptions, max_tau: float | None = None
) -> ca.Function:
    """IDAS integrator of one phase of the car ``F`` with ``n`` output intervals.

    ``max_tau`` limits the step in normalized time (None: no limit).  Cached,
    so a Function built once per model structure gives one integrator per grid.
    """
    grid = np.linspace(0.0, 1.0, n + 1)[1:]
    opts = {
        "reltol": options.reltol,
        "abstol": options.abstol,
        "max_num_steps": options.max_num_steps,
    }
    if max_tau is not None:
        opts["max_step_size"] = max_tau
    return ca.integrator(f"{F.name()}_phase_{n}", "idas", car_phase_dae(F), 0.0, grid, opts)


def integrate_phases(problem: PhaseProblem) -> PhaseRun:
    """Integrate the car ``problem.F`` phase after phase with IDAS; stops at the first failure.

    Parameters
    ----------
    problem : PhaseProblem
        The car Function, scenario, initial state, parameter vectors,
        options and largest IDAS step [s] (or None).

    Returns
    -------
    PhaseRun: the output grid t, states X (n_state x N), inputs U = (TD, TBmax)
    (2 x N), per-phase step statistics, the wall times of the integration and
    of building the integrators (timed apart), success and message.
    """
    F, scenario, options, p_model = problem.F, problem.scenario, problem.options, problem.p_model
    x = np.asarray(problem.x0, dtype=float)
    times, states, inputs, stats = [np.zeros(1)], [x[:, None]], [], []
    t0, success, message = 0.0, True, "integration finished"
    start = time.perf_counter()
    integrators = [
        car_phase_integrator(F, n, options, problem.max_tau(p.duration))
        for n, p in zip(intervals(scenario), scenario.phases, strict=True)
    ]
    build = time.perf_counter() - start
    start = time.perf_counter()
    for k, n in enumerate(intervals(scenario)):
        phase, pp, integrator = scenario.phases[k], phase_parameters(scenario, k), integrators[k]
        try:
            with call_lock(integrator), captured() as messages:  # one IDAS instance: one thread
                xf, counts = call_into_numpy(integrator, x, np.concatenate([pp, p_model]), n)
                stats.append({"phase": phase.label, **_step_stats(counts)})
        except RuntimeError as err:
            success = False
            reason = failure(err, messages)
            message = f"IDAS failed in phase '{phase.label}' at t = {t0:g} s: {reason}"
            break
        tau = np.linspace(0.0, 1.0, n + 1)
        times.append(t0 + phase.duration * tau[1:])
        states.append(xf)
        inputs.append(np.vstack(phase_inputs(PHASE_LAYOUT.unpack(pp), tau)))
        x, t0 = xf[:, -1], t0 + phase.duration
    wall = time.perf_counter() - start
    return PhaseRun.of_phases(times, states, inputs, stats, wall, success, message, build)


def call_into_numpy(
    integrator: ca.Function, x0: np.ndarray, p: np.ndarray, n: int
) -> tuple[np.ndarray, dict]:
    """``xf`` (n_state x ``n``) of one call of ``integrator``, written by CasADi into
    NumPy, and the call's statistics.

    The same numbers as ``np.array(integrator(x0=x0, p=p)["xf"])`` without the
    conversion of the DM (element by element, about 1 us per point of a
    20,001-point grid): CasADi's FunctionBuffer evaluates into the array, in
    a memory of its own, so the statistics are the buffer's (``integrator.stats()``
    would be those of the last plain call).  A failure raises the RuntimeError
    of the plain call.  Hold the integrator's :func:`~tmeasy_sym.cache.call_lock`.
    """
    buffer, evaluate = integrator.buffer()
    x0 = np.ascontiguousarray(x0, dtype=float)
    p = np.ascontiguousarray(p, dtype=float)
    out = np.empty((n, x0.size))  # column-major n_state x n
    buffer.set_arg(integrator.index_in("x0"), memoryview(x0))
    buffer.set_arg(integrator.index_in("p"), memoryview(p))
    buffer.set_res(integrator.index_out("xf"), memoryview(out))
    evaluate()
    return out.T, buffer.stats()


def integrate(
    problem: PhaseProblem, method: str | StepOptions | None = None, *, auto: str = "rodas"
) -> PhaseRun:
    """The phased problem with one of the integrators: IDAS, the compiled RODAS or a fixed step.

    Parameters
    ----------
    problem : PhaseProblem
    method : str or StepOptions, optional
        ``"idas"`` (:func:`integrate_phases`), ``"rodas"`` (its compiled
        twin, :func:`~tmeasy_sym.codegen.variable_step.integrate_phases_rodas`),
        ``"auto"``, or a :class:`~tmeasy_sym.codegen.fixed_step.StepOptions`
        for a fixed-step scheme
        (:func:`~tmeasy_sym.codegen.fixed_phases.integrate_phases_fixed`).
        Default ``problem.options.method``.
    auto : {"rodas", "idas"}
        What ``"auto"`` means.  RODAS falls back to IDAS under ``"auto"``
        when no C compiler builds it (an explicit ``"rodas"`` raises instead).

    Returns
    -------
    PhaseRun whose phases' statistics name the method (the scheme of a fixed step).

    Raises
    ------
    ParameterError
        ``method`` is none of these.
    """
    if isinstance(method, StepOptions):
        run = integrate_phases_fixed(problem, method)
        for phase in run.stats:
            phase["method"] = method.scheme
        return run
    asked = problem.options.method if method is None else method
    if asked not in METHODS:
        known = ", ".join(METHODS)
        raise ParameterError("method", asked, f"must be one of {known} or a StepOptions")
    method = auto if asked == "auto" else asked
    run = None
    if method == "rodas":
        try:
            run = integrate_phases_rodas(problem)
        except TMeasyError as err:  # no compiler, a failed build, an unwritable cache
            if asked == "rodas":
                raise
            if isinstance(err, KernelBuildError):
                fallback_note(err, "integrating with IDAS, not the compiled RODAS kernel")
            method = "idas"
    if run is None:
        run = integrate_phases(problem)
    for phase in run.stats:
        phase["method"] = method
    return run


def simulate(
    scenario: Scenario,
    *,
    tire: TireParameters,
    car: QuarterCarParameters,
    options: IntegratorOptions | None = None,
    throw: bool = True,
    friction: FrictionProfile | None = None,
) -> SimulationResult:
    """Integrate the quarter car over ``scenario`` (RODAS or IDAS: ``options.method``).

    Parameters
    ----------
    scenario : Scenario
    tire, car : parameters
    options : IntegratorOptions, optional
    throw : bool
        Raise :class:`SimulationError` on failure (default); with ``False``
        a result with ``success=False`` and the solver's message is returned.
    friction : FrictionProfile, optional
        Factor on the road friction ``tire.mu`` along the distance x.

    Returns
    -------
    SimulationResult with the output grid, states and named outputs; its
    ``stats`` hold ``method`` (``"rodas"`` or ``"idas"``: what ``"auto"``
    chose), the phases' step counts, ``wall_time_s`` (the integration
    alone [s]), ``build_wall_time_s`` (building or looking up the integrators
    [s]) and ``outputs_wall_time_s`` (evaluating the outputs over the grid [s]).
    """
    profile = () if friction is None else (friction,)  # no profile: phase_dae's cache key
    F = quarter_car_sx(TireStructure.of(tire), *profile)
    x0 = np.array(scenario.initial_state(), dtype=float)
    vectors = (tire_vector(tire), car_vector(car))
    problem = PhaseProblem(
        F=F,
        scenario=scenario,
        x0=x0,
        p_tire=vectors[0],
        p_car=vectors[1],
        options=options or IntegratorOptions(),
    )
    run = integrate(problem)
    if not run.success and throw:
        raise IntegratorError(run.message)
    start = time.perf_counter()
    outputs = evaluate_outputs(tire, car, scenario.alpha, run.X, run.U, friction, vectors=vectors)
    stats = {
        "method": run.stats[0]["method"] if run.stats else options_method(options),
        "phases": run.stats,
        "wall_time_s": run.wall_time_s,
        "build_wall_time_s": run.build_wall_time_s,
        "outputs_wall_time_s": time.perf_counter() - start,
    }
    return SimulationResult(
        t=run.t,
        states={name: run.X[i] for i, name in enumerate(STATES)},
        outputs=outputs,
        stats=stats,
        success=run.success,
        message=run.message,
        scenario=scenario,
        tire_name=tire.name,
    )


def options_method(options: IntegratorOptions | None) -> str:
    """The method ``options`` ask for ("auto" by default)."""
    return (options or IntegratorOptions()).method


def _step_stats(s: dict) -> dict:
    """The step counts of an IDAS call's statistics."""
    return {k: int(s[k]) for k in ("nsteps", "nfevals", "nlinsetups", "netfails") if k in s}
