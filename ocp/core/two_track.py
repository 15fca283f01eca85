"""The two-track vehicle as its OCPs see it: parameters, scaled model, solver settings.

The vehicle is :func:`tmeasy_sym.model.vehicle_functions.two_track_function`
in its torque-brake form (``brake="torque"``, load transfer as a DAE): the
controls are the steering angle delta of the front wheels and the four brake
torques TB_i in [-TBmax, 0] (negative opposes the spin); the drive torques
are zero.  The two-track stop (:mod:`ocp.problems.two_track_braking`) and the
lane change (:mod:`ocp.problems.lane_change`) build their NLPs on it: Radau
collocation (:func:`ocp.core.transcription.radau_interval` of
:func:`scaled_rhs`, the mesh and per-interval time copies of
:mod:`ocp.core.transcription`) with one parameter vector P
(:func:`nlp_layout`), IPOPT with :func:`vehicle_solver_options`.

Scaled states z (24): X/x_ref, Y/1 m, psi/0.1 rad, vx/v0, vy/(1 m/s),
r/(0.2 rad/s), the slip variables sigma_i/sxM, xe_i/(FxM/cx),
ye_i/(FyM/cy), psie_i/(0.01 rad) and the algebraic accelerations
(ax, ay)/a_ref (rows :data:`ROW`).  As for the quarter car
(:mod:`ocp.core.slip`) the wheel state is the slip variable

    sigma_i = (rD*Omega_i - vcx_i) / (rD*Omega_i + vN),   vcx_i = vx - r*y_i,

the slip of wheel i against the longitudinal velocity of its corner in the
vehicle frame (a change of variables; the model is evaluated at the exact
Omega_i).  Scales: a_ref = sum_i k_i*FxM(Fz_i)/m with the static loads
Fz_i and the side's friction factor k_i (the point-mass deceleration of
:func:`ocp.problems.two_track_braking.problem.lower_bound`),
x_ref = v0^2/(2*a_ref), t_ref = v0/a_ref; FxM, FyM, sxM at the mean static
load m*g/4 and the mean friction.  The controls are delta/(0.1 rad) and
TB_i/TBmax.  Every scale is an expression of the NLP parameters P, so one
solver serves any speed, road and vehicle values.
"""

from __future__ import annotations

import math
from dataclasses import replace

import casadi as ca
import numpy as np

from tmeasy_sym.model.vehicle import ALGEBRAIC, STATES
from tmeasy_sym.model.vehicle_functions import two_track_function, two_track_layout
from tmeasy_sym.model.vehicle_loads import LEFT, WHEELS, wheel_loads, wheel_positions
from tmeasy_sym.params.layout import ParameterLayout, ParameterValues, TireValues
from tmeasy_sym.params.vehicles import vehicle_layout, vehicle_vector

from .options import SolverOptions
from .problem import State
from .slip import SIGMA_MAX, SlipVariable, slip_rate, slip_variable, wheel_speed
from .tire import peak_force, peak_slip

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


#: Rows of the scaled state: positions, velocities, slips, deflections, accelerations.
ROW = {"X": 0, "Y": 1, "psi": 2, "vx": 3, "vy": 4, "r": 5, "sigma": 6, "xe": 10, "ye": 14,
       "psie": 18}  # fmt: skip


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


def rolling_start(vehicle, v0: float, yaw_rate: float = 0.0) -> np.ndarray:
    """Physical start state: vx = v0, wheels rolling freely, tires undeflected."""
    from tmeasy_sym.sim.vehicle_maneuvers import rolling_state

    return np.array(rolling_state(vehicle, v0, yaw_rate), dtype=float)


def wheel_names() -> tuple[str, ...]:
    """Wheel labels (fl, fr, rl, rr)."""
    return WHEELS


def scaled_columns(states: dict, acc, sc: dict, vp) -> np.ndarray:
    """Scaled state columns (NS x n) of physical trajectories ``states`` (name -> array)."""
    X = np.array([np.asarray(states[n], dtype=float) for n in STATES])
    X[3] = np.maximum(X[3], 0.0)
    cols = [np.array(scaled_start(ca.DM(X[:, k]), sc, vp)).ravel() for k in range(X.shape[1])]
    Z = np.array(cols).T
    Z[NX : NX + 2] = np.asarray(acc, dtype=float) / sc["a"]
    return Z


