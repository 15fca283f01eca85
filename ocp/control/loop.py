"""The closed loop: the NMPC (or the slip controller) braking the IDAS plant.

:func:`run_abs` is the entry: the same case as ``tmeasy braking`` (a
:class:`~ocp.problems.braking.problem.BrakingProblem` with its true road), the controller
sampled at ``NmpcOptions.sample_s``, the plant stepped per sample with the
held capacity (:class:`~ocp.control.plant.Plant`), the measured state with
Gaussian noise ``noise`` (a fraction of each state's scale: the point-mass
distance v0^2/(2*a_ref), v0, v0/r, FxM/cx).  The run goes to the first
v <= STOP_SPEED (the stop, interpolated there as the baselines do at v = 0) and then ``hold_s``
longer with the controller still running, to see that the car stays.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from tmeasy_sym.errors import ParameterError, SimulationError
from tmeasy_sym.params.parameters import QuarterCarParameters, TireParameters
from tmeasy_sym.sim.results import ResultMixin

from ..problems.braking.baselines import horizon as give_up_time
from ..problems.braking.problem import (
    BrakingProblem,
    free_rolling_state,
    friction_ratio,
    stop_bound,
)
from .formulation import Model, initial_estimate, kernel_layout
from .kernel import compiled_step
from .options import EstimatorOptions, NmpcOptions
from .plant import Plant, measure
from .step import step_function

#: Time [s] the run goes on after the stop, the controller running (the hold).
HOLD_S = 0.5
#: Speed [m/s] at or below which the car counts as stopped.  Not 0: a controller that
#: lands softly brings v down to the creep of the held wheel (the stand-still model's:
#: vN*m*g*sin(alpha)/dF0, 0.3 mm/s for the paper car on -10 deg) without crossing 0, and
#: the stop would never be seen.  The distance to v = 0 is v^2/(2a) shorter than to this
#: speed, 2e-7 m at 3 m/s^2.
STOP_SPEED = 1e-3
#: Speed [m/s] above which a slip beyond the sliding slip counts as a locked wheel.
LOCK_SPEED = 1.0
#: Largest |x - x(stop)| [m] during the hold of a car that holds (the tire springs back
#: by about FxM/cx, 1.8 cm for the paper tire, and oscillates for a few seconds).
HOLD_TOLERANCE = 0.05


@dataclass(frozen=True, slots=True, kw_only=True)
class AbsRun(ResultMixin):
    """A closed-loop stop.

    Attributes
    ----------
    controller : str
        "nmpc" or "slip".
    stopping_distance_m, stopping_time_s : float
        x and t where v first reaches STOP_SPEED [m], [s].
    t : ndarray
        Sample times [s], up to the stop plus the hold.
    outputs : dict
        ``"x [m]"``, ``"v [m/s]"``, ``"r*Omega [m/s]"``, ``"xe [m]"``,
        ``"sxN [-]"``, ``"Fx [N]"``, ``"TB [N m]"``, ``"capacity [N m]"``,
        ``"mu [-]"`` (the true road's), ``"mu estimate [-]"``.
    step_us : ndarray
        Wall time of each sample's controller work [us] (plant excluded).
    hold_drift_m : float
        |x(end) - x(stop)| after the hold [m].
    held : bool
        The car stayed within HOLD_TOLERANCE of its stop during the hold.
    wheel_lock_time_s : float
        Time with v > 1 m/s and |sxN| above the true road's sliding slip [s].
    """

    controller: str
    stopping_distance_m: float
    stopping_time_s: float
    t: np.ndarray
    outputs: dict[str, np.ndarray]
    step_us: np.ndarray
    hold_drift_m: float
    held: bool
    wheel_lock_time_s: float
    options: NmpcOptions = field(default_factory=NmpcOptions)
    success: bool = True
    status: str = "stopped"
    message: str = ""

    PLOT_PANELS = (("v [m/s]", "r*Omega [m/s]"), ("sxN [-]",), ("mu [-]", "mu estimate [-]"))

    def _extra_dict(self) -> dict:
        return {"controller": self.controller, "stopping_distance_m": self.stopping_distance_m}


class Controller:
    """The NMPC: the compiled (or CasADi VM) step and its state between samples."""

    def __init__(self, problem, tire, car, options, estimator, noise, compiled=True):
        self.function = step_function(tire, options, estimator)
        self.step = compiled_step(self.function) if compiled else self._vm
        layout = kernel_layout(tire)
        scenario = scenario_values(problem, tire, car, noise)
        self.par = layout.pack(scenario=scenario, tire=tire, car=car)
        par = ca.SX.sym("par", layout.size)
        self.scale = np.array(ca.Function("s", [par], [Model(tire, par).scales()])(self.par))
        self.scale = self.scale.ravel()
        self.mu0 = estimator.mu_guess if estimator.mu_guess is not None else float(tire.mu)
        floor = max(noise, estimator.measurement_floor)
        self.P = np.diag([*(floor * self.scale) ** 2, estimator.mu_sigma0**2]).ravel()
        self.u = np.zeros(options.nodes)
        self.z = None
        self.capacity = 0.0
        self.refused = 0

    def _vm(self, *args):
        return [np.array(v).ravel() for v in self.function(*args)]

    def __call__(self, y: np.ndarray) -> tuple[float, float]:
        """(capacity [N m], mu estimate) for the measured state y."""
        if self.z is None:
            self.z = initial_estimate(y, self.mu0)
        cap, self.z, self.P, self.u, _, ok, _ = self.step(
            y, self.capacity, self.z, self.P, self.u, self.par
        )
        self.refused += int(ok[0] == 0)
        self.capacity = float(cap[0])
        return self.capacity, float(self.z[4])


def run_abs(
    problem: BrakingProblem,
    *,
    tire: TireParameters,
    car: QuarterCarParameters,
    controller: str = "nmpc",
    options: NmpcOptions | None = None,
    estimator: EstimatorOptions | None = None,
    noise: float = 0.0,
    seed: int = 0,
    compiled: bool = True,
    hold_s: float = HOLD_S,
) -> AbsRun:
    """Brake the plant to stand-still with the controller in the loop.

    Parameters
    ----------
    problem : BrakingProblem
        v0 [m/s], slope, TBmax [N m] and the true road (``friction``); no rate limit.
    tire, car : parameters
    controller : str
        "nmpc" (this package) or "slip" (the slip controller of
        :mod:`ocp.problems.braking.baselines`, sampled and held like the NMPC, with perfect Fx).
    options, estimator : NmpcOptions, EstimatorOptions
    noise : float
        Standard deviation of the measurement noise, a fraction of each
        state's scale (module docstring), in [0, 0.2].
    seed : int
        Seed of the noise.
    compiled : bool
        Run the generated C step (default) or the same Function in CasADi's VM.
    hold_s : float
        Time [s] to go on after the stop.

    Raises
    ------
    ParameterError
        An unknown controller, a noise out of range, a rate limit.
    SimulationError
        The car did not stop within the baselines' give-up time.
    """
    options = options or NmpcOptions()
    estimator = estimator or EstimatorOptions()
    if controller not in ("nmpc", "slip"):
        raise ParameterError("controller", controller, "must be 'nmpc' or 'slip'")
    if not (math.isfinite(noise) and 0 <= noise <= 0.2):
        raise ParameterError("noise", noise, "must be in [0, 0.2]")
    if problem.rate is not None:
        raise ParameterError("rate", problem.rate, "the closed loop has no rate limit")
    plant = Plant(tire, car, problem.friction, problem.alpha, options.sample_s)
    if controller == "nmpc":
        law = Controller(problem, tire, car, options, estimator, noise, compiled)
        scale = law.scale
    else:
        law = _SlipLaw(problem, tire, car)
        scale = _scales(problem, tire, car)
    rng = np.random.default_rng(seed)
    x = free_rolling_state(problem, tire, car)
    T = give_up_time(problem, tire, car)
    Ts = options.sample_s
    states, caps, mus, times = [x], [], [], []
    stop_k = None
    k = 0
    while True:
        y = measure(x, scale, noise, rng)
        t0 = time.perf_counter_ns()
        cap, mu = law(y)
        times.append((time.perf_counter_ns() - t0) / 1e3)
        caps.append(cap)
        mus.append(mu)
        x = plant.step(x, cap)
        states.append(x)
        k += 1
        if stop_k is None and x[1] <= STOP_SPEED:
            stop_k = k
        if stop_k is not None and (k - stop_k) * Ts >= hold_s:
            break
        if stop_k is None and k * Ts > T:
            raise SimulationError(f"{controller}: the car did not stop within {T:.3g} s")
    caps.append(caps[-1])
    mus.append(mus[-1])
    return _result(
        controller, plant, problem, tire, car, options, states, caps, mus, times, stop_k
    )


def scenario_values(problem: BrakingProblem, tire, car, noise: float) -> dict[str, float]:
    """The scenario part of the step's parameter vector (:data:`~.formulation.SCENARIO`):
    TBmax and alpha of ``problem``, the scales v_ref = v0 and x_ref = the point-mass
    distance v0^2/(2*max(a_grip, 0.5)), and the measurement noise (a fraction of the scales).
    """
    b = stop_bound(problem, tire, car)
    return {
        "TBmax": problem.TBmax,
        "alpha": problem.alpha,
        "v_ref": problem.v0,
        "x_ref": problem.v0**2 / (2 * max(b.a_grip, 0.5)),
        "noise": noise,
    }


def _scales(problem, tire, car) -> np.ndarray:
    layout = kernel_layout(tire)
    p = layout.pack(scenario=scenario_values(problem, tire, car, 0.0), tire=tire, car=car)
    par = ca.SX.sym("par", layout.size)
    return np.array(ca.Function("s", [par], [Model(tire, par).scales()])(p)).ravel()


class _SlipLaw:
    """The slip controller of :mod:`ocp.problems.braking.baselines`, sampled (mu not estimated)."""

    def __init__(self, problem, tire, car) -> None:
        from tmeasy_sym.model.functions import car_vector, tire_vector

        from ..problems.braking.baselines import SLIP_BANDWIDTH, slip_control_law

        Fz = car.m * car.g * math.cos(problem.alpha)
        s_target = -friction_ratio(tire) * tire.characteristic_at("x", Fz)[2]
        law = slip_control_law(tire, problem.friction)
        self.args = (s_target, SLIP_BANDWIDTH, problem.TBmax, problem.alpha)
        self.law, self.pt, self.pc = law, tire_vector(tire), car_vector(car)
        self.mu = float(tire.mu)

    def __call__(self, y):
        cap = float(self.law(y, *self.args, self.pt, self.pc))
        return cap, self.mu


def _result(controller, plant, problem, tire, car, options, states, caps, mus, times, stop_k):
    X = np.array(states).T
    cap = np.array(caps)
    t = np.arange(X.shape[1]) * options.sample_s
    out = plant.evaluate(X, cap)
    v = X[1]
    i = stop_k
    w = (v[i - 1] - STOP_SPEED) / (v[i - 1] - v[i]) if v[i - 1] != v[i] else 1.0
    d_stop = float(X[0, i - 1] + w * (X[0, i] - X[0, i - 1]))
    t_stop = float(t[i - 1] + w * (t[i] - t[i - 1]))
    mu_true = float(tire.mu) * (
        np.ones_like(t) if problem.friction is None else np.asarray(problem.friction(X[0]))
    )
    Fz = car.m * car.g * math.cos(problem.alpha)
    sliding = tire.characteristic_at("x", Fz)[4] * mu_true / getattr(tire, "mu0", 1.0)
    locked = (v > LOCK_SPEED) & (np.abs(out["sxN [-]"]) > sliding)
    outputs = {
        "x [m]": X[0],
        "v [m/s]": v,
        "r*Omega [m/s]": X[2] * plant.p_car[2],
        "xe [m]": X[3],
        **out,
        "capacity [N m]": cap,
        "mu [-]": mu_true,
        "mu estimate [-]": np.array(mus),
    }
    drift = float(abs(X[0, -1] - d_stop))
    held = bool(np.max(np.abs(X[0, i:] - d_stop)) < HOLD_TOLERANCE)
    return AbsRun(
        controller=controller,
        stopping_distance_m=d_stop,
        stopping_time_s=t_stop,
        t=t,
        outputs=outputs,
        step_us=np.array(times),
        hold_drift_m=drift,
        held=held,
        wheel_lock_time_s=float(np.count_nonzero(locked[:-1]) * options.sample_s),
        options=options,
    )
