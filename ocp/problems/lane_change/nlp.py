"""The double lane change as an NLP: the two-track stop's Radau collocation, nodes placed in X.

Time stays the independent variable; each mesh interval k has its own
duration h_k = T_k*dtau_k*t_ref (T_k a decision variable, no chain between
the T_k as the stop has), and the centre of gravity's X at the end of
interval k is fixed to the mesh point x_{k+1} (:func:`course.mesh_points
<ocp.problems.lane_change.course.mesh_points>`) by a bound.  So the nodes
sit at known X, every gate window (:func:`~ocp.problems.lane_change.course.windows`)
covers whole intervals, and its rules are path inequalities at their
collocation points.  dtau_k = (x_{k+1} - x_k)/L (L the CG's whole run), so
T_k ~ L/(v*t_ref) is O(1).

The interval block is :func:`ocp.core.transcription.radau_interval` of
:func:`ocp.core.two_track.scaled_rhs`, the stop's own (the same parameter
vector P, :func:`ocp.core.two_track.nlp_layout`): its compiled derivatives are
the stop's (one kernel-cache entry serves both).  The scales are those of
the stop at a reference speed v_ref (P's start speed); the entry speed is
the free value vx0_s*v_ref.

w = (T_0, Y0_s, vx0_s, Z, U, T_1 ... T_{N-1}) (:class:`ocp.core.structured.Layout`
with two free start values): the start is X0 (the front at lane 1's entry),
Y0 free within lane 1, psi = vy = r = 0, vx = v0, the wheels rolling freely
(sigma_i = 0), the tires undeflected.  Constraints: the Radau residuals
(equalities), the wheels turn forward (vcx_i + sigma_i*vN >= 0), and the
gate windows (corners within the lane's Y range, the side lines outside the
lanes' end cones), in metres.  Objective: plus ``control_penalty``*sum((u[k+1] - u[k])^2),

- max-entry-speed: -vx0_s plus TIME_WEIGHT times the scaled time below
  (without it the answer brakes to a crawl once past the first turn, where
  nothing asks for speed);
- min-time: the time from X = 0 to the course's end over its estimate
  L61/v_ref, minus ENTRY_WEIGHT*vx0_s, with the entry speed free in
  [V0_MIN, v0]: an exact penalty for the fixed entry speed.  Where v0 can
  pass the course, the bound vx0 <= v0 is active and the answer is the
  min-time one at v0 (the time falls with the entry speed at least near
  the optimum, and the weight outbids any rise); where it cannot, the NLP
  is still feasible and IPOPT converges as usual to an entry speed below
  v0 (:data:`~.solve.INFEASIBLE` once max-entry-speed confirms it) instead
  of a restoration phase that ends at the iteration limit.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ocp.core.slip import SIGMA_MAX
from ocp.core.structured import Layout
from ocp.core.transcription import radau_interval
from ocp.core.two_track import (
    NALG,
    NS,
    NU,
    NX,
    ROW,
    corner_speeds,
    nlp_layout,
    scaled_columns,
    scaled_rhs,
    scales,
    values,
)

from .course import Course, VehicleBody, windows

OBJECTIVES = ("max-entry-speed", "min-time")
#: Weight of the (scaled) time in the max-entry-speed objective (:func:`build_parts`).
TIME_WEIGHT = 1e-3
#: Weight of -vx0_s in the min-time objective (an exact penalty, :func:`build_parts`).  Where
#: v0 is too fast the answer's entry speed is a feasible one, not the largest (HMMWV: 21.985
#: m/s from 22.667 against the largest 22.222), so a lowered v0 is checked by max-entry-speed
#: (:func:`ocp.problems.lane_change.solve.solve_lane_change`).  With 1/TIME_WEIGHT = 1000 (the
#: same trade as max-entry-speed's) the min-time solve at 22.1 m/s ended at the iteration limit.
ENTRY_WEIGHT = 10.0
#: Shortest time [s] in which a brake torque goes from 0 to TBmax (or back).
BRAKE_RISE_TIME = 0.1
#: Bounds of the interval time copies T_k [t_ref] and of vx [v_ref].
T_BOUNDS, VX_BOUNDS = (0.01, 100.0), (0.05, 2.0)


def window_columns(points: np.ndarray, degree: int, lo: float, hi: float) -> list[int]:
    """Collocation columns of the intervals within [lo, hi] and the node at lo.

    The node at the start of the course (interval 0's start) is not a
    column: the start's bounds hold the rules there (:func:`start_bounds`).
    """
    eps = 1e-9
    cols = []
    for k in range(points.size - 1):
        if points[k] >= lo - eps and points[k + 1] <= hi + eps:
            if k > 0 and abs(points[k] - lo) <= eps:
                cols.append(k * degree - 1)
            cols.extend(range(k * degree, (k + 1) * degree))
    return sorted(set(cols))


def window_terms(win, course: Course, body: VehicleBody, X, Y, psi, margin: float = 0.0,
                 trig=(ca.sin, ca.cos)) -> list:  # fmt: skip
    """The inequalities (>= 0, metres) of one window at the poses (X, Y, psi) [m, m, rad].

    A corner window: its corner's Y above the lane's right edge and below its
    left edge; an edge window: the cone outside the body's side line (module
    docstring).  ``trig`` = (sin, cos): CasADi's, or NumPy's for numbers.
    """
    sin, cos = trig
    lane = course.lanes[win.lane]
    if win.kind == "corner":
        l, s = body.corners()[win.corner]
        Yc = Y + l * sin(psi) + s * cos(psi)
        return [Yc - (lane.y_right + margin), (lane.y_left - margin) - Yc]
    eta = -(win.x_cone - X) * sin(psi) + (win.y_cone - Y) * cos(psi)
    return [win.side * eta - 0.5 * body.width - margin]


def gate_rows(course: Course, body: VehicleBody, points, degree, Z, sc, margin: float):
    """The gate inequalities (>= 0, metres) on the scaled states Z (module docstring)."""
    rows = []
    for win in windows(course, body):
        cols = window_columns(points, degree, win.x_lo, win.x_hi)
        if not cols:
            continue
        X = Z[ROW["X"], cols] * sc["x"]
        Y = Z[ROW["Y"], cols] * sc["Y"]
        psi = Z[ROW["psi"], cols] * sc["psi"]
        rows += window_terms(win, course, body, X, Y, psi, margin)
    return ca.vec(ca.horzcat(*rows)) if rows else ca.MX(0, 1)


def start_bounds(course: Course, body: VehicleBody, x0: float, margin: float):
    """(lo, hi) of Y0 [m]: the rules whose window holds the start, with psi = 0."""
    lo, hi = -np.inf, np.inf
    corners = body.corners()
    for win in windows(course, body):
        if not win.x_lo - 1e-9 <= x0 <= win.x_hi + 1e-9:
            continue
        lane = course.lanes[win.lane]
        if win.kind == "corner":
            s = corners[win.corner][1]
            lo, hi = max(lo, lane.y_right + margin - s), min(hi, lane.y_left - margin - s)
        elif win.side < 0:
            lo = max(lo, win.y_cone + 0.5 * body.width + margin)
        else:
            hi = min(hi, win.y_cone - 0.5 * body.width - margin)
    return lo, hi


def build_parts(tire, course, body, points, degree, objective, control_penalty, margin):
    """The NLP as a :class:`~ocp.core.structured.BlockNlp`, its layout, its count of equalities."""
    from ocp.core.structured import BlockNlp

    nodes = points.size - 1
    layout = Layout(nodes, degree, NS, start=2, controls=NU)
    w, P = ca.MX.sym("w", layout.size), ca.MX.sym("P", nlp_layout(tire).size)
    _, start, Z, U = layout.split(w)
    T = layout.interval_times(w)
    sc = scales(tire, P)
    problem, _, _, vp = values(tire, P)
    length = float(points[-1] - points[0])
    dtau = np.diff(points) / length
    z0 = ca.vertcat(problem["start_X"] / sc["x"], start[0], 0.0, start[1], ca.MX.zeros(NS - 4))
    ends = Z[:, degree - 1 :: degree]
    zs = ca.horzcat(z0, ends[:, : nodes - 1])
    interval = radau_interval(scaled_rhs(tire), degree, NALG)
    vx, r = Z[ROW["vx"], :] * sc["v"], Z[ROW["r"], :] * sc["r"]
    vcx = corner_speeds(vp, vx, r)
    forward = [
        (vcx[i] + Z[ROW["sigma"] + i, :] * (sc["sigma"] * sc["vN"])) / sc["v"] for i in range(4)
    ]
    gates = gate_rows(course, body, points, degree, Z, sc, margin)
    # the brake torques rise and fall at most TBmax per BRAKE_RISE_TIME (from 0 at the start)
    h = T[0, :] * ca.DM(dtau).T * sc["time"]
    steps = ca.horzcat(U[1:5, :1], ca.diff(U[1:5, :], 1, 1))
    reach = ca.horzcat(h[0, :1], 0.5 * (h[0, :-1] + h[0, 1:])) / BRAKE_RISE_TIME
    reach = ca.repmat(reach, 4, 1)
    rates = ca.vertcat(ca.vec(reach - steps), ca.vec(reach + steps))
    timed = (points[:-1] >= course.lanes[0].x_start - 1e-9) & (points[1:] <= course.x_end + 1e-9)
    seconds = ca.dot(T[0, :].T, ca.DM(np.where(timed, dtau, 0.0))) * sc["time"]
    f = seconds * sc["v"] / (course.x_end - course.lanes[0].x_start)
    if objective == "max-entry-speed":
        f = -start[1] + TIME_WEIGHT * f
    else:  # the entry speed free below the given v0 (its upper bound), and wanted: exact penalty
        f = f - ENTRY_WEIGHT * start[1]
    f = f + control_penalty * ca.sumsqr(ca.diff(U, 1, 1))
    rest = ca.vertcat(*[ca.vec(v) for v in forward], rates, gates)
    parts = BlockNlp(w=w, p=P, f=f, block=interval, args=(zs, Z, U, T, ca.DM(dtau).T, P),
                     rest=rest, nodes=nodes, label="the two-track interval block")  # fmt: skip
    return parts, layout, NS * degree * nodes


def bounds(layout, n_eq, n_g, sc, points, y0, vx0, delta_max) -> dict:
    """lbx, ubx, lbg, ubg at the numeric scales ``sc``.

    ``y0`` = (lo, hi) of Y0 [m]; ``vx0`` = (lo, hi) of the entry speed [m/s].
    On the way: X at each interval's end fixed to its mesh point, vx in
    VX_BOUNDS v_ref, |vy| <= 5 m/s, |r| <= 2 rad/s, sigma_i in [-2 v_ref/vN,
    SIGMA_MAX], |xe_i|, |ye_i| <= 5 times their scales, |psie_i| <= 0.5 rad,
    |ax|, |ay| <= 3 a_ref; |delta| <= delta_max, TB_i in [-TBmax, 0];
    T_k in T_BOUNDS.
    """
    d, nodes = layout.degree, layout.nodes
    lo, hi = np.full(NS, -np.inf), np.full(NS, np.inf)
    lo[3:6] = (VX_BOUNDS[0], -5.0 / sc["vy"], -2.0 / sc["r"])
    hi[3:6] = (VX_BOUNDS[1], 5.0 / sc["vy"], 2.0 / sc["r"])
    lo[6:10] = -2.0 * sc["v"] / (sc["vN"] * sc["sigma"])
    hi[6:10] = SIGMA_MAX / sc["sigma"]
    lo[10:18], hi[10:18] = -5.0, 5.0
    lo[ROW["psie"] : NX], hi[ROW["psie"] : NX] = -50.0, 50.0
    lo[NX:], hi[NX:] = -3.0, 3.0
    LO, HI = np.repeat(lo[:, None], d * nodes, axis=1), np.repeat(hi[:, None], d * nodes, axis=1)
    LO[ROW["X"], d - 1 :: d] = HI[ROW["X"], d - 1 :: d] = points[1:] / sc["x"]
    u_lo = np.r_[-delta_max / sc["delta"], -np.ones(4)]
    u_hi = np.r_[delta_max / sc["delta"], np.zeros(4)]
    start_lo = [y0[0] / sc["Y"], vx0[0] / sc["v"]]
    start_hi = [y0[1] / sc["Y"], vx0[1] / sc["v"]]
    return {
        "lbx": layout.join(np.full(nodes, T_BOUNDS[0]), start_lo, LO,
                           np.repeat(u_lo[:, None], nodes, axis=1)),
        "ubx": layout.join(np.full(nodes, T_BOUNDS[1]), start_hi, HI,
                           np.repeat(u_hi[:, None], nodes, axis=1)),
        "lbg": np.zeros(n_g),
        "ubg": np.concatenate([np.zeros(n_eq), np.full(n_g - n_eq, np.inf)]),
    }  # fmt: skip


def centre_path(course: Course, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Y, dY/dX, d2Y/dX2) of a smooth path through the lanes' centres (the guess).

    Smoothsteps from lane 1's centre to lane 3's between X = 11 and 26.5 m,
    and back to lane 5's between 35.5 and 50 m (each lane's end -1 m to the
    next lane's start +1 m).
    """
    l1, l3, l5 = course.lanes
    centre = [0.5 * (lane.y_right + lane.y_left) for lane in (l1, l3, l5)]
    Y, dY, d2Y = np.full_like(X, centre[0]), np.zeros_like(X), np.zeros_like(X)
    for (a, b), (ya, yb) in (
        ((l1.x_end - 1.0, l3.x_start + 1.0), (centre[0], centre[1])),
        ((l3.x_end - 1.0, l5.x_start + 1.0), (centre[1], centre[2])),
    ):
        u = np.clip((X - a) / (b - a), 0.0, 1.0)
        inside = (u > 0) & (u < 1)
        Y += (yb - ya) * (3 * u**2 - 2 * u**3)
        dY += np.where(inside, (yb - ya) * 6 * u * (1 - u) / (b - a), 0.0)
        d2Y += np.where(inside, (yb - ya) * (6 - 12 * u) / (b - a) ** 2, 0.0)
    return Y, dY, d2Y