def numeric_vehicle(vehicle) -> dict:
    """The vehicle's model values by name (numbers)."""
    return {n: getattr(vehicle, n) for n in vehicle.model_names()}


#: MUMPS's ordering for the vehicle: AMD (0), as the quarter car's.  Measured at 20 m/s on the
#: HMMWV with the bore and aligning torques (22 states; structured derivatives compiled;
#: iterations, IPOPT s, one process on an idle machine), AMD against METIS (5): N = 100
#: mu-split 0.8/0.2 57 it 7.5 s against 69 it 10.8 s, uniform 0.8 49 it 11.1 s against 60 it
#: 13.1 s.  (Without the torques, 20 states, METIS had been ahead on mu-split: 72 it 5.3 s
#: against 207 it 14.0 s from the linear guess.)
VEHICLE_PIVOT_ORDER = 0


#: The vehicle's barrier start and regularization decrease: those its figures were measured
#: with (the quarter car's before its defaults became 1e-6 and 0.1).
VEHICLE_BARRIER = {"mu_init": 1e-5, "perturb_dec_fact": None}


def vehicle_solver_options(**options) -> SolverOptions:
    """The vehicle's default solver options: no raising, MUMPS ordering VEHICLE_PIVOT_ORDER,
    the barrier settings VEHICLE_BARRIER."""
    defaults = {"throw": False, "mumps_pivot_order": VEHICLE_PIVOT_ORDER, **VEHICLE_BARRIER}
    return SolverOptions(**{**defaults, **options})


#: IPOPT options of the mirror start's polish (:func:`polish`).
POLISH_IPOPT = (("bound_push", 1e-9), ("bound_frac", 1e-9), ("least_square_init_duals", "yes"))


def polish(solver: SolverOptions) -> SolverOptions:
    """``solver`` for a start that is already an optimum: the mirror image of the side-swapped
    problem's answer (:func:`ocp.problems.two_track_braking.starts.mirror_guess`).

    IPOPT's defaults push such a start off its bounds and away (initial barrier
    1e-5): measured at N = 60, HMMWV, 20 m/s, 0.2/0.8 from the mirror of the
    0.8/0.2 answer (50.181141 m), 96 iterations to another local optimum,
    50.180011 m, so the two sides disagreed.  Started with the barrier at 1e-8,
    the bounds pushed by 1e-9 only and least-squares multipliers, IPOPT stays:
    12 iterations to 50.181141 m (the same to 1e-14), and the two sides give
    mirrored answers.
    """
    return replace(solver, mu_init=1e-8, ipopt=(*POLISH_IPOPT, *solver.ipopt))


def slip_variables(x, P, sc: dict, vp, rolling_start: bool = False, locked_speed=None) -> tuple:
    """The four wheels' slip variables, each against its corner's speed vx - r*y_i
    (``x`` the model's states, ``P`` the parameters, ``sc`` and ``vp`` the scales and
    the vehicle's values as expressions of P; ``rolling_start``: every wheel rolls
    freely at t = 0, sigma_i(0) = 0; ``locked_speed``: SlipVariable's lower bound of
    sigma, the slip of a wheel locked at that speed): the
    :class:`~ocp.core.slip.SlipVariable` of the core problems of the vehicle (its stop,
    its lane change)."""
    return tuple(_slip(i, w, x, P, sc, vp, rolling_start, locked_speed)
                 for i, w in enumerate(WHEELS))  # fmt: skip


def _slip(i: int, wheel: str, x, P, sc: dict, vp, rolling_start: bool, locked_speed):
    """Wheel i's slip variable against its corner's speed vx - r*y_i."""
    _, y = wheel_positions(vp)[i]
    vx, r = x[STATES.index("vx")], x[STATES.index("r")]
    return SlipVariable(
        wheel=f"Omega_{wheel}",
        speed=ca.Function(f"corner_{wheel}", [x, P], [vx - r * y]),
        radius="rD",
        vN=ca.Function("vN", [P], [sc["vN"]]),
        peak_slip=ca.Function("sxM", [P], [sc["sigma"]]),
        margin=None,
        sigma_max=SIGMA_MAX,
        rolling_start=rolling_start,
        locked_speed=locked_speed,
    )


