"""Baselines of the braking OCP, with the same car, start state, brake and limits.

Both are closed loops of tmeasy_sym's quarter car with its dry-friction brake
(``quarter_car_function``: the brake *capacity* is the input, the brake
holds the wheel at stand-still), integrated with IDAS from the free-rolling
start:

- :func:`locked_wheel`: full brake, capacity TBmax from t = 0 (the wheel
  locks where TBmax > r*FxS, and the tire slides at about FxS; a weak brake
  only decelerates the rolling wheel);
- :func:`slip_controller`: an ABS-like slip-tracking controller that sets the
  capacity (brake pressure),

      TB_des = r*Fx + Theta*(1 + s_target)*a/r - K*(sxN - s_target),
      capacity = clip(-TB_des, 0, TBmax),   K = omega_c*Theta*(v + vN)/r,

  with s_target = -sxM (braking), a = (Fx - m*g*sin(alpha))/m the car's
  deceleration and a bandwidth omega_c [rad/s].  The first two terms are the
  torque that keeps r*Omega/v constant (feed-forward from the measured tire
  force), the last one the slip feedback with a speed-scheduled gain.

With a rate limit the capacity is a state c that follows the commanded one
with a time constant RATE_TAU, its rate clipped to +-rate:
dc/dt = clip((capacity - c)/RATE_TAU, -rate, rate), c(0) = 0, so the brake
torque (which is -c while the wheel turns) never changes faster than the
OCP allows.  Without a limit the capacity is applied at once.

The integration runs in chunks of at most CHUNK_S and is cut at the stop,
the first crossing of v = 0 (linear interpolation between output points of
at most 2 ms); it gives up only at :func:`horizon`, 1.5 times the stopping
time at the worst deceleration (grip, sliding at mu/mu0*min(FxS, FxM), and
brake, whichever of them is positive and smallest) plus the torque build-up
time TBmax/rate plus 0.5 s.  :func:`lower_bound_distance` is the point-mass
bound of :mod:`.problem`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from tmeasy_sym.cache import call_lock, keyed_cache
from tmeasy_sym.errors import IntegratorError, SimulationError
from tmeasy_sym.model.functions import quarter_car_function
from tmeasy_sym.params.layout import ParameterLayout, car_layout, tire_layout
from tmeasy_sym.params.parameters import QuarterCarParameters, TireParameters
from tmeasy_sym.sim.results import ResultMixin
from tmeasy_sym.sim.simulation import evaluate_outputs, structure_key
from tmeasy_sym.sundials import captured, failure

from .model import torque_function
from .problem import (
    BrakingProblem,
    free_rolling_state,
    friction_ratio,
    lower_bound,
    stop_bound,
)

#: Bandwidth of the slip controller [rad/s].
SLIP_BANDWIDTH = 100.0
#: Time constant [s] of the rate-limited brake capacity.
RATE_TAU = 1e-3
#: Longest integration chunk [s] and its output points.
CHUNK_S, CHUNK_POINTS = 0.5, 250


@dataclass(frozen=True, slots=True, kw_only=True)
class BaselineRun(ResultMixin):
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
    success, status, message :
        A run that did not stop raises instead, so these say "stopped".
    """

    PLOT_PANELS = (("v [m/s]", "r*Omega [m/s]"), ("sxN [-]",), ("Fx [N]",), ("TB [N m]",))

    name: str
    stopping_distance_m: float
    stopping_time_s: float
    t: np.ndarray
    outputs: dict[str, np.ndarray]
    success: bool = True
    status: str = "stopped"
    message: str = ""

    def _extra_dict(self) -> dict:
        return {
            "name": self.name,
            "stopping_distance_m": self.stopping_distance_m,
            "stopping_time_s": self.stopping_time_s,
        }