def path_guess(layout, course, points, speed, sc, vp) -> np.ndarray:
    """Scaled decision vector: the centre path (:func:`centre_path`) at constant ``speed``.

    psi = atan(dY/dX), r = speed*curvature, ay = speed^2*curvature, the
    kinematic steering angle (a + b)*curvature, the lateral deflections at
    ye_s = ay/g, wheels rolling (sigma = 0), no braking.
    """
    d, nodes = layout.degree, layout.nodes
    c = np.array(ca.collocation_points(d, "radau"))
    X = (points[:-1, None] + np.diff(points)[:, None] * c[None, :]).ravel()
    Y, dY, d2Y = centre_path(course, X)
    kappa = d2Y / (1 + dY**2) ** 1.5
    Z = np.zeros((NS, X.size))
    Z[ROW["X"]] = X / sc["x"]
    Z[ROW["Y"]] = Y / sc["Y"]
    Z[ROW["psi"]] = np.arctan(dY) / sc["psi"]
    Z[ROW["vx"]] = speed / sc["v"]
    Z[ROW["r"]] = speed * kappa / sc["r"]
    ay = speed**2 * kappa
    Z[ROW["ye"] : ROW["ye"] + 4] = ay / vp["g"]
    Z[NX + 1] = ay / sc["a"]
    mid = 0.5 * (points[:-1] + points[1:])
    _, dYm, d2Ym = centre_path(course, mid)
    U = np.zeros((NU, nodes))
    U[0] = (vp["a"] + vp["b"]) * d2Ym / (1 + dYm**2) ** 1.5 / sc["delta"]
    length = points[-1] - points[0]
    T = length / (speed * sc["time"])
    y0 = centre_path(course, points[:1])[0][0]
    return layout.join(np.full(nodes, T), [y0 / sc["Y"], speed / sc["v"]], Z, U)


