"""The two-track stop described on the core: a step of its move.

:func:`vehicle_braking_ocp` writes the stop of this folder as an
:class:`ocp.core.OptimalControlProblem`: the vehicle's DAE
(:func:`tmeasy_sym.model.vehicle_functions.two_track_function`, torque
brakes, its accelerations (ax, ay) the algebraic states), the parameters P
of :func:`ocp.core.two_track.parameter_vector` (the lane, the arc, the
steering weight, the start state, the road, the tire, the vehicle) as the
core problem's, the scales of :func:`ocp.core.two_track.scales` as
quantities of P, a slip variable on each wheel against its corner's
speed vx - r*y_i (:class:`ocp.core.SlipVariable` with a Function speed),
the stop's bounds, the lane as a path constraint (and an end constraint:
the core leaves the last collocation point to the end values), every
wheel and the body at rest at the end, and the objective: the distance
along the centre line over x_ref plus the control penalty and, on a
mirror-symmetric stop, the steering's regularization (``steer_weight``,
:func:`ocp.core.two_track.steer_weight`).  A new
constraint, a cost term or a bound goes on top of it as on any core
problem.

What differs from :mod:`.nlp`'s own NLP: the layout of w (the core's: the
start state a fixed z0, the end time's copies last); the slip variables'
lower bound (the forward-turning wheel only; the stop's NLP also bounds a
wheel locked at 2 v0); and the starts, the core's
:class:`~ocp.core.Guess` of the same ABS run (:func:`abs_guess`).
``python benchmarks/bench_two_track_on_core.py`` compares the two.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from tmeasy_sym.model.vehicle import ALGEBRAIC, STATES
from tmeasy_sym.model.vehicle_loads import WHEELS

from ...core import (
    Constraint,
    Control,
    Cost,
    EndTime,
    Guess,
    OptimalControlProblem,
    Transcription,
)
from ...core.options import TranscriptionOptions
from ...core.two_track import (
    CORE_CONTROLS,
    FIXED,
    core_vehicle,
    parameter_vector,
    rolling_start,
    slip_variables,
    vehicle_state,
)
from .nlp import along, lane_offset
from .problem import VehicleBrakingProblem
from .solve import CONTROL_PENALTY

#: Bounds of the stop's NLP (:func:`.nlp.bounds`) beside the vehicle's
#: (:func:`ocp.core.two_track.vehicle_state`): vx in [0, 2 v0], tf in t_ref.
VX_UPPER = 2.0
TIME_BOUNDS = (0.5, 20.0)
#: The model's controls (delta, TB_i); the drive torques are zero.
CONTROLS = CORE_CONTROLS


def vehicle_braking_ocp(
    problem: VehicleBrakingProblem, tire, vehicle, control_penalty: float = CONTROL_PENALTY
) -> OptimalControlProblem:
    """The core problem of ``problem``'s path for ``tire`` (its structure) and ``vehicle``.

    Its parameters are :func:`ocp.core.two_track.parameter_vector`'s, its
    values those of ``problem``, ``tire``, ``vehicle`` and the rolling start
    (pass another P to the solve for another speed, road, vehicle or start:
    one build serves them, as the stop's own solver does; in a curve the
    stop starts from the ABS run's state at the brake onset, the P of
    :func:`.solve._case`).  The path (straight or an arc) fixes the
    structure.  ``control_penalty`` weighs the changes of the controls in
    their scales (:data:`.solve.CONTROL_PENALTY`, the stop's own).
    """
    veh = core_vehicle(tire)
    names, P, sc, pr, vp, of_p = veh.layout.names, veh.P, veh.sc, veh.pr, veh.vp, veh.of_p
    x, u = veh.x, veh.u
    states = tuple(
        vehicle_state(n, sc, of_p, (0.0, of_p("vx_hi", VX_UPPER * pr["start_vx"])),
                      start=f"start_{n}", end=0.0 if _at_rest(n) else None)
        for n in STATES
    )  # fmt: skip
    controls = (
        Control(name="delta", lower=of_p("delta_lo", -vp["delta_max"]), upper="delta_max",
                scale=FIXED["delta"], regularization="steer_weight", unit="rad"),
        *(Control(name=c, lower=of_p("TB_lo", -vp["TBmax"]), upper=0.0, scale=veh.tb, unit="N m")
          for c in CONTROLS[1:]),
    )  # fmt: skip
    path = problem.path
    radius, half = pr["radius"], pr["half_lane"]
    e = lane_offset(x[0], x[1], radius, path)
    lane = ca.Function("lane", [x, u, P], [ca.vertcat(half - e, half + e)])
    lane_end = ca.Function("lane_end", [x, P], [ca.vertcat(half - e, half + e)])
    T = ca.SX.sym("T")
    distance = along(x[0], x[1], radius, path) - along(pr["start_X"], pr["start_Y"], radius, path)
    mayer = ca.Function("distance", [x, T, P], [distance / sc["x"]])
    start = rolling_start(vehicle, problem.v0, 0.0 if path == "straight" else
                          problem.v0 / problem.curve_radius)  # fmt: skip
    P0 = parameter_vector(problem, tire, vehicle, start)
    t_ref = float(ca.Function("t", [P], [sc["time"]])(P0))
    time_scale = of_p("t_ref", sc["time"])
    return OptimalControlProblem(
        model=veh.model,
        states=states,
        algebraic=veh.algebraic,
        controls=controls,
        parameters=names,
        values=tuple(float(v) for v in P0),
        end_time=EndTime(guess=t_ref, lower=of_p("tf_lo", TIME_BOUNDS[0] * sc["time"]),
                         upper=of_p("tf_hi", TIME_BOUNDS[1] * sc["time"]), scale=time_scale),
        cost=Cost(mayer=mayer, control_change=control_penalty),
        path=(Constraint(function=lane, lower=0.0, upper=math.inf, name="lane"),),
        end=(Constraint(function=lane_end, lower=0.0, upper=math.inf, name="lane at the stop"),),
        slip=slip_variables(x, P, sc, vp),
        name=f"two_track_stop_{path}",
    )  # fmt: skip


def _at_rest(name: str) -> bool:
    """Whether the stop ends state ``name`` at 0: the body's speeds and the wheels."""
    return name in ("vx", "vy", "r") or name.startswith("Omega")


def core_transcription(options: TranscriptionOptions) -> Transcription:
    """The core's transcription on the stop's mesh (:func:`ocp.core.transcription.mesh`)."""
    g0, g1 = options.mesh_grading
    return Transcription(nodes=options.nodes, degree=options.degree, grading=g0, end_grading=g1)


def abs_guess(run, t0: float, stop_time: float) -> Guess:
    """The core's start from the ABS run (the stop's "slip controller" start): its states,
    accelerations, steering and brake torques from the brake onset ``t0`` for
    ``stop_time`` [s]."""
    from tmeasy_sym.model.vehicle import STATE_UNITS

    keep = (run.t >= t0) & (run.t <= t0 + stop_time)
    t = run.t[keep] - t0
    out = run.outputs
    x = np.array([out[f"{n} [{u}]"][keep] for n, u in zip(STATES, STATE_UNITS, strict=True)])
    x[STATES.index("vx")] = np.maximum(x[STATES.index("vx")], 0.0)
    z = np.array([out[f"{n} [m/s^2]"][keep] for n in ALGEBRAIC])
    u = np.array([out["delta [rad]"][keep], *(np.minimum(out[f"TB_{w} [N m]"][keep], 0.0)
                                              for w in WHEELS)])  # fmt: skip
    return Guess(t=t, x=x, u=u, z=z, end_time=stop_time)
