"""The two-track vehicle's minimum-distance stop: problem, parameters and scaled model.

The vehicle is :func:`tmeasy_sym.model.vehicle_functions.two_track_function`
in its torque-brake form (``brake="torque"``, load transfer as a DAE): the
controls are the steering angle delta of the front wheels and the four brake
torques TB_i in [-TBmax, 0] (negative opposes the spin); the drive torques
are zero.  The NLP (:mod:`.nlp`) is the quarter car's Radau
collocation (:func:`ocp.core.transcription.radau_interval`, the same mesh and
per-interval time copies); this module gives it the scaled right-hand side.

Scaled states z (24): X/x_ref, Y/1 m, psi/0.1 rad, vx/v0, vy/(1 m/s),
r/(0.2 rad/s), the slip variables sigma_i/sxM, xe_i/(FxM/cx),
ye_i/(FyM/cy), psie_i/(0.01 rad) and the algebraic accelerations
(ax, ay)/a_ref.  As for the
quarter car (:mod:`ocp.core.slip`) the wheel state is the slip variable

    sigma_i = (rD*Omega_i - vcx_i) / (rD*Omega_i + vN),   vcx_i = vx - r*y_i,

the slip of wheel i against the longitudinal velocity of its corner in the
vehicle frame (a change of variables; the model is evaluated at the exact
Omega_i).  Scales: a_ref = sum_i k_i*FxM(Fz_i)/m with the static loads
Fz_i and the side's friction factor k_i (the point-mass deceleration of
:func:`lower_bound`), x_ref = v0^2/(2*a_ref), t_ref = v0/a_ref; FxM, FyM,
sxM at the mean static load m*g/4 and the mean friction.  The controls are
delta/(0.1 rad) and TB_i/TBmax.  Every scale is an expression of the NLP
parameters P, so one solver serves any speed, road and vehicle values.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from tmeasy_sym.errors import ParameterError
from tmeasy_sym.model.vehicle import STATES
from tmeasy_sym.model.vehicle_functions import two_track_function, two_track_layout
from tmeasy_sym.model.vehicle_loads import LEFT, WHEELS, wheel_loads, wheel_positions
from tmeasy_sym.params.checks import require_finite
from tmeasy_sym.params.layout import ParameterLayout, ParameterValues, TireValues
from tmeasy_sym.params.vehicles import vehicle_layout, vehicle_vector

from ...core.limits import V0_MAX, V0_MIN
from ...core.slip import slip_rate, slip_variable, wheel_speed
from ...core.tire import peak_force, peak_slip

#: Values ahead of (road, p_tire, p_vehicle) in P: half lane width [m], arc radius [m]
#: (0 on the straight) and the start state (:data:`~tmeasy_sym.model.vehicle.STATES`).
PROBLEM = ("half_lane", "radius", "steer_weight", *(f"start_{n}" for n in STATES))
#: Weight of the steering level in the objective on a mirror-symmetric stop (a straight
#: lane, the same friction on both sides), 0 otherwise (:func:`steer_weight`).
STEER_WEIGHT = 1e-4
#: Model states (:data:`~tmeasy_sym.model.vehicle.STATES`, 22); the scaled state z has
#: them (the slip variables in place of the spins), then the algebraic (ax, ay).
NX = len(STATES)
NS, NALG, NU = NX + 2, 2, 5
#: Fixed scales of Y [m], psi [rad], vy [m/s], r [rad/s] and delta [rad].
FIXED = {"Y": 1.0, "psi": 0.1, "vy": 1.0, "r": 0.2, "delta": 0.1, "psie": 0.01}
PATHS = ("straight", "circle")


@dataclass(frozen=True, slots=True, kw_only=True)
class VehicleBrakingProblem:
    """A minimum-distance stop of the two-track vehicle.

    Attributes
    ----------
    v0 : float
        Speed at the brake onset [m/s], V0_MIN to V0_MAX.
    mu_left, mu_right : float
        Friction factors of the road's left (+y) and right side on the tire's
        ``mu`` [-], > 0.
    lane_width : float
        Width W [m] > 0 of the lane: the centre of gravity keeps |e| <= W/2,
        e its offset from the lane's centre line (Y on the straight, the
        distance from the arc in a curve).
    curve_radius : float or None
        Radius [m] of a left curve about (0, R) (the start on it, at steady
        cornering), None for the straight road along X.
    """

    v0: float = field(default=20.0, metadata={"unit": "m/s"})
    mu_left: float = field(default=1.0, metadata={"unit": "-"})
    mu_right: float = field(default=1.0, metadata={"unit": "-"})
    lane_width: float = field(default=3.5, metadata={"unit": "m"})
    curve_radius: float | None = field(default=None, metadata={"unit": "m"})

    def __post_init__(self) -> None:
        if not V0_MIN <= require_finite("v0", self.v0) <= V0_MAX:
            raise ParameterError("v0", self.v0, f"must be in [{V0_MIN:g}, {V0_MAX:g}] m/s")
        for name in ("mu_left", "mu_right", "lane_width"):
            if not require_finite(name, getattr(self, name)) > 0:
                raise ParameterError(name, getattr(self, name), "must be > 0")
        radius = self.curve_radius
        if radius is not None and not require_finite("curve_radius", radius) > 0:
            raise ParameterError("curve_radius", self.curve_radius, "must be > 0 or None")

    @property
    def path(self) -> str:
        """``"straight"`` or ``"circle"`` (fixes the NLP's structure)."""
        return "straight" if self.curve_radius is None else "circle"

    def mirrored(self) -> VehicleBrakingProblem:
        """The same stop with the road's sides swapped (a straight road only)."""
        return replace(self, mu_left=self.mu_right, mu_right=self.mu_left)


def nlp_layout(tire) -> ParameterLayout:
    """Layout of P: group ``"problem"`` (:data:`PROBLEM`), then road, tire, vehicle."""
    return ParameterLayout.concat(
        ParameterLayout.group("problem", PROBLEM), two_track_layout(tire)
    )


def parameter_vector(problem, tire, vehicle, start) -> np.ndarray:
    """P of ``problem`` for this tire and vehicle, from the physical start state."""
    from tmeasy_sym.model.functions import tire_vector

    head = [0.5 * problem.lane_width, problem.curve_radius or 0.0, steer_weight(problem),
            *np.ravel(start)]  # fmt: skip
    road = [0.0, 0.0, problem.mu_left, problem.mu_right]
    return np.concatenate([head, road, tire_vector(tire), np.ravel(vehicle_vector(vehicle))])


def steer_weight(problem) -> float:
    """STEER_WEIGHT on a mirror-symmetric stop, else 0 (the objective's steering term).

    On a straight lane with the same friction on both sides the stop is
    mirror-symmetric, and its optimum steers straight ahead (delta = 0); the
    lateral states (half of the NLP) stay at zero and the reduced Hessian is
    nearly singular in them, so IPOPT factorized 3.6 times per iteration.
    A term weight*sum(delta_s^2) has zero value and zero gradient at that
    optimum (it stays a KKT point of the same value) and adds the curvature
    the lateral directions lack.  Measured (HMMWV, 20 m/s, 0.8, N = 100,
    bench_vehicle_ocp.py): 37 iterations and 5.5 s against 49 to 79 and
    10.8 to 16.4 s without it, the same 28.4980 m.  On
    mu-split and in a curve the optimum steers, where the term would bias
    it (1e-5 lengthened the mu-split stop by 4e-5 relative): 0 there.
    """
    symmetric = problem.path == "straight" and problem.mu_left == problem.mu_right
    return STEER_WEIGHT if symmetric else 0.0


def values(tire, P) -> tuple[dict, dict, TireValues, ParameterValues]:
    """(problem, road, tire values, vehicle values) of P (numbers or expressions)."""
    layout = nlp_layout(tire)
    named = layout.unpack(P)
    tv = TireValues.from_vector(tire, layout.part(P, "tire"))
    vp = ParameterValues.from_vector(vehicle_layout(), layout.part(P, "vehicle"))
    road = {n: named[n] for n in ("alpha", "beta", "mu_left", "mu_right")}
    return {n: named[n] for n in PROBLEM}, road, tv, vp


def peak_deceleration(tire, tv, vp, road):
    """sum_i k_i*FxM(Fz_i)/m [m/s^2]: each wheel's peak force at its static load."""
    g = vp["g"]
    loads = wheel_loads(vp, 0.0, 0.0, 0.0, 0.0, g)
    total = 0.0
    for i, Fz in enumerate(loads):
        k = road["mu_left"] if LEFT[i] else road["mu_right"]
        total = total + k * peak_force(tire, tv, Fz)
    return total / vp["m"]


def scales(tire, P) -> dict:
    """Scales of states, controls and time from P (module docstring)."""
    problem, road, tv, vp = values(tire, P)
    v0 = problem["start_vx"]
    a_ref = peak_deceleration(tire, tv, vp, road)
    k = 0.5 * (road["mu_left"] + road["mu_right"])
    mean = replace(tv, values={**tv.values, "mu": tv["mu"] * k})
    Fz = vp["m"] * vp["g"] / 4.0
    FyM = (
        peak_force(tire, _lateral(mean), Fz) if tire.has_axis("y") else peak_force(tire, mean, Fz)
    )
    cy = tv["cy"] if "cy" in tv.values else tv["cx"]
    return {
        "x": v0**2 / (2 * a_ref),
        "v": v0,
        "time": v0 / a_ref,
        "a": a_ref,
        "sigma": peak_slip(tire, mean, Fz),
        "xe": peak_force(tire, mean, Fz) / tv["cx"],
        "ye": FyM / cy,
        "TB": vp["TBmax"],
        "vN": tv["vN"],
        "rD": vp["rD"],
        **FIXED,
    }


def _lateral(tv: TireValues) -> TireValues:
    """Tire values whose x characteristic is the y one (for :func:`peak_force`)."""
    from tmeasy_sym.params.parameters import TireParameters

    swapped = {**tv.values}
    for suffix in ("", "_2") if tv.structure.load_dependent else ("",):
        x_names = TireParameters.characteristic_names("x", suffix)
        y_names = TireParameters.characteristic_names("y", suffix)
        for nx, ny in zip(x_names, y_names, strict=True):
            swapped[nx] = tv[ny]
    return replace(tv, values=swapped)


def state_scale(sc: dict):
    """Column of the NS state scales (module docstring)."""
    head = [sc["x"], sc["Y"], sc["psi"], sc["v"], sc["vy"], sc["r"]]
    wheels = [*[sc["sigma"]] * 4, *[sc["xe"]] * 4, *[sc["ye"]] * 4, *[sc["psie"]] * 4]
    return ca.vertcat(*head, *wheels, sc["a"], sc["a"])


def corner_speeds(vp, vx, r) -> list:
    """vcx_i = vx - r*y_i [m/s] of the four corners."""
    return [vx - r * yi for _, yi in wheel_positions(vp)]


def physical(z, sc: dict, vp) -> tuple:
    """(x (the NX model states, Omega in rad/s), (ax, ay)) of one scaled column z."""
    q = z * state_scale(sc)
    vcx = corner_speeds(vp, q[3], q[5])
    Omega = [wheel_speed(vcx[i], q[6 + i], sc["rD"], sc["vN"]) for i in range(4)]
    return ca.vertcat(q[:6], *Omega, q[10:NX]), q[NX : NX + 2]


def scaled_start(x0, sc: dict, vp):
    """Scaled column z (NS) of the physical start state x0 (NX; accelerations 0)."""
    vcx = corner_speeds(vp, x0[3], x0[5])
    sigma = [slip_variable(vcx[i], x0[6 + i], sc["rD"], sc["vN"]) for i in range(4)]
    q = ca.vertcat(x0[:6], *sigma, x0[10:NX], 0.0, 0.0)
    return q / state_scale(sc)


def controls(u, sc: dict):
    """The model's inputs (delta, TD_i = 0, TB_i) of the scaled controls u (5)."""
    return ca.vertcat(u[0] * sc["delta"], 0.0, 0.0, 0.0, 0.0, u[1:5] * sc["TB"])


def scaled_rhs(tire) -> ca.Function:
    """``(z, u, P) -> dz``: scaled derivatives (per t_ref), then the scaled algebraic residuals."""
    F = two_track_function(tire, "SX", "dae", "torque")
    layout = nlp_layout(tire)
    z, u, P = ca.SX.sym("z", NS), ca.SX.sym("u", NU), ca.SX.sym("P", layout.size)
    sc = scales(tire, P)
    vp = values(tire, P)[3]
    x, acc = physical(z, sc, vp)
    road_vec, pt, pv = (layout.part(P, g) for g in ("road", "tire", "vehicle"))
    ode, alg = F(x, acc, controls(u, sc), road_vec, pt, pv)[:2]
    vcx = corner_speeds(vp, x[3], x[5])
    dvcx = corner_speeds(vp, ode[3], ode[5])
    dsigma = [
        slip_rate(vcx[i], x[6 + i], dvcx[i], ode[6 + i], sc["rD"], sc["vN"]) for i in range(4)
    ]
    rates = ca.vertcat(ode[:6], *dsigma, ode[10:NX])
    dz = ca.vertcat(sc["time"] * rates / state_scale(sc)[:NX], alg / sc["a"])
    return ca.Function("two_track_scaled_rhs", [z, u, P], [dz], ["z", "u", "P"], ["dz"])


def scales_function(tire) -> ca.Function:
    """``P -> scales`` as a Function (outputs named as :func:`scales`)."""
    P = ca.SX.sym("P", nlp_layout(tire).size)
    sc = scales(tire, P)
    return ca.Function("two_track_scales", [P], list(sc.values()), ["P"], list(sc))


def lower_bound(problem: VehicleBrakingProblem, tire, vehicle) -> float:
    """v0^2/(2*a) [m] with a = sum_i k_i*FxM(Fz_i)/m at the static loads (docs/ocp.md)."""
    total = 0.0
    for i, Fz in enumerate(vehicle.static_loads()):
        k = problem.mu_left if LEFT[i] else problem.mu_right
        total += k * tire.characteristic_at("x", Fz)[1] * tire.mu / tire.mu0
    return problem.v0**2 / (2.0 * total / vehicle.m)


def rolling_start(vehicle, v0: float, yaw_rate: float = 0.0) -> np.ndarray:
    """Physical start state: vx = v0, wheels rolling freely, tires undeflected."""
    from tmeasy_sym.sim.vehicle_maneuvers import rolling_state

    return np.array(rolling_state(vehicle, v0, yaw_rate), dtype=float)


def wheel_names() -> tuple[str, ...]:
    """Wheel labels (fl, fr, rl, rr)."""
    return WHEELS
