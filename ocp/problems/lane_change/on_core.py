"""The double lane change described on the core: a step of its move.

:func:`lane_change_ocp` writes the lane change of this folder as an
:class:`ocp.core.OptimalControlProblem` on a mesh placed in X
(:meth:`ocp.core.Transcription.placed`, the points of
:func:`~.course.mesh_points`): the two-track DAE with torque brakes and no
drive torque, the parameters P of :func:`ocp.core.two_track.parameter_vector`
(the stop's, :func:`.solve.case_of`), the stop's slip variables on the corner
speeds (:func:`ocp.problems.two_track_braking.on_core.slip_variables`), each
gate window of :func:`~.course.windows` a windowed path constraint, the brake
torques' rise time a slew limit (``Control(slew=TBmax/BRAKE_RISE_TIME,
start=0)``), and the objective as a cost of the start state (the entry
speed) and a Lagrange term on the timed stretch (``Cost(window=...)``).

What differs from :mod:`.nlp`'s own NLP: the layout of w (the core's: the
whole start state z0 with its bounds, the algebraic states at t = 0 made
consistent by rows of their own); the start's free values are bounded by
start constraints (Y0 within the windows that hold the start, vx0 within
the entry range; each wheel rolls freely, sigma_i(0) = 0, by
``SlipVariable(rolling_start=True)``).  The bounds are the NLP's own: the
interval paces T_k within T_BOUNDS t_ref (``Transcription.placed(...,
pace=...)``, in seconds at the case's P) and the slip variables above a
wheel locked at 2 v_ref (``SlipVariable(locked_speed=...)``): without them
IPOPT took 163 iterations from the centre path to a 7.7e-5 lower entry
speed, with them 117 to the NLP's own optimum (HMMWV, about 65
intervals, before the guess took the controls at the intervals'
midpoints).

Measured (``python benchmarks/bench_lane_change_on_core.py --jit``: HMMWV,
65 intervals, both kernels compiled, one solve from the centre path and one
from the own NLP's answer; 2026-12-25):

================  ==================  =====================  ===========  ============
case              own NLP             core                   core from    IPOPT s
                                                             own answer   own / core
================  ==================  =====================  ===========  ============
max-entry-speed   22.2820495 m/s, 64  the same (6e-12), 68   same, 32     7.7 / 8.8
min-time 20       4.3817137 s, 106    1.4e-7 longer, 162     same, 84     16.2 / 23.4
min-time 21.78    4.6132651 s, 78     the same (7e-14), 50   same, 28     9.2 / 5.0
================  ==================  =====================  ===========  ============

(the figure and the iterations; the entry speeds of min-time are v0 in
every solve.)  The core's NLP is the lane change's, and from the same
start it ends at the same answers, within 1e-6.  Before the core divided
the rows "wheel turns forward" by the speed's scale (as this NLP does)
it took 128, 148 and 163 iterations to the same entry speed and to times
7.5e-5 and 1.6e-3 shorter: another path, other optima.  Taken together
the core now needs 280 iterations and 37 s against 248 and 33 s.  The
path is fragile: without the end time's row (redundant here, the paces
being >= 0) the three had taken 123, 500 (the iteration limit) and 77.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from tmeasy_sym.model.vehicle import ALGEBRAIC, STATE_UNITS, STATES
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
from ...core.limits import V0_MAX, V0_MIN
from ...core.two_track import CORE_CONTROLS, FIXED, core_vehicle, slip_variables, vehicle_state
from .course import windows
from .nlp import (
    BRAKE_RISE_TIME,
    ENTRY_WEIGHT,
    T_BOUNDS,
    TIME_WEIGHT,
    VX_BOUNDS,
    start_bounds,
    window_terms,
)
from .solve import GUESS_SPEED

#: The model's controls (delta, TB_i); the drive torques are zero.
CONTROLS = CORE_CONTROLS
#: The slip variables' lower bound: a wheel locked at this many v_ref (the NLP's own).
LOCKED_SPEED = 2.0


def lane_change_ocp(
    objective: str,
    tire,
    vehicle,
    case,
    points,
    *,
    v0: float | None = None,
    margin: float = 0.0,
    control_penalty: float = 1e-4,
) -> tuple[OptimalControlProblem, Transcription]:
    """The core problem and its placed mesh for the lane change of :func:`.solve.case_of`'s
    ``case`` (course, body, P) on the CG's X ``points`` [m] (:func:`~.course.mesh_points`).

    ``objective`` is "max-entry-speed" (-vx0/v_ref + TIME_WEIGHT times the scaled time
    on the timed stretch) or "min-time" (the scaled time - ENTRY_WEIGHT*vx0/v_ref, vx0 at
    most ``v0``), as :func:`.nlp.build_parts` has them; ``margin`` narrows the lanes [m]
    (``gate_margin``); ``control_penalty`` weighs the controls' changes in their scales.
    """
    points = np.asarray(points, dtype=float)
    course, body = case.course, case.body
    veh = core_vehicle(tire)
    P, sc, vp, of_p, x, u = veh.P, veh.sc, veh.vp, veh.of_p, veh.x, veh.u
    vx = (of_p("vx_lo", VX_BOUNDS[0] * sc["v"]), of_p("vx_hi", VX_BOUNDS[1] * sc["v"]))
    states = tuple(vehicle_state(n, sc, of_p, vx, start=_start(n, float(points[0])))
                   for n in STATES)  # fmt: skip
    controls = (
        Control(name="delta", lower=of_p("delta_lo", -vp["delta_max"]), upper="delta_max",
                scale=FIXED["delta"], unit="rad"),
        *(Control(name=c, lower=of_p("TB_lo", -vp["TBmax"]), upper=0.0, scale=veh.tb,
                  slew=of_p("TB_slew", vp["TBmax"] / BRAKE_RISE_TIME), start=0.0, unit="N m")
          for c in CONTROLS[1:]),
    )  # fmt: skip
    X, Y, psi = x[0], x[1], x[2]
    path = []
    lo_x, hi_x = float(points[0]), float(points[-1])
    for i, win in enumerate(windows(course, body)):
        lo, hi = max(win.x_lo, lo_x), min(win.x_hi, hi_x)
        if hi <= lo:
            continue
        g = ca.vertcat(*window_terms(win, course, body, X, Y, psi, margin))
        path.append(Constraint(function=ca.Function(f"gate_{i}", [x, u, P], [g]), lower=0.0,
                               upper=math.inf, name=f"gate {i} ({win.kind}, lane {win.lane})",
                               window=(lo, hi)))  # fmt: skip
    y_lo, y_hi = start_bounds(course, body, lo_x, margin)
    vx_hi = V0_MAX if v0 is None else v0
    start = (
        Constraint(function=ca.Function("Y0", [x, P], [Y]), lower=y_lo, upper=y_hi, name="Y0"),
        Constraint(function=ca.Function("vx0", [x, P], [x[3]]), lower=V0_MIN, upper=vx_hi,
                   name="entry speed"),
    )  # fmt: skip
    timed = (course.lanes[0].x_start, course.x_end)
    per_second = sc["v"] / (course.x_end - course.lanes[0].x_start)
    entry = -x[3] / sc["v"]
    if objective == "max-entry-speed":
        weight, initial = TIME_WEIGHT * per_second, entry
    else:
        weight, initial = per_second, ENTRY_WEIGHT * entry
    cost = Cost(
        initial=ca.Function("entry", [x, P], [initial]),
        lagrange=ca.Function("timed", [x, u, P], [weight + 0 * x[0]]),
        window=timed,
        control_change=control_penalty,
    )
    locked = of_p("locked", LOCKED_SPEED * sc["v"])
    slips = slip_variables(x, P, sc, vp, rolling_start=True, locked_speed=locked)
    length = float(points[-1] - points[0])
    guess_time = length / (GUESS_SPEED * float(case.v_ref))
    problem = OptimalControlProblem(
        model=veh.model,
        states=states,
        algebraic=veh.algebraic,
        controls=controls,
        parameters=veh.layout.names,
        values=tuple(float(v) for v in case.P),
        end_time=EndTime(guess=guess_time, scale=of_p("t_ref", sc["time"])),
        cost=cost,
        path=tuple(path),
        start=start,
        slip=slips,
        name=f"lane_change_{objective.replace('-', '_')}",
    )
    t_ref = float(ca.Function("t_ref", [P], [sc["time"]])(case.P))
    pace = (T_BOUNDS[0] * t_ref, T_BOUNDS[1] * t_ref)
    return problem, Transcription.placed("X", points, pace=pace)


def _start(name: str, x0: float) -> float | None:
    """The start value of state ``name``: X at the first mesh point, the entry speed, Y
    and the wheels free (start constraints, the slip variables' rolling start), 0 else."""
    if name == "X":
        return x0
    return None if name in ("Y", "vx") or name.startswith("Omega") else 0.0


def answer_guess_of(t, outputs) -> Guess:
    """The core's start from a lane-change answer or guess (``t`` [s] and the named
    ``outputs`` of :func:`.result.trajectories`): its states, accelerations, steering and
    brake torques."""
    x = np.array([outputs[f"{n} [{u}]"] for n, u in zip(STATES, STATE_UNITS, strict=True)])
    zz = np.array([outputs[f"{n} [m/s^2]"] for n in ALGEBRAIC])
    uu = np.array([outputs["delta [rad]"], *(outputs[f"TB_{w} [N m]"] for w in WHEELS)])
    keep = np.r_[True, np.diff(t) > 0]  # the guess's t strictly increasing
    return Guess(t=t[keep], x=x[:, keep], u=uu[:, keep], z=zz[:, keep])
