"""The minimum-distance braking problem: data, parameters, start state, bound.

The quarter car of docs/model/quarter_car.md (states x [m], v [m/s], Omega [rad/s],
xe [m]; TD = 0) brakes on a slope of ``slope_deg`` degrees (positive when the
car drives uphill, x points up the slope) from free rolling at ``v0`` to
rest, with the brake torque TB as the control, -TBmax <= TB <= 0, and
optionally |dTB/dt| <= ``rate``.

Start state (free rolling, brake released)
------------------------------------------
x = 0, v = v0 and (Omega0, xe0) solve, with TB = 0,

    dxe/dt = 0                   (the tire deflection is steady),
    dv/dt = r * dOmega/dt        (wheel and car accelerate alike).

On a slope the rolling car accelerates with a = -m*g*sin(alpha)/(m + Theta/r^2)
and the tire force that spins the wheel up with it, Fx = -Theta*a/r^2 (22 N for
the paper's car on 10 degrees), is held by the deflection xe0 ~ Fx/cx
(1.2e-4 m); Omega0 = v0/r up to the creep slip ~ Fx/dFx0 (2e-4).  On a flat
road Omega0 = v0/r and xe0 = 0 exactly.

End (at the free final time tf)
-------------------------------
v(tf) = 0 and Omega(tf) = 0.  Nothing is asked of the tire: xe(tf) is free,
so the tire is still deflected by about -FxM/cx when the car stops.  The
brake is a dry-friction brake: once the wheel stands it can hold either way
(the OCP's -TBmax <= TB <= 0 only describes a brake acting on a wheel that
turns forward).  After tf the deflected tire springs the car back a little
(a few cm, the 3 Hz hold oscillation of the paper) and the car stays only if
the tire and the brake can hold it: |m*g*sin(alpha)| <= FxM (adhesion; the
same condition as a positive deceleration FxM/m + g*sin(alpha) > 0 downhill)
and r*|m*g*sin(alpha)| <= TBmax.  Even then the TMeasy tire creeps down the
slope at about vN*|m*g*sin(alpha)|/dFx0 (0.3 mm/s on 10 degrees): the
stand-still model has no true sticking.  The stopping distance is the
distance to the first stand-still, x(tf) - x(0); v >= 0 and Omega >= 0 are
kept on the way (the car never reverses to "stop" earlier).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from tmeasy_sym.cache import call_lock, keyed_cache
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.model.functions import car_vector, tire_vector
from tmeasy_sym.params.checks import require_finite as _finite
from tmeasy_sym.params.layout import (
    ParameterLayout,
    ParameterValues,
    TireValues,
    car_layout,
    tire_layout,
)
from tmeasy_sym.params.parameters import QuarterCarParameters, TireParameters
from tmeasy_sym.sim.simulation import structure_key

from ...core.limits import V0_MAX, V0_MIN
from ...core.tire import peak_force
from .model import torque_function
from .road import profile_bound

#: Problem values ahead of p_tire and p_car in the NLP parameter vector.
#: Largest brake capacity [N m]: beyond any road vehicle's wheel brake, and small
#: enough that the NLP's scaled torque and its derivatives stay finite.
TBMAX_MAX = 1e5
#: Largest |dTB/dt| limit [N m/s] (a brake builds its torque in milliseconds at most).
RATE_MAX = 1e7
PROBLEM_PARAMETERS = ("v0", "alpha", "TBmax", "rate")
#: Longest stop [s] posed as a braking maneuver (see :func:`stop_bound`).
MAX_STOP_TIME_S = 60.0


@dataclass(frozen=True, slots=True, kw_only=True)
class BrakingProblem:
    """One braking maneuver; every number here is an NLP parameter.

    Attributes
    ----------
    v0 : float
        Initial speed [m/s], V0_MIN <= v0 <= V0_MAX (0.1 to 100 m/s).  Above
        100 m/s (360 km/h, beyond the highest tire speed rating, 300 km/h) the
        speed-independent TMeasy characteristic describes no real tire.  Below
        0.1 m/s = 2 vN (the paper's fictitious slip velocity) the stop (< 1 mm)
        is shorter than the tire's deflection FxM/cx (18 mm for the paper's
        tire), so "distance to stand-still" is the tire spring's, not braking.
    slope_deg : float
        Slope [deg], positive uphill in the driving direction; |slope_deg| < 90.
        Whether the car can stop there is decided by the physics
        (:func:`stop_bound`), not by a fixed angle.
    TBmax : float
        Brake capacity [N m], in (0, :data:`TBMAX_MAX`]: -TBmax <= TB <= 0.
    rate : float or None
        Limit of |dTB/dt| [N m/s], in (0, :data:`RATE_MAX`]; ``None`` for no limit (TB is then
        the control; with a limit TB is a state and dTB/dt the control).
    slip_margin : float or None
        Keep the longitudinal slip within |sxN| <= (1 - slip_margin)*sxM
        (0 <= slip_margin < 1; default 0.01), i.e. on the stable side of the
        force peak, as ABS does; ``None`` lifts the bound.  Why: the cubic
        characteristic (docs/model/characteristic.md#cubic) is only C1 at sM, its curvature jumps
        there (30x for the paper's tire) and the optimal slip sits exactly
        there; IPOPT then cycles between the two sides for hundreds of
        iterations.  As a bound on the slip variable (:mod:`ocp.core.slip`)
        the interior-point iterates never reach the kink.  Measured on the
        15-case grid at N = 60: without it 2 cases fail (2129 iterations in
        all against 504); where it converges the distance is 0.003 % to
        0.007 % shorter, the cost of the bound.
    friction : FrictionProfile or None
        Road friction along x as a factor on the tire's ``mu``
        (``tmeasy_sym.road.friction.FrictionProfile``, :mod:`.road`): a
        mu-jump; None (default) for uniform ``mu``.  It is structure, not an
        NLP parameter: :func:`.robust.solve_braking` builds on it.
    onset_window : float
        Duration [s] after the brake onset in which the slip bound is lifted
        (default 0.15 s, measured on the initial guess's time scale): there
        the optimum overshoots the slip, or locks the wheel for ~50 ms at
        5 m/s; bounding it too costs 9.3 % of distance at 5 m/s, 0.3 % at
        20 m/s and 0.03 % at 40 m/s (measured, N = 60).
    """

    v0: float = field(default=20.0, metadata={"unit": "m/s"})
    slope_deg: float = field(default=0.0, metadata={"unit": "deg"})
    TBmax: float = field(default=2000.0, metadata={"unit": "N m"})
    rate: float | None = field(default=None, metadata={"unit": "N m/s"})
    slip_margin: float | None = field(default=0.01, metadata={"unit": "-"})
    onset_window: float = field(default=0.15, metadata={"unit": "s"})
    friction: Any = field(default=None, metadata={"unit": "-"})

    def __post_init__(self) -> None:
        if not _finite("v0", self.v0) > 0:
            raise ParameterError("v0", self.v0, "must be > 0")
        if not V0_MIN <= self.v0 <= V0_MAX:
            raise ParameterError(
                "v0",
                self.v0,
                f"must be in [{V0_MIN:g}, {V0_MAX:g}] m/s (a braking maneuver of a road"
                " tire: see BrakingProblem)",
            )
        if not abs(_finite("slope_deg", self.slope_deg)) < 90:
            raise ParameterError("slope_deg", self.slope_deg, "must satisfy |slope_deg| < 90")
        if not 0 < _finite("TBmax", self.TBmax) <= TBMAX_MAX:
            raise ParameterError("TBmax", self.TBmax, f"must lie in (0, {TBMAX_MAX:g}] N m")
        if self.rate is not None and not 0 < _finite("rate", self.rate) <= RATE_MAX:
            raise ParameterError(
                "rate", self.rate, f"must lie in (0, {RATE_MAX:g}] N m/s or be None (no limit)"
            )
        if self.slip_margin is not None and not 0 <= _finite("slip_margin", self.slip_margin) < 1:
            raise ParameterError("slip_margin", self.slip_margin, "must be in [0, 1) or None")
        if not _finite("onset_window", self.onset_window) >= 0:
            raise ParameterError("onset_window", self.onset_window, "must be >= 0")
        if self.friction is not None and not hasattr(self.friction, "levels"):
            raise ParameterError("friction", self.friction, "must be a FrictionProfile or None")

    @property
    def alpha(self) -> float:
        """Slope [rad]."""
        return math.radians(self.slope_deg)

    @property
    def rate_limited(self) -> bool:
        """True if |dTB/dt| is limited (fixes the NLP structure)."""
        return self.rate is not None

    def vector(self) -> np.ndarray:
        """(v0, alpha, TBmax, rate) as the NLP sees them (rate 1 when unused)."""
        rate = 1.0 if self.rate is None else self.rate
        return np.array([self.v0, self.alpha, self.TBmax, rate])


def parameter_vector(problem: BrakingProblem, tire, car) -> np.ndarray:
    """The NLP parameter vector (v0, alpha, TBmax, rate, p_tire, p_car)."""
    return np.concatenate([problem.vector(), tire_vector(tire), car_vector(car)])


def reference_deceleration(tire, tv, cv, alpha):
    """a_ref = FxM(Fz)/m + g*sin(alpha) [m/s^2], Fz = m*g*cos(alpha) (the NLP's scale)."""
    Fz = cv["m"] * cv["g"] * ca.cos(alpha)
    return peak_force(tire, tv, Fz) / cv["m"] + cv["g"] * ca.sin(alpha)


def friction_ratio(tire: TireParameters) -> float:
    """mu/mu0 [-]: road friction over the friction the tire's characteristic belongs to.

    Read as ``getattr(tire, "mu", None) or mu0`` with ``mu0 = getattr(tire, "mu0", 1.0)``,
    so it is 1 for sets without road friction.
    """
    mu0 = getattr(tire, "mu0", 1.0) or 1.0
    mu = getattr(tire, "mu", None) or mu0
    return float(mu) / float(mu0)


@dataclass(frozen=True, slots=True, kw_only=True)
class StopBound:
    """The point-mass bound of the stop and the decelerations it comes from.

    Attributes
    ----------
    distance_m : float
        v0^2 / (2*min(a_grip, a_brake)) [m]; on a friction profile the point-mass
        stop over it, int_0^d min(a_grip(x), a_brake) dx = v0^2/2 (:mod:`.road`).
    limit : str
        "grip" if a_grip <= a_brake, else "brake".
    a_grip, a_brake, a_slide : float
        mu/mu0*FxM(Fz)/m + g*sin(alpha); (TBmax/r + m*g*sin(alpha))/(m + Theta/r^2);
        mu/mu0*min(FxS, FxM)(Fz)/m + g*sin(alpha) (the locked wheel) [m/s^2]; on a
        friction profile at its lowest level.
    stop_time_s : float
        Fastest stop with the torque built at ``rate`` (:func:`ramped_stop_time`) [s].
    """

    distance_m: float
    limit: str
    a_grip: float
    a_brake: float
    a_slide: float
    stop_time_s: float

    @property
    def deceleration(self) -> float:
        """min(a_grip, a_brake) [m/s^2]."""
        return min(self.a_grip, self.a_brake)


class CannotStopError(ParameterError):
    """The car cannot stop: the message starts with "cannot stop:" and names the limit."""

    def __init__(self, field: str, value: object, limit: str, rule: str) -> None:
        super().__init__(field, value, rule)
        self.limit = limit
        self.args = (f"cannot stop: {limit}: {rule} ({field} = {value!r})",)

    def __str__(self) -> str:
        return self.args[0]


def decelerations(problem: BrakingProblem, tire, car) -> tuple[float, float, float]:
    """(a_grip, a_brake, a_slide) [m/s^2] of :class:`StopBound` (no checks).

    On a friction profile, at its lowest level (the refusals and the
    baselines' horizon need the worst deceleration).
    """
    s = math.sin(problem.alpha)
    _, FxM, _, FxS, _ = tire.characteristic_at("x", car.m * car.g * math.cos(problem.alpha))
    k = friction_ratio(tire) * _lowest_factor(problem)
    a_grip = k * FxM / car.m + car.g * s
    a_brake = (problem.TBmax / car.r + car.m * car.g * s) / (car.m + car.Theta / car.r**2)
    a_slide = k * min(FxS, FxM) / car.m + car.g * s
    return a_grip, a_brake, a_slide


def _lowest_factor(problem: BrakingProblem) -> float:
    f = problem.friction
    return 1.0 if f is None else min(level for _, _, level in f.levels())


def ramped_stop_time(problem: BrakingProblem, car, a_max: float) -> float:
    """Fastest point-mass stop [s] with TB(t) = min(rate*t, TBmax) and a <= a_max.

    a(t) = min(a_max, (TB(t)/r + m*g*sin(alpha))/m_eff), m_eff = m + Theta/r^2, rises
    as k*t + c (k = rate/(r*m_eff), c = m*g*sin(alpha)/m_eff) until it reaches a_max at
    t* = (a_max - c)/k; v(t) = v0 - int a dt = 0 gives the time (v0/a_max without a rate).
    """
    if problem.rate is None:
        return problem.v0 / a_max
    m_eff = car.m + car.Theta / car.r**2
    k = problem.rate / (car.r * m_eff)
    c = car.m * car.g * math.sin(problem.alpha) / m_eff
    t_star = (a_max - c) / k
    t = (-c + math.sqrt(c * c + 2 * k * problem.v0)) / k
    if t <= t_star:
        return t
    return t_star + (problem.v0 - (0.5 * k * t_star**2 + c * t_star)) / a_max


def stop_bound(problem: BrakingProblem, tire, car) -> StopBound:
    """The point-mass bound of whichever limit binds; refuses a car that cannot stop.

    Rules (each raises :class:`CannotStopError`, a ParameterError, before any solve):

    - grip: a_grip <= 0, i.e. m*g*|sin(alpha)| >= mu/mu0*FxM(Fz) downhill (the tire
      cannot hold the car on the slope);
    - brake capacity: a_brake <= 0, i.e. TBmax/r <= m*g*|sin(alpha)| downhill;
    - time: the fastest point-mass stop v0/min(a_grip, a_brake) exceeds
      MAX_STOP_TIME_S (named after the binding limit: grip or brake capacity);
    - rate: with a rate limit, the fastest stop with the torque built at ``rate``
      (:func:`ramped_stop_time`) exceeds MAX_STOP_TIME_S.

    MAX_STOP_TIME_S = 60 s: a stop that cannot be done within a minute is no
    emergency braking maneuver; the baselines and the OCP's time scales are sized
    for the stop, so such cases are refused rather than integrated for minutes.
    """
    a_grip, a_brake, a_slide = decelerations(problem, tire, car)
    downhill = f"{car.m * car.g * abs(math.sin(problem.alpha)):.6g} N"
    if not a_grip > 0:
        rule = (
            f"downhill force m*g*|sin(alpha)| = {downhill} >= mu/mu0*FxM ="
            f" {(a_grip - car.g * math.sin(problem.alpha)) * car.m:.6g} N"
        )
        raise CannotStopError("slope_deg", problem.slope_deg, "grip", rule)
    if not a_brake > 0:
        rule = f"TBmax/r = {problem.TBmax / car.r:.6g} N <= m*g*|sin(alpha)| = {downhill}"
        raise CannotStopError("TBmax", problem.TBmax, "brake capacity", rule)
    a, limit = (a_grip, "grip") if a_grip <= a_brake else (a_brake, "brake")
    if problem.v0 / a > MAX_STOP_TIME_S:
        rule = (
            f"the point-mass stop at {a:.4g} m/s^2 needs {problem.v0 / a:.4g} s"
            f" > {MAX_STOP_TIME_S:g} s"
        )
        name = "grip" if limit == "grip" else "brake capacity"
        raise CannotStopError("v0", problem.v0, name, rule)
    t_stop = ramped_stop_time(problem, car, a)
    if t_stop > MAX_STOP_TIME_S:
        rule = (
            f"with the torque built at {problem.rate:g} N m/s the stop needs"
            f" {t_stop:.4g} s > {MAX_STOP_TIME_S:g} s"
        )
        raise CannotStopError("rate", problem.rate, "rate", rule)
    distance = problem.v0**2 / (2.0 * a)
    if problem.friction is not None:
        distance = _profile_distance(problem, tire, car, a_brake)
    return StopBound(
        distance_m=distance,
        limit=limit,
        a_grip=a_grip,
        a_brake=a_brake,
        a_slide=a_slide,
        stop_time_s=t_stop,
    )


def _profile_distance(problem, tire, car, a_brake: float) -> float:
    """:func:`profile_bound` of a :class:`~.problem.BrakingProblem` with a friction profile.

    a_grip(f) = f*mu/mu0*FxM(Fz)/m + g*sin(alpha) at the factor f on mu.
    """
    s = math.sin(problem.alpha)
    FxM = tire.characteristic_at("x", car.m * car.g * math.cos(problem.alpha))[1]
    k = friction_ratio(tire)
    return profile_bound(
        problem.v0, lambda f: k * f * FxM / car.m + car.g * s, problem.friction, a_brake
    )


def lower_bound(problem: BrakingProblem, tire: TireParameters, car: QuarterCarParameters):
    """Point-mass lower bound v0^2 / (2*min(a_grip, a_brake)) [m] (:func:`stop_bound`)."""
    return stop_bound(problem, tire, car).distance_m


def check_can_stop(problem: BrakingProblem, tire, car) -> float:
    """min(a_grip, a_brake) [m/s^2]; raises :class:`CannotStopError` (:func:`stop_bound`)."""
    return stop_bound(problem, tire, car).deceleration


def free_rolling_residual(tire: TireParameters, friction=None) -> ca.Function:
    """Residual of the free-rolling start: ``(state, alpha, p_tire, p_car) -> res[2]``.

    On the road ``friction`` (a friction profile, None: uniform ``mu``).

    ``res = (dxe/dt * cx/FxM, (dv/dt - r*dOmega/dt)/g)`` with TB = TD = 0, both
    dimensionless [1/s] and [-]; zero at the start state (module docstring).
    """
    S = ca.SX
    F = torque_function(tire, friction)
    state, alpha = S.sym("state", 4), S.sym("alpha")
    pt, pc = S.sym("p_tire", F.size1_in(4)), S.sym("p_car", F.size1_in(5))
    tv, cv = TireValues.from_vector(tire, pt), ParameterValues.from_vector(car_layout(), pc)
    ode = F(state, 0.0, 0.0, alpha, pt, pc)[0]
    res = ca.vertcat(ode[3] * tv["cx"] / tv["FxM"], (ode[1] - cv["r"] * ode[2]) / cv["g"])
    return ca.Function(
        "free_rolling",
        [state, alpha, pt, pc],
        [res],
        ["state", "alpha", "p_tire", "p_car"],
        ["res"],
    )


_ROLLING = keyed_cache("ocp.problems.braking.problem._ROLLING")


def _rolling_solver(tire: TireParameters, friction) -> ca.Function:
    key = (structure_key(tire), friction)
    if key not in _ROLLING:
        _ROLLING[key] = _build_rolling_solver(tire, friction)
    return _ROLLING[key]


def _build_rolling_solver(tire: TireParameters, friction) -> ca.Function:
    R = free_rolling_residual(tire, friction)
    z = ca.SX.sym("z", 2)  # (Omega*r/v0 - 1, xe)
    layout = _rolling_layout(tire)
    par = ca.SX.sym("par", layout.size)
    v0, alpha = (layout.unpack(par)[n] for n in ("v0", "alpha"))
    pt, pc = layout.part(par, "tire"), layout.part(par, "car")
    r = layout.unpack(par)["r"]
    state = ca.vertcat(0.0, v0, v0 / r * (1 + z[0]), z[1] * 1e-3)
    g = R(state, alpha, pt, pc)
    return ca.rootfinder("rolling", "newton", {"x": z, "p": par, "g": g}, {"abstol": 1e-13})


def _rolling_layout(tire: TireParameters) -> ParameterLayout:
    """Layout of the free-rolling solver's parameter: (v0, alpha), p_tire, p_car."""
    start = ParameterLayout.group("start", ("v0", "alpha"))
    return ParameterLayout.concat(start, tire_layout(tire), car_layout())


def free_rolling_state(problem: BrakingProblem, tire, car) -> np.ndarray:
    """The start state (x, v, Omega, xe) = (0, v0, Omega0, xe0) [m, m/s, rad/s, m]."""
    solver = _rolling_solver(tire, problem.friction)
    start = {"v0": problem.v0, "alpha": problem.alpha}
    par = _rolling_layout(tire).pack(start=start, tire=tire, car=car)
    with call_lock(solver):
        z = np.array(solver([0.0, 0.0], par)).ravel()
    return np.array([0.0, problem.v0, problem.v0 / car.r * (1 + z[0]), z[1] * 1e-3])
