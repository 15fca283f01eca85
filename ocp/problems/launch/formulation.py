"""The launch as an :class:`ocp.core.OptimalControlProblem`, its starts and its mesh.

The slip handling (why, with measured figures: :mod:`ocp.problems.launch`'s
docstring): by default the wheel speed Omega is the state and the slip is
free; "bounded" and "variable" (:class:`ocp.core.SlipVariable`) are the
alternatives that were measured.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from ocp.core import (
    Control,
    Cost,
    EndTime,
    Guess,
    OptimalControlProblem,
    SlipVariable,
    State,
    Transcription,
)
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.model.functions import tire_vector

from .problem import (
    LaunchBound,
    LaunchProblem,
    launch_bound,
    launch_model,
    load_functions,
    parameter_values,
    tire_quantities,
)

#: The slip handlings :func:`launch_ocp` offers (module docstring of ocp.problems.launch).
SLIP_HANDLINGS = ("free", "bounded", "variable")
#: The onset window [s] of "bounded" and "variable" (the slip is free in it).
ONSET = 0.5
#: The slip bound after the window: (1 - MARGIN)*sxM/hx.
MARGIN = 0.01
#: Default mesh: intervals, and the refinement at the start (1 + GRADING times smaller).
NODES, GRADING, GRADING_WIDTH = 40, 8.0, 0.03
#: Lowest r*Omega in units of the speed scale: 0 makes the rate-limited uphill start
#: infeasible (the wheel rolls back before TD holds it), and a wide bound costs iterations
#: (paper tire, flat, T = 2 s, N = 40, the grip start: 27 iterations with 0, 35 with 0.01,
#: 160 with 0.3, 224 with 5; on hmmwv +10 deg 43, 29, 35).
ROLL_BACK = 0.01
#: The grip start's end time over the bound's, for a distance (measured, N = 40, paper and
#: hmmwv at -10, 0, +10 deg: 37 to 67 iterations with 1.05, 24 to 99 with 1.0).
GRIP_TIME = 1.05
#: Starts of the driver, in order (:func:`guess`).
STARTS = ("grip", "rolling")


def roll_back(problem: LaunchProblem, car, v_max: float) -> float:
    """How far [rad/s] the wheel may turn backwards: ROLL_BACK*v_max/r, and uphill with a
    rate limit R the spin the patch gives the free wheel while TD ramps up to the torque
    that holds the car, TH = r*m*g*sin(alpha): Theta*dOmega/dt = R*t - TH until t = TH/R,
    so TH^2/(2*R*Theta), taken twice.

    Measured (paper tire, +10 deg, R = 5000 N m/s: TH^2/(2*R*Theta) = 3.5 rad/s against
    the 0.42 rad/s of ROLL_BACK alone): the launch of 2 s and to 16 m ended
    Infeasible_Problem_Detected (with 1500 and 3000 N m) or at the iteration limit.
    """
    base = ROLL_BACK * v_max / car.r
    if problem.rate is None or problem.alpha <= 0.0:
        return base
    hold = car.r * car.m * car.g * math.sin(problem.alpha)
    return base + 2.0 * hold**2 / (2.0 * problem.rate * car.Theta)


def transcription(nodes: int | None = None) -> Transcription:
    """The launch's mesh: N intervals (default NODES) refined at the start."""
    return Transcription(nodes=nodes or NODES, grading=GRADING, grading_width=GRADING_WIDTH)