def answer_guess(layout, points, t, outputs, sc, vp) -> np.ndarray:
    """Scaled decision vector on the mesh ``points`` from an answer on another mesh.

    Every state is interpolated against the centre of gravity's X (the
    answer's ``t`` and ``outputs``), the controls at the new intervals'
    midpoints, the interval times from the answer's t(X).
    """
    from tmeasy_sym.model.vehicle import STATE_UNITS, STATES
    from tmeasy_sym.model.vehicle_loads import WHEELS

    d = layout.degree
    c = np.array(ca.collocation_points(d, "radau"))
    Xc = (points[:-1, None] + np.diff(points)[:, None] * c[None, :]).ravel()
    Xa = outputs["X [m]"]
    states = {
        n: np.interp(Xc, Xa, outputs[f"{n} [{u}]"])
        for n, u in zip(STATES, STATE_UNITS, strict=True)
    }
    acc = [np.interp(Xc, Xa, outputs[f"{n} [m/s^2]"]) for n in ("ax", "ay")]
    Z = scaled_columns(states, acc, sc, vp)
    mid = 0.5 * (points[:-1] + points[1:])
    U = [np.interp(mid, Xa, outputs["delta [rad]"]) / sc["delta"]]
    U += [np.clip(np.interp(mid, Xa, outputs[f"TB_{w} [N m]"]) / sc["TB"], -1.0, 0.0)
          for w in WHEELS]  # fmt: skip
    times = np.interp(points, Xa, t)
    T = np.diff(times) / (np.diff(points) / (points[-1] - points[0]) * sc["time"])
    start = [outputs["Y [m]"][0] / sc["Y"], outputs["vx [m/s]"][0] / sc["v"]]
    return layout.join(T, start, Z, np.array(U))
