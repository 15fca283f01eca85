"""Mesh adequacy of a two-track stop: re-simulate its controls with IDAS.

The optimum's controls (the steering angle and the four brake torques, each
constant on its mesh interval as in the NLP) are applied open loop, with
IDAS (rtol 1e-8), to the model the NLP solves: ``two_track_tb`` of
:func:`tmeasy_sym.model.vehicle_functions.two_track_function` (brake torques
as inputs, the load transfer as a DAE whose algebraic accelerations IDAS
solves), from the NLP's start state, on the same road, tire and vehicle
values.  This is :mod:`ocp.problems.braking.replay`'s check of the quarter car on the
vehicle (see there why the OCP's own torque model and not the simulation's
dry-friction brake).

Replayed distance
-----------------
The replay runs interval by interval (IDAS restarted with a consistent
initial condition at each jump of the controls; one integration over the
whole grid with piecewise constant inputs failed at the first jump on
mu-split, measured), on SUBSTEPS output points per mesh interval up to tf
and past it, up to END*tf, with the last interval's controls held.  Its
distance is the distance along the lane's centre line (X on the straight,
R times the arc angle in a curve; :func:`.nlp.along`, the
NLP's objective) at the first output point where vx <= 0, interpolated
linearly between it and the point before.  The end of the stop is where
the replay is most sensitive: every wheel locks, and a brake torque that
the NLP holds against a standing wheel turns a replayed wheel backwards
once it stands a few milliseconds early.  The first vx = 0 is the end of
the stop the NLP also means (vx = 0 at tf); what a wheel does after it
does not move the car by more than the tire's deflection (millimetres).
A replay that does not reach vx = 0 by END*tf has no distance (nan) and
an infinite error.

The multiple-shooting defects (:func:`defects`) tell a mesh error from the
open loop's own sensitivity: each interval is integrated from the discrete
state at its start (its algebraic accelerations from the collocation) and
its end compared with the discrete state at its end, in units of the state
scales (X, Y: the distance; psi: 0.1 rad; vx, vy: v0; r: 0.2 rad/s; Omega:
v0/rD; xe, ye: their largest magnitude on the stop; psie: the same, at
least PSIE_FLOOR).  Small defects with a
large replay difference mean a sensitive open loop (a wheel at the peak
slip drifts down the characteristic and locks), large ones a coarse mesh.

Criteria (:func:`adequate`): the relative difference of replayed and
discrete distance at most MESH_TOLERANCE (:mod:`ocp.verify.replay`, 1e-3), and the
replayed car within LANE_TOLERANCE of the lane's edge (|e| <= W/2 +
LANE_TOLERANCE up to its stop).  The open loop has no driver: a lateral
error grows with the yaw dynamics, so the lane criterion is looser than the
distance's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from tmeasy_sym.cache import call_lock
from tmeasy_sym.model.vehicle import ALGEBRAIC, STATES
from tmeasy_sym.model.vehicle_loads import WHEELS
from tmeasy_sym.sundials import captured

# The quarter car's replay settings: one mesh tolerance and one IDAS setting for both stops.
from ...core.two_track import PROBLEM
from ...verify.replay import END, MESH_TOLERANCE, SUBSTEPS
from ...verify.two_track import interval_integrator
from .nlp import along, lane_offset

#: How far [m] the replayed centre of gravity may pass the lane's edge on an adequate mesh.
LANE_TOLERANCE = 0.05


@dataclass(frozen=True, slots=True, kw_only=True)
class VehicleReplay:
    """A two-track stop's controls re-simulated open loop.

    Attributes
    ----------
    distance_m : float
        Distance along the lane's centre line at the first vx = 0 [m]
        (nan if the car did not stop by END*tf).
    error : float
        |distance_m - discrete distance| / discrete distance [-] (inf if no stop).
    max_lateral_offset_m : float
        Largest |e| of the replayed centre of gravity up to its stop [m].
    stopped : bool
        Whether vx reached 0 by END*tf.
    defect : float
        Largest multiple-shooting defect in units of the state scales [-].
    defect_state : str
        The state of the largest defect.
    defect_time_s : float
        Start [s] of the interval with the largest defect.
    t : ndarray
        Output times [s] up to the stop.
    outputs : dict
        ``"X [m]"``, ``"Y [m]"``, ``"vx [m/s]"``, ``"e [m]"``, ``"s [m]"`` along ``t``.
    """

    distance_m: float
    error: float
    max_lateral_offset_m: float
    stopped: bool
    t: np.ndarray
    outputs: dict
    defect: float = math.nan
    defect_state: str = ""
    defect_time_s: float = math.nan


def interval_controls(result) -> np.ndarray:
    """(delta [rad], TB_fl, TB_fr, TB_rl, TB_rr [N m]) by rows, one column per interval."""
    d = (result.t.size - 1) // result.nodes
    names = ("delta [rad]", *(f"TB_{w} [N m]" for w in WHEELS))
    return np.array([result.outputs[n][1::d][: result.nodes] for n in names])


def replay(result, parameters: np.ndarray, tire) -> VehicleReplay:
    """Re-simulate ``result``'s controls from its start (module docstring).

    ``parameters`` is the NLP's P (:func:`.problem.parameter_vector`): the
    start state and the road, tire and vehicle values come from it.
    """
    problem, tf = result.problem, result.stopping_time_s
    P = np.asarray(parameters, dtype=float)
    head = len(PROBLEM)
    x, z = P[head - len(STATES) : head], np.zeros(len(ALGEBRAIC))
    U = interval_controls(result)
    widths = list(np.diff(result.mesh))
    extra = math.ceil((END - 1.0) * tf / widths[-1])
    widths += [widths[-1]] * extra
    integrator = interval_integrator(tire)
    defect = defects(result, P, tire)
    t, X = [0.0], [x[:, None]]
    for k, h in enumerate(widths):
        u = U[:, min(k, U.shape[1] - 1)]
        try:
            with call_lock(integrator), captured():  # one IDAS instance: one thread at a time
                out = integrator(x0=x, z0=z, p=np.concatenate([[h], u, P[head:]]))
        except RuntimeError:
            return replace(_no_stop(np.array(t), np.hstack(X), problem), **_named(defect))
        xs = np.array(out["xf"])
        t.extend(t[-1] + h * np.linspace(0.0, 1.0, SUBSTEPS + 1)[1:])
        X.append(xs)
        x, z = xs[:, -1], np.array(out["zf"])[:, -1]
        if np.any(xs[STATES.index("vx")] <= 0.0):
            break
    check = _measure(np.array(t), np.hstack(X), problem, result.stopping_distance_m)
    return replace(check, **_named(defect))


def _named(defect: tuple) -> dict:
    return dict(zip(("defect", "defect_state", "defect_time_s"), defect, strict=True))


def defects(result, parameters: np.ndarray, tire) -> tuple[float, str, float]:
    """Largest scaled multiple-shooting defect, its state and interval start [s]."""
    P, head = np.asarray(parameters, dtype=float), len(PROBLEM)
    d = (result.t.size - 1) // result.nodes
    out = result.outputs
    Xd = np.array([out[_name(n)] for n in STATES])[:, ::d]
    Zd = np.array([out[f"{n} [m/s^2]"] for n in ALGEBRAIC])
    U, widths = interval_controls(result), np.diff(result.mesh)
    integrator = interval_integrator(tire)
    ends = []
    for k, h in enumerate(widths):
        p = np.concatenate([[h], U[:, k], P[head:]])
        try:
            with call_lock(integrator), captured():
                xf = integrator(x0=Xd[:, k], z0=Zd[:, 1 + k * d], p=p)["xf"]
            ends.append(np.array(xf)[:, -1])
        except RuntimeError:
            return math.inf, STATES[0], float(result.mesh[k])
    D = np.abs(np.array(ends).T - Xd[:, 1:]) / _defect_scales(result, P, head)[:, None]
    i, k = np.unravel_index(int(np.argmax(D)), D.shape)
    return float(D[i, k]), STATES[i], float(result.mesh[k])


def _name(state: str) -> str:
    from tmeasy_sym.model.vehicle import STATE_UNITS

    return f"{state} [{STATE_UNITS[STATES.index(state)]}]"


#: Smallest scale of the torsional deflections psie in the defects [rad].
PSIE_FLOOR = 1e-3


def _defect_scales(result, P, head) -> np.ndarray:
    """Scales of the NX model states for the defects (module docstring)."""
    from tmeasy_sym.params.layout import ParameterValues
    from tmeasy_sym.params.vehicles import vehicle_layout

    v0 = float(P[head - len(STATES) + STATES.index("vx")])
    # the vehicle's values are the last part of P (ocp.core.two_track.nlp_layout)
    rD = float(ParameterValues.from_vector(vehicle_layout(), P[-vehicle_layout().size :])["rD"])
    out = result.outputs
    names = ("xe", "ye", "psie")
    deflection = [max(np.abs(out[_name(f"{a}_{w}")]).max() for w in WHEELS) for a in names]
    head_scales = [result.stopping_distance_m] * 2 + [0.1, v0, v0, 0.2]
    deflection[2] = max(deflection[2], PSIE_FLOOR)  # psie is 0 on a straight uniform stop
    scales = head_scales + [v0 / rD] * 4 + [d for d in deflection for _ in range(4)]
    return np.maximum(np.array(scales), 1e-9)


def _paths(X: np.ndarray, problem) -> tuple[np.ndarray, np.ndarray]:
    radius = problem.curve_radius or 0.0
    e = np.ravel(np.array(lane_offset(X[0], X[1], radius, problem.path), dtype=float))
    s = np.ravel(np.array(along(X[0], X[1], radius, problem.path), dtype=float))
    return e, s - s[0]


def _measure(t, X, problem, discrete: float) -> VehicleReplay:
    e, s = _paths(X, problem)
    vx = X[STATES.index("vx")]
    below = np.flatnonzero(vx[1:] <= 0.0)
    if below.size == 0:
        return _no_stop(t, X, problem)
    i = int(below[0]) + 1
    w = vx[i - 1] / (vx[i - 1] - vx[i])
    distance = float(s[i - 1] + w * (s[i] - s[i - 1]))
    keep = slice(0, i + 1)
    return VehicleReplay(
        distance_m=distance,
        error=abs(distance - discrete) / discrete,
        max_lateral_offset_m=float(np.abs(e[keep]).max()),
        stopped=True,
        t=t[keep],
        outputs=_outputs(X[:, keep], e[keep], s[keep]),
    )


def _outputs(X, e, s) -> dict:
    out = {"X [m]": X[0], "Y [m]": X[1], "vx [m/s]": X[STATES.index("vx")]}
    return {**out, "e [m]": e, "s [m]": s}


def _no_stop(t, X, problem) -> VehicleReplay:
    e, s = _paths(X, problem)
    return VehicleReplay(
        distance_m=math.nan,
        error=math.inf,
        max_lateral_offset_m=float(np.abs(e).max()),
        stopped=False,
        t=t,
        outputs=_outputs(X, e, s),
    )


def adequate(check: VehicleReplay, lane_width: float) -> bool:
    """The replay stops within MESH_TOLERANCE of the discrete distance and keeps the lane."""
    inside = check.max_lateral_offset_m <= 0.5 * lane_width + LANE_TOLERANCE
    return check.stopped and check.error <= MESH_TOLERANCE and inside