#: The controls of the vehicle's core problems (delta, TB_i); the drive torques are zero.
CORE_CONTROLS = ("delta", *(f"TB_{w}" for w in WHEELS))
#: Bounds of the vehicle's NLPs (the stop's and the lane change's): |vy| [m/s], |r|
#: [rad/s], |xe|, |ye| in their scales, |psie| [rad], |ax|, |ay| in a_ref.
VY_MAX, R_MAX, DEFLECTION, PSIE_MAX, ACC_MAX = 5.0, 2.0, 5.0, 0.5, 3.0


def core_vehicle(tire):
    """What the vehicle's core problems share (its stop, its lane change), as a namespace:
    ``P`` (the symbols of :func:`nlp_layout`'s parameters), ``sc``, ``pr`` and ``vp`` (the
    scales, the problem's and the vehicle's values, expressions of P), ``of_p(name, expr)``
    (a Function of P), ``x`` and ``u`` (the model's states and controls, CORE_CONTROLS),
    ``model`` (``(x, z, u, p) -> (ode, alg)``: the DAE with torque brakes, no drive
    torque), ``algebraic`` (the states ax, ay within ACC_MAX a_ref) and ``tb`` (TBmax as a
    Function of P)."""
    from types import SimpleNamespace

    layout = nlp_layout(tire)
    P = ca.SX.sym("P", layout.size)
    sc = scales(tire, P)
    pr, _, _, vp = values(tire, P)

    def of_p(name: str, expr) -> ca.Function:
        return ca.Function(name, [P], [expr])

    x, z = ca.SX.sym("x", len(STATES)), ca.SX.sym("z", len(ALGEBRAIC))
    u = ca.SX.sym("u", len(CORE_CONTROLS))
    F = two_track_function(tire, "SX", "dae", "torque")
    road, p_tire, p_vehicle = (layout.part(P, g) for g in ("road", "tire", "vehicle"))
    ode, alg = F(x, z, ca.vertcat(u[0], 0.0, 0.0, 0.0, 0.0, u[1:]), road, p_tire, p_vehicle)[:2]
    model = ca.Function("two_track", [x, z, u, P], [ode, alg], ["x", "z", "u", "p"],
                        ["ode", "alg"])  # fmt: skip
    algebraic = tuple(
        State(name=n, scale=of_p("a_ref", sc["a"]), lower=of_p(f"{n}_lo", -ACC_MAX * sc["a"]),
              upper=of_p(f"{n}_hi", ACC_MAX * sc["a"]), unit="m/s^2")
        for n in ALGEBRAIC
    )  # fmt: skip
    tb = of_p("TBmax", vp["TBmax"])
    return SimpleNamespace(layout=layout, P=P, sc=sc, pr=pr, vp=vp, of_p=of_p, x=x, u=u,
                           model=model, algebraic=algebraic, tb=tb)  # fmt: skip


def vehicle_state(name: str, sc: dict, of_p, vx: tuple, start=None, end=None) -> State:
    """The model state ``name`` of a vehicle core problem: its scale (the slip variable's
    in place of Omega's in the NLP), the NLPs' bounds (``vx`` = (lower, upper) of vx,
    quantities), its ``start`` and ``end`` values."""
    scale = {"X": sc["x"], "Y": sc["Y"], "psi": sc["psi"], "vx": sc["v"], "vy": sc["vy"],
             "r": sc["r"]}  # fmt: skip
    lower, upper = -math.inf, math.inf
    stem = name.split("_")[0]
    if name in scale:
        q = scale[name]
    elif stem == "Omega":
        q = sc["v"] / sc["rD"]  # replaced by the slip variable's sxM in the NLP
    elif stem in ("xe", "ye"):
        q = sc[stem]
        lower, upper = of_p(f"{name}_lo", -DEFLECTION * q), of_p(f"{name}_hi", DEFLECTION * q)
    else:  # psie
        q = sc["psie"]
        lower, upper = -PSIE_MAX, PSIE_MAX
    if name == "vx":
        lower, upper = vx
    elif name == "vy":
        lower, upper = -VY_MAX, VY_MAX
    elif name == "r":
        lower, upper = -R_MAX, R_MAX
    scale_q = float(q) if isinstance(q, (int, float)) else of_p(f"{name}_scale", q)
    return State(name=name, scale=scale_q, lower=lower, upper=upper, start=start, end=end)