def launch_ocp(
    problem: LaunchProblem, tire, car, *, slip: str = "free", onset: float = ONSET
) -> tuple[OptimalControlProblem, LaunchBound]:
    """The core problem of ``problem`` and its point-mass bound.

    ``slip``: "free" (default) the wheel speed Omega is the state and the
    slip is not bounded; "bounded" Omega the state and sxN <= (1 -
    MARGIN)*sxM/hx after the window [0, ``onset``] s as a linear
    inequality; "variable" the slip variable sigma as the state, free up
    to |sigma*hx| <= 0.98 in the window and bounded alike after it.
    """
    if slip not in SLIP_HANDLINGS:
        raise ParameterError("slip", slip, f"must be one of {', '.join(SLIP_HANDLINGS)}")
    bound = launch_bound(problem, tire, car)
    model, names = launch_model(tire)
    values = parameter_values(problem, tire, car)
    q = tire_quantities(tire, tire_vector(tire), car.m * car.g * math.cos(problem.alpha))
    if problem.maximize_distance:
        T = problem.time
        d_ref = bound.distance_m
        end_time = EndTime(value=T)
        x_end = None
        mayer_x = ca.SX.sym("x", 4)
        mayer = ca.Function(
            "distance", [mayer_x, ca.SX.sym("T"), ca.SX.sym("p", len(names))], [-mayer_x[0]]
        )
        cost = Cost(mayer=mayer, scale=d_ref)
    else:
        T = bound.time_s
        d_ref = problem.distance
        end_time = EndTime(guess=1.05 * T, lower=0.5 * T, upper=20.0 * T, scale=T)
        x_end = problem.distance
        Ts = ca.SX.sym("T")
        mayer = ca.Function("time", [ca.SX.sym("x", 4), Ts, ca.SX.sym("p", len(names))], [Ts])
        cost = Cost(mayer=mayer, scale=T)
    a = bound.acceleration
    v_max = max(a * T, 1.0)
    xe_ref = float(q["FxM"]) / tire.cx
    # the wheel may roll back a little (uphill, while a rate-limited TD builds up); the slip
    # variable's map needs Omega >= 0
    omega_min = 0.0 if slip == "variable" else -roll_back(problem, car, v_max)
    states = (
        State(
            name="x",
            scale=max(d_ref, 1.0),
            lower=-0.1 * d_ref,
            upper=10 * d_ref + 10,
            start=0.0,
            end=x_end,
            unit="m",
        ),
        State(name="v", scale=v_max, lower=-0.5 * v_max, upper=5 * v_max, start=0.0, unit="m/s"),
        State(name="Omega", scale=v_max / car.r, lower=omega_min, start=0.0, unit="rad/s"),
        State(
            name="xe",
            scale=xe_ref,
            lower=-3 * xe_ref,
            upper=3 * xe_ref,
            start=car.m * car.g * math.sin(problem.alpha) / tire.cx,
            unit="m",
        ),
    )
    control = Control(
        name="TD",
        lower=-problem.TDmax,
        upper=problem.TDmax,
        rate=problem.rate,
        start=0.0 if problem.rate is not None else None,
        unit="N m",
    )
    fn = load_functions(tire)
    handling = None
    if slip != "free":
        handling = SlipVariable(
            wheel="Omega",
            speed="v",
            radius="r",
            vN="vN",
            hx=fn["hx"],
            peak_slip=fn["sxM"],
            onset=onset,
            margin=MARGIN,
            sigma_max=0.98,
            variable=slip == "variable",
        )
    core = OptimalControlProblem(
        model=model,
        states=states,
        controls=(control,),
        parameters=names,
        values=values,
        end_time=end_time,
        cost=cost,
        slip=handling,
        name="launch",
    )
    return core, bound


def guess(problem: LaunchProblem, tire, car, bound: LaunchBound, kind: str = "grip") -> Guess:
    """A start: ``"grip"`` the point mass at the bound with the wheel at 0.9*sxM,
    ``"rolling"`` half the bound's acceleration on a rolling wheel.

    For a distance, the guess reaches it at its end time: GRIP_TIME times the
    bound's time (grip), sqrt(2) times (rolling).
    """
    if problem.maximize_distance:
        T = problem.time
        a = bound.acceleration * (1.0 if kind == "grip" else 0.5)
    else:  # the guess reaches the distance at its end time
        T = bound.time_s * (GRIP_TIME if kind == "grip" else math.sqrt(2.0))
        a = 2.0 * problem.distance / T**2
    t = np.linspace(0.0, T, 201)
    q = tire_quantities(tire, tire_vector(tire), car.m * car.g * math.cos(problem.alpha))
    s = 0.9 * float(q["sxM"]) / float(q["hx"]) if kind == "grip" else 0.0
    v = a * t
    vN = tire.vN
    Omega = (v + s * vN) / ((1.0 - s * float(q["hx"])) * car.r)
    Fx = car.m * (a + car.g * math.sin(problem.alpha))
    xe = np.full_like(t, Fx / tire.cx)
    TD = np.clip(car.r * Fx + car.Theta * a / car.r, -problem.TDmax, problem.TDmax)
    x = np.vstack([0.5 * a * t**2, v, Omega, xe])
    return Guess(t=t, x=x, u=np.full((1, t.size), TD), end_time=T)
