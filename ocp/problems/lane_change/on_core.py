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
max-entry-speed   22.2820495 m/s, 64  the same (6e-12), 128  same, 37     7.6 / 19.1
min-time 20       4.3817137 s, 106    7.5e-5 shorter, 148    same, 41     15.9 / 23.2
min-time 21.78    4.6132651 s, 78     1.6e-3 shorter, 163    3.3e-5, 29   8.8 / 22.8
================  ==================  =====================  ===========  ============

(the figure and the iterations; the entry speeds of min-time are v0 in
every solve.)  So the core's NLP is the lane change's, and from the same
start it ended nowhere worse here, but it takes 1.4 to 2.1 times the
iterations and 1.5 to 2.6 times the IPOPT time: the search stays on the
own NLP.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from tmeasy_sym.model.vehicle import ALGEBRAIC, STATE_UNITS, STATES
from tmeasy_sym.model.vehicle_functions import two_track_function
from tmeasy_sym.model.vehicle_loads import WHEELS

from ...core import (
    Constraint,
    Control,
    Cost,
    EndTime,
    Guess,
    OptimalControlProblem,
    State,
    Transcription,
)
from ...core.limits import V0_MAX, V0_MIN
from ...core.two_track import FIXED, nlp_layout, scales, slip_variables, values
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

#: The model's controls (delta, TB_i); the drive torques are zero.
CONTROLS = ("delta", *(f"TB_{w}" for w in WHEELS))
#: Bounds of the NLP's own (:func:`.nlp.bounds`): |vy| [m/s], |r| [rad/s], |xe|, |ye| in
#: their scales, |psie| [rad], |ax|, |ay| in a_ref.
VY_MAX, R_MAX, DEFLECTION, PSIE_MAX, ACC_MAX = 5.0, 2.0, 5.0, 0.5, 3.0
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
    layout = nlp_layout(tire)
    P = ca.SX.sym("P", layout.size)
    sc = scales(tire, P)
    _, _, _, vp = values(tire, P)

    def of_p(name: str, expr) -> ca.Function:
        return ca.Function(name, [P], [expr])

    x, z, u = ca.SX.sym("x", len(STATES)), ca.SX.sym("z", 2), ca.SX.sym("u", len(CONTROLS))
    F = two_track_function(tire, "SX", "dae", "torque")
    road, p_tire, p_vehicle = (layout.part(P, g) for g in ("road", "tire", "vehicle"))
    ode, alg = F(x, z, ca.vertcat(u[0], 0.0, 0.0, 0.0, 0.0, u[1:]), road, p_tire, p_vehicle)[:2]
    model = ca.Function("two_track", [x, z, u, P], [ode, alg], ["x", "z", "u", "p"],
                        ["ode", "alg"])  # fmt: skip
    states = tuple(_state(n, sc, of_p, float(points[0])) for n in STATES)
    algebraic = tuple(
        State(name=n, scale=of_p("a_ref", sc["a"]), lower=of_p(f"{n}_lo", -ACC_MAX * sc["a"]),
              upper=of_p(f"{n}_hi", ACC_MAX * sc["a"]), unit="m/s^2")
        for n in ALGEBRAIC
    )  # fmt: skip
    tb = of_p("TBmax", vp["TBmax"])
    controls = (
        Control(name="delta", lower=of_p("delta_lo", -vp["delta_max"]), upper="delta_max",
                scale=FIXED["delta"], unit="rad"),
        *(Control(name=c, lower=of_p("TB_lo", -vp["TBmax"]), upper=0.0, scale=tb,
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
    guess_time = length / (0.75 * float(case.v_ref))
    problem = OptimalControlProblem(
        model=model,
        states=states,
        algebraic=algebraic,
        controls=controls,
        parameters=layout.names,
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


def _state(name: str, sc: dict, of_p, x0: float) -> State:
    """A model state with the lane change's scale, bounds and start (module docstring)."""
    scale = {"X": sc["x"], "Y": sc["Y"], "psi": sc["psi"], "vx": sc["v"], "vy": sc["vy"],
             "r": sc["r"]}  # fmt: skip
    lower, upper, start = -math.inf, math.inf, 0.0
    stem = name.split("_")[0]
    if name in scale:
        q = scale[name]
    elif stem == "Omega":
        q = sc["v"] / sc["rD"]  # replaced by the slip variable's sxM in the NLP
        start = None  # rolling freely: sigma(0) = 0 (SlipVariable.rolling_start)
    elif stem in ("xe", "ye"):
        q = sc[stem]
        lower, upper = of_p(f"{name}_lo", -DEFLECTION * q), of_p(f"{name}_hi", DEFLECTION * q)
    else:  # psie
        q = sc["psie"]
        lower, upper = -PSIE_MAX, PSIE_MAX
    if name == "X":
        start = x0
    elif name in ("Y", "vx"):
        start = None  # free: Y0 and the entry speed, bounded by start constraints
    if name == "vx":
        lower, upper = of_p("vx_lo", VX_BOUNDS[0] * sc["v"]), of_p("vx_hi", VX_BOUNDS[1] * sc["v"])
    elif name == "vy":
        lower, upper = -VY_MAX, VY_MAX
    elif name == "r":
        lower, upper = -R_MAX, R_MAX
    scale_q = float(q) if isinstance(q, (int, float)) else of_p(f"{name}_scale", q)
    return State(name=name, scale=scale_q, lower=lower, upper=upper, start=start)


def answer_guess_of(t, outputs) -> Guess:
    """The core's start from a lane-change answer or guess (``t`` [s] and the named
    ``outputs`` of :func:`.result.trajectories`): its states, accelerations, steering and
    brake torques."""
    x = np.array([outputs[f"{n} [{u}]"] for n, u in zip(STATES, STATE_UNITS, strict=True)])
    zz = np.array([outputs[f"{n} [m/s^2]"] for n in ALGEBRAIC])
    uu = np.array([outputs["delta [rad]"], *(outputs[f"TB_{w} [N m]"] for w in WHEELS)])
    keep = np.r_[True, np.diff(t) > 0]  # the guess's t strictly increasing
    return Guess(t=t[keep], x=x[:, keep], u=uu[:, keep], z=zz[:, keep])