def horizon(problem: BrakingProblem, tire, car) -> float:
    """Give-up time [s] of a baseline (module docstring); refuses what cannot stop."""
    b = stop_bound(problem, tire, car)
    a = min(x for x in (b.a_grip, b.a_brake, b.a_slide) if x > 0)
    ramp = 0.0 if problem.rate is None else problem.TBmax / problem.rate
    return 1.5 * problem.v0 / a + ramp + 0.5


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
    """Full brake (capacity TBmax, built at ``rate``) from the free-rolling start."""
    return closed_loop_run(problem, tire=tire, car=car, law="full")


_SLIP_LAWS = keyed_cache("ocp.problems.braking.baselines._SLIP_LAWS")


def slip_control_law(tire: TireParameters, friction=None) -> ca.Function:
    """``(state, s_target, bandwidth, TBmax, alpha, p_tire, p_car) -> capacity`` [N m].

    On the road ``friction`` (a friction profile, None: uniform ``mu``).
    """
    key = (structure_key(tire), friction)
    if key not in _SLIP_LAWS:
        _SLIP_LAWS[key] = _slip_control_law(tire, friction)
    return _SLIP_LAWS[key]


def _slip_control_law(tire: TireParameters, friction) -> ca.Function:
    F = torque_function(tire, friction)
    x, s_t, wc, TBmax, alpha = (
        ca.SX.sym(n, k)
        for n, k in (("state", 4), ("s_target", 1), ("bandwidth", 1), ("TBmax", 1), ("alpha", 1))
    )
    pt, pc = ca.SX.sym("p_tire", F.size1_in(4)), ca.SX.sym("p_car", F.size1_in(5))
    _, Fx, _, sxN, _, _ = F(x, 0.0, 0.0, alpha, pt, pc)
    car = car_layout().unpack(pc)
    m, Theta, r, g = (car[n] for n in ("m", "Theta", "r", "g"))
    vN = tire_layout(tire).unpack(pt)["vN"]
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
    return tire_layout(tire).index(name)


_LOOPS = keyed_cache("ocp.problems.braking.baselines._LOOPS")

#: Closed-loop parameters ahead of p_tire and p_car.
LOOP_PARAMETERS = ("s_target", "bandwidth", "TBmax", "alpha", "rate", "duration")


def _closed_loop(tire: TireParameters, law: str, rate_limited: bool, friction):
    """(chunk integrator, capacity Function) of a closed loop on a road, cached."""
    key = (structure_key(tire), friction, law, rate_limited)
    if key not in _LOOPS:
        _LOOPS[key] = _build_loop(tire, law, rate_limited, friction)
    return _LOOPS[key]


def _build_loop(tire: TireParameters, law: str, rate_limited: bool, friction):
    control, car_f = slip_control_law(tire, friction), _car_function(tire, friction)
    layout = _loop_layout(tire)
    x = ca.SX.sym("x", 5 if rate_limited else 4)
    par = ca.SX.sym("par", layout.size)
    named = layout.unpack(par)
    s_t, wc, TBmax, alpha, rate, T = (named[n] for n in LOOP_PARAMETERS)
    pt, pc = layout.part(par, "tire"), layout.part(par, "car")
    wanted = TBmax if law == "full" else control(x[:4], s_t, wc, TBmax, alpha, pt, pc)
    if rate_limited:
        cap = x[4]
        rates = [ca.fmin(ca.fmax((wanted - cap) / RATE_TAU, -rate), rate)]
    else:
        cap, rates = wanted, []
    ode = T * ca.vertcat(car_f(x[:4], 0.0, cap, alpha, pt, pc)[0], *rates)
    grid = np.linspace(0.0, 1.0, CHUNK_POINTS + 1)[1:]
    opts = {"reltol": 1e-8, "abstol": 1e-10, "max_num_steps": 200_000}
    integrator = ca.integrator(
        f"{law}_loop", "idas", {"x": x, "p": par, "ode": ode}, 0.0, grid, opts
    )
    capacity = ca.Function("capacity", [x, par], [cap], ["x", "par"], ["capacity"])
    return integrator, capacity


