"""The two-track stop as an NLP: the quarter car's Radau collocation on the vehicle.

The machinery is the quarter car's (:mod:`ocp.core.transcription`), on the scaled
vehicle of :mod:`ocp.core.two_track`: the mesh in normalized time
(:func:`~ocp.core.transcription.mesh`, graded at the brake onset and the stop),
Radau IIA of degree d (:func:`~ocp.core.transcription.radau_interval`, here with
the two algebraic accelerations of the DAE), the per-interval copies T_k of
the stop time chained by T_{k+1} = T_k, and the decision vector's
:class:`~ocp.core.structured.Layout` (no free start values: the start state is
a parameter, controls (delta, TB_fl, TB_fr, TB_rl, TB_rr) per interval).

Constraints: the Radau residuals and the chain (equalities); the wheels turn
forward, vcx_i + sigma_i*vN >= 0, at every collocation point but the last;
the lane, W/2 - e >= 0 and W/2 + e >= 0 at every collocation point, with e
the offset of the centre of gravity from the lane's centre line (Y on the
straight, R - sqrt(X^2 + (R - Y)^2) on the arc about (0, R)).  Bounds at
the stop (the last collocation point is the interval's end): vx = vy = r = 0
and sigma_i = 0, i.e. Omega_i = 0 (every wheel stands).  Objective: the
distance along the centre line (X, or R times the arc angle) over x_ref plus
``control_penalty`` * sum((u[k+1] - u[k])^2) plus, on a mirror-symmetric stop
only, ``steer_weight`` * sum(delta_s,k^2) (:func:`ocp.core.two_track.steer_weight`).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ...core.slip import SIGMA_MAX
from ...core.structured import BlockNlp, Layout
from ...core.transcription import mesh, radau_interval
from ...core.two_track import (
    NALG,
    NS,
    NU,
    NX,
    ROW,
    corner_speeds,
    nlp_layout,
    scaled_rhs,
    scaled_start,
    scales,
    values,
)


def lane_offset(X, Y, radius, path: str):
    """e [m]: Y on the straight, R - sqrt(X^2 + (R - Y)^2) on the arc (positive to the left)."""
    if path == "straight":
        return Y
    return radius - ca.sqrt(X * X + (radius - Y) ** 2)


def along(X, Y, radius, path: str):
    """Distance [m] along the centre line: X, or R*atan2(X, R - Y) on the arc."""
    return X if path == "straight" else radius * ca.atan2(X, radius - Y)


def build_nlp(tire, path: str, nodes: int, degree: int, grading, control_penalty: float):
    """The NLP ``{x, p, f, g}`` (MX), its layout and its number of equalities."""
    parts, layout, n_eq = build_parts(tire, path, nodes, degree, grading, control_penalty)
    return parts.nlp(), layout, n_eq


def build_parts(tire, path: str, nodes: int, degree: int, grading, control_penalty: float):
    """The NLP as a :class:`~ocp.core.structured.BlockNlp` (the Radau interval the block),
    its layout and its number of equalities."""
    layout = Layout(nodes, degree, NS, start=0, controls=NU)
    w, P = ca.MX.sym("w", layout.size), ca.MX.sym("P", nlp_layout(tire).size)
    _, _, Z, U = layout.split(w)
    T = layout.interval_times(w)
    sc = scales(tire, P)
    problem, _, _, vp = values(tire, P)
    x0 = ca.vertcat(*[problem[n] for n in problem if n.startswith("start_")])
    z0 = scaled_start(x0, sc, vp)
    ends = Z[:, degree - 1 :: degree]
    zs = ca.horzcat(z0, ends[:, : nodes - 1])
    dtau = ca.DM(np.diff(mesh(nodes, grading))).T
    interval = radau_interval(scaled_rhs(tire), degree, NALG)
    chain = T[0, 1:] - T[0, :-1]
    vx, r = Z[ROW["vx"], :] * sc["v"], Z[ROW["r"], :] * sc["r"]
    vcx = corner_speeds(vp, vx, r)
    forward = [
        (vcx[i][:, :-1] + Z[ROW["sigma"] + i, :-1] * (sc["sigma"] * sc["vN"])) / sc["v"]
        for i in range(4)
    ]
    X, Y = Z[ROW["X"], :] * sc["x"], Z[ROW["Y"], :] * sc["Y"]
    radius, half = problem["radius"], problem["half_lane"]
    e = lane_offset(X, Y, radius, path)
    lane = ca.horzcat(half - e, half + e)
    distance = along(X[-1], Y[-1], radius, path) - along(x0[0], x0[1], radius, path)
    f = distance / sc["x"] + control_penalty * ca.sumsqr(ca.diff(U, 1, 1))
    f = f + problem["steer_weight"] * ca.sumsqr(U[0, :])  # 0 but on a symmetric stop
    rest = ca.vertcat(chain.T, *[ca.vec(v) for v in forward], lane.T)
    parts = BlockNlp(w=w, p=P, f=f, block=interval, args=(zs, Z, U, T, dtau, P), rest=rest,
                     nodes=nodes, label="the two-track interval block")  # fmt: skip
    return parts, layout, NS * degree * nodes + nodes - 1


def bounds(layout: Layout, n_eq: int, n_g: int, sc: dict, delta_max: float) -> dict:
    """lbx, ubx, lbg, ubg at the numeric scales ``sc`` (module docstring).

    On the way: vx in [0, 2 v0], |vy| <= 5 m/s, |r| <= 2 rad/s, sigma_i in
    [-2 v0/vN, SIGMA_MAX] (a wheel may lock), |xe_i|, |ye_i| <= 5 times
    their scales, |psie_i| <= 0.5 rad, |ax|, |ay| <= 3 a_ref; |delta| <= delta_max, TB_i in
    [-TBmax, 0]; tf = T_0 in [0.5, 20] t_ref.
    """
    nz = layout.degree * layout.nodes
    lo = np.full(NS, -np.inf)
    hi = np.full(NS, np.inf)
    lo[3:6], hi[3:6] = (0.0, -5.0 / sc["vy"], -2.0 / sc["r"]), (2.0, 5.0 / sc["vy"], 2.0 / sc["r"])
    lo[6:10] = -2.0 * sc["v"] / (sc["vN"] * sc["sigma"])
    hi[6:10] = SIGMA_MAX / sc["sigma"]
    lo[10:18], hi[10:18] = -5.0, 5.0
    lo[ROW["psie"] : NX], hi[ROW["psie"] : NX] = -50.0, 50.0
    lo[NX:], hi[NX:] = -3.0, 3.0
    LO, HI = np.repeat(lo[:, None], nz, axis=1), np.repeat(hi[:, None], nz, axis=1)
    LO[3:10, -1] = HI[3:10, -1] = 0.0
    u_lo = np.r_[-delta_max / sc["delta"], -np.ones(4)]
    u_hi = np.r_[delta_max / sc["delta"], np.zeros(4)]
    nodes = layout.nodes
    return {
        "lbx": layout.join(np.r_[0.5, np.full(nodes - 1, -np.inf)], [], LO,
                           np.repeat(u_lo[:, None], nodes, axis=1)),
        "ubx": layout.join(np.r_[20.0, np.full(nodes - 1, np.inf)], [], HI,
                           np.repeat(u_hi[:, None], nodes, axis=1)),
        "lbg": np.zeros(n_g),
        "ubg": np.concatenate([np.zeros(n_eq), np.full(n_g - n_eq, np.inf)]),
    }  # fmt: skip
