"""The lane change's controls replayed with IDAS, and the gates measured on the replay.

The optimum's controls (the steering angle and the four brake torques, each
constant on its mesh interval as in the NLP) are applied open loop, with
IDAS (rtol 1e-8), to the model the NLP solves, ``two_track_tb`` of
:func:`tmeasy_sym.model.vehicle_functions.two_track_function` (as
:mod:`ocp.problems.two_track_braking.replay` replays the stop: one IDAS call per interval,
restarted at each jump of the controls), from the NLP's start state (the
entry speed the answer's) over the answer's interval durations, with
:data:`SUBSTEPS` output points per interval.  At every output point the
body's outline is measured against the lanes
(:func:`~ocp.problems.lane_change.course.gate_violation`, exact for the
rectangle); the largest value is ``replay_max_gate_violation_m``.  The
replay also gives the time at which the centre of gravity reaches the
course's end (interpolated), to compare with the discrete time.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ocp.verify.two_track import interval_integrator
from tmeasy_sym.cache import call_lock
from tmeasy_sym.model.vehicle import ALGEBRAIC, STATES
from tmeasy_sym.sundials import captured

from .course import gate_violation

#: Output points per mesh interval.
SUBSTEPS = 8


def integrator(tire) -> ca.Function:
    """IDAS over one interval of length h with constant controls: ``(x0, z0, p) -> (xf, zf)``,
    p = (h, delta, TB_fl, TB_fr, TB_rl, TB_rr, road, p_tire, p_vehicle), SUBSTEPS outputs
    (:func:`ocp.verify.two_track.interval_integrator`)."""
    return interval_integrator(tire, SUBSTEPS)


def replay(tire, x0: np.ndarray, model_parameters: np.ndarray, widths, controls) -> tuple:
    """(t [s], states (NX x n)) of the controls ``controls`` (5 x N, physical) held on the
    intervals ``widths`` [s] from ``x0``; ``model_parameters`` = (road, p_tire, p_vehicle).

    Raises
    ------
    RuntimeError
        IDAS failed (its message).
    """
    F = integrator(tire)
    x, z = np.asarray(x0, dtype=float), np.zeros(len(ALGEBRAIC))
    t, X = [0.0], [x[:, None]]
    for k, h in enumerate(widths):
        p = np.concatenate([[h], controls[:, k], model_parameters])
        with call_lock(F), captured():
            out = F(x0=x, z0=z, p=p)
        xs = np.array(out["xf"])
        t.extend(t[-1] + h * np.linspace(0.0, 1.0, SUBSTEPS + 1)[1:])
        X.append(xs)
        x, z = xs[:, -1], np.array(out["zf"])[:, -1]
    return np.array(t), np.hstack(X)


def measure(course, body, t, X) -> dict:
    """The replay's largest gate violation [m], its time [s], and the time at the course's end."""
    i = STATES.index
    violation = gate_violation(course, body, X[i("X")], X[i("Y")], X[i("psi")])
    k = int(np.argmax(violation))
    x_cg = X[i("X")]
    times = np.interp([course.lanes[0].x_start, course.x_end], x_cg, t)
    return {
        "max_gate_violation_m": float(violation.max()),
        "max_gate_violation_time_s": float(t[k]),
        "time_s": float(times[1] - times[0]),
        "violation": violation,
    }