def closed_loop_run(
    problem: BrakingProblem,
    *,
    tire: TireParameters,
    car: QuarterCarParameters,
    law: str,
    s_target: float = 0.0,
    bandwidth: float = SLIP_BANDWIDTH,
) -> BaselineRun:
    """Integrate a closed loop (``law`` "full" or "slip") in chunks up to its stop."""
    name = "locked wheel" if law == "full" else "slip controller"
    T = horizon(problem, tire, car)
    dt = min(CHUNK_S, T / 2)
    integrator, capacity = _closed_loop(tire, law, problem.rate_limited, problem.friction)
    rate = 1.0 if problem.rate is None else problem.rate
    values = (s_target, bandwidth, problem.TBmax, problem.alpha, rate, dt)
    loop = dict(zip(LOOP_PARAMETERS, values, strict=True))
    par = _loop_layout(tire).pack(loop=loop, tire=tire, car=car)
    x = free_rolling_state(problem, tire, car)
    if problem.rate_limited:
        x = np.append(x, 0.0)
    chunks, t_end = [x[:, None]], 0.0
    while True:
        try:
            with call_lock(integrator), captured() as messages:  # one thread at a time
                X = np.array(integrator(x0=x, p=par)["xf"])
        except RuntimeError as err:
            raise IntegratorError(f"{name}: IDAS failed: {failure(err, messages)}") from None
        chunks.append(X)
        t_end += dt
        x = X[:, -1]
        if np.any(X[1] <= 0.0) or t_end >= T:
            break
    X = np.hstack(chunks)
    t = np.linspace(0.0, t_end, X.shape[1])
    cap = np.array(capacity.map(X.shape[1])(X, par)).ravel()
    U = np.vstack([0 * cap, cap])
    road = () if problem.friction is None else (problem.friction,)
    # Bit for bit the CasADi Function ("exact": the vectorized kernel without its
    # reciprocals and folded coefficients, which differ by a few ulps): the OCP's
    # starts and baselines are made from these numbers, and its search can take
    # another path on a few ulps (issue 24's slow case: another local optimum at
    # N = 320).
    out = evaluate_outputs(tire, car, problem.alpha, X[:4], U, *road, backend="exact")
    return _cut_at_stop(name, t, {k: out[k] for k in _KEYS})


def _car_function(tire: TireParameters, friction) -> ca.Function:
    """The quarter car with its dry-friction brake on the road ``friction``."""
    road = () if friction is None else (friction,)
    return quarter_car_function(tire, "SX", *road)


def _loop_layout(tire: TireParameters) -> ParameterLayout:
    """Layout of the closed loop's parameter: controller values, p_tire, p_car."""
    loop = ParameterLayout.group("loop", LOOP_PARAMETERS)
    return ParameterLayout.concat(loop, tire_layout(tire), car_layout())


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
        v0, slope, TBmax and the rate limit.
    tire, car : parameters
    s_target : float, optional
        Target slip sxN [-], default -sxM*mu/mu0 at the load m*g*cos(alpha) (the
        peak slip on the road; on a friction profile that of the uniform ``mu``).
    bandwidth : float
        omega_c of the slip feedback [rad/s].
    """
    if s_target is None:
        Fz = car.m * car.g * math.cos(problem.alpha)
        s_target = -friction_ratio(tire) * tire.characteristic_at("x", Fz)[2]  # sM*mu/mu0
    return closed_loop_run(
        problem, tire=tire, car=car, law="slip", s_target=s_target, bandwidth=bandwidth
    )


def lower_bound_distance(
    problem: BrakingProblem, *, tire: TireParameters, car: QuarterCarParameters
) -> float:
    """Point-mass lower bound v0^2 / (2*min(a_grip, a_brake)) [m] (:mod:`.problem`)."""
    return lower_bound(problem, tire, car)
