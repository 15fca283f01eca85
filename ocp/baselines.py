"""Baselines of the braking OCP, with the same car and the same start state.

- :func:`locked_wheel`: tmeasy_sym's IDAS simulation with the dry-friction
  brake at a capacity far above r*FxM from t = 0 (the wheel locks at once and
  the tire slides at about FxS).
- :func:`slip_controller`: an ABS-like slip-tracking controller that sets the
  brake *capacity* (brake pressure) of the same dry-friction brake,

      TB_des = r*Fx + Theta*(1 + s_target)*a/r - K*(sxN - s_target),
      capacity = clip(-TB_des, 0, TBmax),   K = omega_c*Theta*(v + vN)/r,

  with s_target = -sxM (braking), a = (Fx - m*g*sin(alpha))/m the car's
  deceleration and a bandwidth omega_c [rad/s].  The first two terms are the
  torque that keeps r*Omega/v constant (feed-forward from the measured tire
  force), the last one the slip feedback with a speed-scheduled gain.  The
  dry-friction brake makes the torque oppose the spin and hold the wheel at
  stand-still, so the closed loop may be integrated through the stop.
- :func:`lower_bound_distance`: the point-mass bound of :mod:`ocp.problem`.

Each simulation runs to a fixed horizon (1.5 times the point-mass stopping
time plus 0.5 s) and the stop is the first crossing of v = 0 (linear
interpolation on an output grid of at most 2 ms).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from tmeasy_sym.cache import call_lock, keyed_cache
from tmeasy_sym.errors import SimulationError
from tmeasy_sym.model.functions import car_vector, quarter_car_function, tire_vector
from tmeasy_sym.params.parameters import QuarterCarParameters, TireParameters
from tmeasy_sym.sim.scenario import Phase, Scenario
from tmeasy_sym.sim.simulation import evaluate_outputs, simulate, structure_key

from .model import torque_function
from .problem import BrakingProblem, check_can_stop, free_rolling_state, lower_bound

#: Locked-wheel brake capacity as a multiple of r*FxM.
LOCK_FACTOR = 10.0
#: Bandwidth of the slip controller [rad/s].
SLIP_BANDWIDTH = 100.0


@dataclass(frozen=True, slots=True, kw_only=True)
class BaselineRun:
    """A simulated braking run up to its first stand-still.

    Attributes
    ----------
    name : str
    stopping_distance_m, stopping_time_s : float
        x and t at the first v = 0 [m], [s].
    t : ndarray
        Time [s] up to the stop.
    outputs : dict
        ``"x [m]"``, ``"v [m/s]"``, ``"r*Omega [m/s]"``, ``"xe [m]"``, ``"sxN [-]"``,
        ``"Fx [N]"``, ``"TB [N m]"`` along ``t``.
    """

    name: str
    stopping_distance_m: float
    stopping_time_s: float
    t: np.ndarray
    outputs: dict[str, np.ndarray]


def horizon(problem: BrakingProblem, tire, car) -> float:
    """Simulation horizon [s]: 1.5 point-mass stopping times plus 0.5 s."""
    return 1.5 * problem.v0 / check_can_stop(problem, tire, car) + 0.5


def _cut_at_stop(name: str, t: np.ndarray, outputs: dict) -> BaselineRun:
    v = outputs["v [m/s]"]
    below = np.nonzero(v[1:] <= 0.0)[0]
    if below.size == 0:
        raise SimulationError(f"{name}: the car did not stop within {t[-1]:.3g} s")
    i = int(below[0]) + 1
    w = v[i - 1] / (v[i - 1] - v[i])
    ts = t[i - 1] + w * (t[i] - t[i - 1])
    cut = {k: np.append(y[:i], y[i - 1] + w * (y[i] - y[i - 1])) for k, y in outputs.items()}
    return BaselineRun(
        name=name,
        stopping_distance_m=float(cut["x [m]"][-1]),
        stopping_time_s=float(ts),
        t=np.append(t[:i], ts),
        outputs=cut,
    )


_KEYS = ("x [m]", "v [m/s]", "r*Omega [m/s]", "xe [m]", "sxN [-]", "Fx [N]", "TB [N m]")


def locked_wheel(
    problem: BrakingProblem, *, tire: TireParameters, car: QuarterCarParameters
) -> BaselineRun:
    """Locked-wheel braking from the free-rolling start (tmeasy_sym ``simulate``)."""
    x0 = free_rolling_state(problem, tire, car)
    FxM = tire.characteristic_at("x", car.m * car.g * math.cos(problem.alpha))[1]
    T = horizon(problem, tire, car)
    scenario = Scenario(
        name="locked wheel",
        alpha_deg=problem.slope_deg,
        phases=(Phase(label="locked", duration=T, TBmax=LOCK_FACTOR * car.r * FxM),),
        v0=float(x0[1]),
        Omega0=float(x0[2]),
        xe0=float(x0[3]),
        output_step=min(2e-3, T / 2000),
    )
    result = simulate(scenario, tire=tire, car=car)
    return _cut_at_stop("locked wheel", result.t, {k: result.outputs[k] for k in _KEYS})


_SLIP_CACHE = keyed_cache("ocp.baselines._SLIP_CACHE")


def slip_control_law(tire: TireParameters) -> ca.Function:
    """``(state, s_target, bandwidth, TBmax, alpha, p_tire, p_car) -> capacity`` [N m]."""
    F = torque_function(tire)
    x, s_t, wc, TBmax, alpha = (
        ca.SX.sym(n, k)
        for n, k in (("state", 4), ("s_target", 1), ("bandwidth", 1), ("TBmax", 1), ("alpha", 1))
    )
    pt, pc = ca.SX.sym("p_tire", F.size1_in(4)), ca.SX.sym("p_car", F.size1_in(5))
    _, Fx, _, sxN, _, _ = F(x, 0.0, 0.0, alpha, pt, pc)
    m, Theta, r, g = pc[0], pc[1], pc[2], pc[3]
    vN = pt[tire_index(tire, "vN")]
    a = (Fx - m * g * ca.sin(alpha)) / m
    gain = wc * Theta * (ca.fabs(x[1]) + vN) / r
    desired = r * Fx + Theta * (1 + s_t) * a / r - gain * (sxN - s_t)
    capacity = ca.fmin(ca.fmax(-desired, 0.0), TBmax)
    return ca.Function(
        "slip_control",
        [x, s_t, wc, TBmax, alpha, pt, pc],
        [capacity],
        ["state", "s_target", "bandwidth", "TBmax", "alpha", "p_tire", "p_car"],
        ["capacity"],
    )


def tire_index(tire: TireParameters, name: str) -> int:
    """Position of ``name`` in the tire vector."""
    from tmeasy_sym.model.combined import model_parameter_names

    return model_parameter_names(tire).index(name)


def _closed_loop(tire: TireParameters, n: int) -> ca.Function:
    key = (structure_key(tire), n)
    if key not in _SLIP_CACHE:
        law, car_f = slip_control_law(tire), quarter_car_function(tire, "SX")
        x = ca.MX.sym("x", 4)
        par = ca.MX.sym("par", 5 + law.size1_in(5) + law.size1_in(6))
        s_t, wc, TBmax, alpha, T = (par[i] for i in range(5))
        pt, pc = par[5 : 5 + law.size1_in(5)], par[5 + law.size1_in(5) :]
        cap = law(x, s_t, wc, TBmax, alpha, pt, pc)
        ode = T * car_f(x, 0.0, cap, alpha, pt, pc)[0]
        grid = np.linspace(0.0, 1.0, n + 1)[1:]
        opts = {"reltol": 1e-8, "abstol": 1e-10, "max_num_steps": 200_000}
        _SLIP_CACHE[key] = ca.integrator(
            "slip_loop", "idas", {"x": x, "p": par, "ode": ode}, 0.0, grid, opts
        )
    return _SLIP_CACHE[key]


def slip_controller(
    problem: BrakingProblem,
    *,
    tire: TireParameters,
    car: QuarterCarParameters,
    s_target: float | None = None,
    bandwidth: float = SLIP_BANDWIDTH,
) -> BaselineRun:
    """Slip-tracking (ABS-like) braking from the free-rolling start.

    Parameters
    ----------
    problem : BrakingProblem
        v0, slope and TBmax (the rate limit is not used).
    tire, car : parameters
    s_target : float, optional
        Target slip sxN [-], default -sxM at the load m*g*cos(alpha).
    bandwidth : float
        omega_c of the slip feedback [rad/s].
    """
    Fz = car.m * car.g * math.cos(problem.alpha)
    if s_target is None:
        s_target = -tire.characteristic_at("x", Fz)[2]
    T = horizon(problem, tire, car)
    n = 500 * math.ceil(T / 1.0)
    x0 = free_rolling_state(problem, tire, car)
    par = np.concatenate(
        [
            [s_target, bandwidth, problem.TBmax, problem.alpha, T],
            tire_vector(tire),
            car_vector(car),
        ]
    )
    try:
        loop = _closed_loop(tire, n)
        with call_lock(loop):  # one IDAS integrator is not safe in two threads at once
            X = np.array(loop(x0=x0, p=par)["xf"])
    except RuntimeError as err:
        raise SimulationError(f"slip controller: IDAS failed: {err}") from None
    X = np.hstack([x0[:, None], X])
    t = np.linspace(0.0, T, n + 1)
    law = slip_control_law(tire).map(n + 1)
    cap = np.array(
        law(
            X,
            s_target,
            bandwidth,
            problem.TBmax,
            problem.alpha,
            tire_vector(tire),
            car_vector(car),
        )
    ).ravel()
    out = evaluate_outputs(tire, car, problem.alpha, X, np.vstack([0 * cap, cap]))
    return _cut_at_stop("slip controller", t, {k: out[k] for k in _KEYS})


def lower_bound_distance(
    problem: BrakingProblem, *, tire: TireParameters, car: QuarterCarParameters
) -> float:
    """Point-mass lower bound v0^2 / (2*(FxM(Fz)/m + g*sin(alpha))) [m]."""
    return lower_bound(problem, tire, car)
