"""IDAS integration of the quarter car over a phased scenario.

One integrator is built per tire structure and output-grid length and reused:
every number (tire, car, slope, torques, phase duration) enters as a
parameter.  Each phase is integrated on the normalized time tau in [0, 1]
with dt = T*dtau, so the phase duration T is a parameter too.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..cache import DEFAULT_SIZE, cached, call_lock
from ..errors import IntegratorError, TMeasyError
from ..model.functions import car_vector, quarter_car_function, tire_vector
from ..model.quarter_car import STATES
from ..params.layout import ParameterLayout, TireStructure
from ..params.parameters import QuarterCarParameters, TireParameters
from ..road.friction import FrictionProfile
from ..sundials import captured, failure
from .results import SimulationResult
from .scenario import IntegratorOptions, Scenario

#: Layout of the integrator parameter vector ahead of the tire and car values.
PHASE_PARAMETERS = ("TD0", "TD1", "TBmax0", "TBmax1", "T", "alpha")
PHASE_LAYOUT = ParameterLayout.group("phase", PHASE_PARAMETERS)


def structure_key(tire: TireParameters) -> TireStructure:
    """What fixes the symbolic structure of the tire model (not its values)."""
    return TireStructure.of(tire)


def car_phase_dae(F: ca.Function) -> dict:
    """A car model as an IDAS problem on normalized phase time.

    ``F`` is a car Function ``(state, TD, TBmax, alpha, p_tire, p_car) -> (ode, ...)``
    (the rigid quarter car, the vertical one, ...).  The DAE dict has
    ``p = (TD0, TD1, TBmax0, TBmax1, T, alpha, p_tire, p_car)``; TD and TBmax
    are linear in the normalized time tau, and the phase duration T scales
    the right-hand side.
    """
    # SX symbols inline F's expressions: IDAS then evaluates one SX graph (and its
    # Jacobian) instead of an MX call of an SX Function.
    state = ca.SX.sym("state", F.size1_in(0))
    tau = ca.SX.sym("tau")
    phase = ca.SX.sym("phase", PHASE_LAYOUT.size)
    p_tire, p_car = ca.SX.sym("p_tire", F.size1_in(4)), ca.SX.sym("p_car", F.size1_in(5))
    ph = PHASE_LAYOUT.unpack(phase)
    TD, TBmax = phase_inputs(ph, tau)
    ode = F(state, TD, TBmax, ph["alpha"], p_tire, p_car)[0]
    return {"x": state, "t": tau, "p": ca.vertcat(phase, p_tire, p_car), "ode": ph["T"] * ode}


def phase_inputs(phase: dict, tau):
    """(TD, TBmax) [N m] at normalized phase time ``tau``, linear in tau.

    ``phase`` maps the names of :data:`PHASE_LAYOUT` to values (numbers or
    CasADi expressions); ``tau`` is a number, an array or a symbol.
    """
    TD = phase["TD0"] + (phase["TD1"] - phase["TD0"]) * tau
    TBmax = phase["TBmax0"] + (phase["TBmax1"] - phase["TBmax0"]) * tau
    return TD, TBmax


def phase_dae(tire: TireParameters) -> dict:
    """The rigid quarter car as an IDAS problem on normalized phase time
    (:func:`car_phase_dae` of :func:`quarter_car_function`)."""
    return car_phase_dae(_car_function(TireStructure.of(tire)))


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


@cached()
def _car_function(
    structure: TireStructure, friction: FrictionProfile | None = None
) -> ca.Function:
    return quarter_car_function(structure, "SX", friction)


def phase_parameters(scenario: Scenario, index: int) -> np.ndarray:
    """(TD0, TD1, TBmax0, TBmax1, T, alpha) of phase ``index`` (:data:`PHASE_LAYOUT`)."""
    phase = scenario.phases[index]
    TD0, TD1, TBmax0, TBmax1 = phase.torques
    return PHASE_LAYOUT.pack(
        {"TD0": TD0, "TD1": TD1, "TBmax0": TBmax0, "TBmax1": TBmax1},
        {"T": phase.duration, "alpha": scenario.alpha},
    )


def intervals(scenario: Scenario) -> list[int]:
    """Number of output intervals of each phase."""
    return [max(1, round(p.duration / scenario.output_step)) for p in scenario.phases]


@dataclass(frozen=True, slots=True)
class PhaseRun:
    """Raw result of :func:`integrate_phases`: grid, states, inputs, statistics.

    ``wall_time_s`` [s] is the integration alone; ``build_wall_time_s`` [s]
    the building (or the cache look-up) of the phases' integrators before it.
    """

    t: np.ndarray
    X: np.ndarray
    U: np.ndarray
    stats: list
    wall_time_s: float
    success: bool
    message: str
    build_wall_time_s: float = 0.0


def integrate_phases(
    F: ca.Function,
    scenario: Scenario,
    x0: np.ndarray,
    p_tire: np.ndarray,
    p_car: np.ndarray,
    options: IntegratorOptions,
    max_step: float | None = None,
) -> PhaseRun:
    """Integrate the car ``F`` phase after phase with IDAS; stops at the first failure.

    Parameters
    ----------
    F : car Function ``(state, TD, TBmax, alpha, p_tire, p_car) -> (ode, ...)``
    scenario : Scenario
    x0 : initial state
    p_tire, p_car : parameter vectors
    options : IntegratorOptions
    max_step : largest IDAS step [s], or None

    Returns
    -------
    PhaseRun: the output grid t, states X (n_state x N), inputs U = (TD, TBmax)
    (2 x N), per-phase step statistics, the wall times of the integration and
    of building the integrators (timed apart), success and message.
    """
    p_model = np.concatenate([p_tire, p_car])
    x = np.asarray(x0, dtype=float)
    times, states, inputs, stats = [np.zeros(1)], [x[:, None]], [], []
    t0, success, message = 0.0, True, "integration finished"
    start = time.perf_counter()
    integrators = [
        car_phase_integrator(F, n, options, None if max_step is None else max_step / p.duration)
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
    # Inputs at each grid point: the first phase's start value at t = 0, else the value
    # the phase that ends at that point had there (the next phase starts from it).
    U = np.hstack([inputs[0][:, :1]] + [u[:, 1:] for u in inputs]) if inputs else np.zeros((2, 1))
    return PhaseRun(
        np.concatenate(times), np.hstack(states), U, stats, wall, success, message, build
    )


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
    F: ca.Function,
    scenario: Scenario,
    x0: np.ndarray,
    p_tire: np.ndarray,
    p_car: np.ndarray,
    options: IntegratorOptions,
    max_step: float | None = None,
    *,
    auto: str = "rodas",
) -> PhaseRun:
    """:func:`integrate_phases` (IDAS) or its compiled RODAS twin, by ``options.method``.

    ``"auto"`` means ``auto`` ("rodas" or "idas"); RODAS falls back to IDAS
    under ``"auto"`` when no C compiler builds it (an explicit ``"rodas"``
    raises instead).  The phases' statistics name the method.
    """
    method = auto if options.method == "auto" else options.method
    run = None
    if method == "rodas":
        from ..codegen.variable_step import integrate_phases_rodas

        try:
            run = integrate_phases_rodas(F, scenario, x0, p_tire, p_car, options, max_step)
        except TMeasyError as err:  # no compiler, a failed build, an unwritable cache
            if options.method == "rodas":
                raise
            from ..codegen.kernel_cache import KernelBuildError, fallback_note

            if isinstance(err, KernelBuildError):
                fallback_note(err, "integrating with IDAS, not the compiled RODAS kernel")
            method = "idas"
    if run is None:
        run = integrate_phases(F, scenario, x0, p_tire, p_car, options, max_step)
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
    F = _car_function(TireStructure.of(tire), *profile)
    x0 = np.array(scenario.initial_state(), dtype=float)
    vectors = (tire_vector(tire), car_vector(car))
    run = integrate(F, scenario, x0, *vectors, options or IntegratorOptions())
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


def evaluate_outputs(
    tire,
    car,
    alpha,
    X: np.ndarray,
    U: np.ndarray,
    friction: FrictionProfile | None = None,
    *,
    backend: str = "auto",
    vectors: tuple[np.ndarray, np.ndarray] | None = None,
) -> dict[str, np.ndarray]:
    """Named outputs with units along a trajectory ``X`` (4 x N) with inputs ``U`` (2 x N).

    One evaluation of the quarter car over the whole grid
    (:func:`tmeasy_sym.model.batch.evaluate`): by default the Function compiled
    as a C loop (once per tire structure, on one thread), else
    ``Function.map``; ``backend`` as there.  ``vectors`` are
    (:func:`tire_vector`, :func:`car_vector`) when the caller has them already.
    """
    from ..model.batch import evaluate

    profile = () if friction is None else (friction,)
    structure = TireStructure.of(tire)
    vectors = vectors if vectors is not None else (tire_vector(tire), car_vector(car))
    n = X.shape[1]
    ode, Fx, TB, sxN, Fz, rOmega = evaluate(
        ("quarter_car", structure, friction),
        lambda: _car_function(structure, *profile),
        (0, 1, 2),
        [X.T, U[0], U[1], np.array([alpha], dtype=float), *vectors],
        n,
        backend=backend,
        threads=1,
    )
    return {
        "x [m]": X[0],
        "v [m/s]": X[1],
        "Omega [rad/s]": X[2],
        "xe [m]": X[3],
        "r*Omega [m/s]": rOmega[:, 0],
        "Fx [N]": Fx[:, 0],
        "TB [N m]": TB[:, 0],
        "TD [N m]": U[0],
        "TBmax [N m]": U[1],
        "sxN [-]": sxN[:, 0],
        "Fz [N]": Fz[:, 0],
        "dxe/dt [m/s]": np.ascontiguousarray(ode[:, 3]),
    }
