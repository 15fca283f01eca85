"""The lane change's result: the answer's trajectories and figures (lengths [m], times [s]).

:func:`answer` turns a solution of the NLP (:mod:`.nlp`) into a
:class:`LaneChangeResult`: the physical states at the start and the
collocation points, the controls, the vehicle side-slip angle beta and the
tire slip angles, the time from X = 0 to the course's end, and the exact
gate measure of the body's outline (:func:`~.course.gate_violation`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .course import Course, VehicleBody, gate_violation


@dataclass(frozen=True, slots=True, kw_only=True)
class LaneChangeResult:
    """A double lane change of the two-track vehicle (lengths [m], times [s]).

    ``entry_speed_m_s`` is the optimum's (max-entry-speed) or the given v0;
    ``time_s`` the time of the centre of gravity from X = 0 to the course's
    end; ``max_slip_angle_deg`` the largest vehicle side-slip angle
    |atan(vy/vx)| and ``max_tire_slip_angle_deg`` the largest tire slip angle
    of the four wheels; ``max_gate_violation_m`` the discrete answer's and
    ``replay_max_gate_violation_m`` the IDAS replay's (0 inside every lane).
    ``outputs`` maps names with units to arrays on ``t`` (the start and the
    collocation points; empty where the time budget ran out before any
    answer), ``mesh_x`` the mesh points of the CG's X.  ``attempts`` lists
    every IPOPT run of the search (:func:`~.solve.solve_lane_change`) and
    ``time_budget_s`` is its wall-time budget.
    """

    success: bool
    status: str
    message: str
    objective: str
    entry_speed_m_s: float
    time_s: float
    max_lateral_acceleration_m_s2: float
    max_slip_angle_deg: float
    max_tire_slip_angle_deg: float
    max_gate_violation_m: float
    iterations: int
    solve_time_s: float
    nodes: int
    t: np.ndarray = field(repr=False)
    outputs: dict = field(repr=False)
    mesh_x: np.ndarray = field(repr=False)
    course: Course = field(repr=False)
    body: VehicleBody = field(repr=False)
    replay_max_gate_violation_m: float = math.nan
    replay_time_s: float = math.nan
    replay: dict = field(default_factory=dict, repr=False)
    attempts: tuple = field(default=(), repr=False)
    time_budget_s: float | None = None

    def summary(self) -> dict:
        """The JSON keys of ``tmeasy lane-change`` (the speed or the time by objective)."""
        keys = ["success", "status", "message", "objective"]
        keys.append("entry_speed_m_s" if self.objective == "max-entry-speed" else "time_s")
        keys += ["max_lateral_acceleration_m_s2", "max_slip_angle_deg",
                 "max_tire_slip_angle_deg", "max_gate_violation_m", "iterations",
                 "solve_time_s", "nodes", "replay_max_gate_violation_m",
                 "replay_time_s", "time_budget_s"]  # fmt: skip
        out = {k: getattr(self, k) for k in keys}
        if self.objective == "max-entry-speed":
            out["time_s"] = self.time_s
        else:
            out["entry_speed_m_s"] = self.entry_speed_m_s
        out["attempts"] = [dict(a) for a in self.attempts]
        out["vehicle_width_m"] = self.body.width
        out["lanes"] = [[ln.x_start, ln.x_end, ln.y_right, ln.y_left] for ln in self.course.lanes]
        return out


def trajectories(bs, case, w, sc, vp, tire) -> tuple[np.ndarray, dict, np.ndarray]:
    """(t [s], named trajectories on the start and the collocation points, widths [s])."""
    from ocp.core.two_track import NX, controls, physical
    from tmeasy_sym.model.vehicle import STATES
    from tmeasy_sym.model.vehicle_loads import WHEELS, wheel_positions

    layout, d = bs.layout, bs.degree
    _, start, Z, U = (np.array(a) for a in layout.split(ca.DM(w)))
    T = np.array(layout.interval_times(ca.DM(w))).ravel()
    dtau = np.diff(bs.points) / (bs.points[-1] - bs.points[0])
    widths = T * dtau * sc["time"]
    c = np.array(ca.collocation_points(d, "radau"))
    t0 = np.concatenate([[0.0], np.cumsum(widths)[:-1]])
    t = np.concatenate([[0.0], (t0[:, None] + widths[:, None] * c[None, :]).ravel()])
    x0 = np.array(case.P[3 : 3 + len(STATES)], dtype=float)
    v0 = float(start[1].item()) * sc["v"]
    x0 = np.array(rolling_start_like(x0, v0, vp))
    x0[1] = float(start[0].item()) * sc["Y"]
    cols = [np.array(physical(ca.DM(Z[:, k]), sc, vp)[0]).ravel() for k in range(Z.shape[1])]
    X = np.column_stack([x0, *cols])
    acc = np.column_stack([Z[NX : NX + 2, :1], Z[NX : NX + 2]]) * sc["a"]
    u = np.array([np.array(controls(ca.DM(U[:, k]), sc)).ravel() for k in range(U.shape[1])]).T
    out = {f"{n} [{u}]": X[i] for i, (n, u) in enumerate(state_names(STATES))}
    out["ax [m/s^2]"], out["ay [m/s^2]"] = acc
    per_column = np.concatenate([[0], np.repeat(np.arange(U.shape[1]), d)])
    out["delta [rad]"] = u[0, per_column]
    for i, wname in enumerate(WHEELS):
        out[f"TB_{wname} [N m]"] = u[5 + i, per_column]
    vx, vy, r, delta = X[3], X[4], X[5], out["delta [rad]"]
    out["beta [rad]"] = np.arctan2(vy, vx)
    for i, (xi, yi) in enumerate(wheel_positions(vp)):
        steer = delta if i < 2 else 0.0
        angle = np.arctan2(vy + r * xi, vx - r * yi) - steer
        out[f"alpha_{WHEELS[i]} [rad]"] = angle
    return t, out, widths


def rolling_start_like(x0: np.ndarray, v0: float, vp) -> np.ndarray:
    """``x0`` (a rolling start) at the speed ``v0`` [m/s]: vx and the spins rescaled."""
    x = np.array(x0, dtype=float)
    ratio = v0 / x[3]
    x[3] *= ratio
    x[6:10] *= ratio
    return x


def answer(bs, case, w, stats, ok, status, problem, tire, vehicle, sc, vp) -> LaneChangeResult:
    """The :class:`LaneChangeResult` of the solution ``w`` of solver ``bs`` (module docstring)."""
    t, out, widths = trajectories(bs, case, w, sc, vp, tire)
    X, Y, psi = out["X [m]"], out["Y [m]"], out["psi [rad]"]
    course = case.course
    times = np.interp([course.lanes[0].x_start, course.x_end], X, t)
    v0 = float(out["vx [m/s]"][0])
    alphas = np.array([out[k] for k in out if k.startswith("alpha_")])
    message = (
        f"IPOPT: {status} after {stats['iter_count']} iterations"
        f" ({problem.objective}, v0 = {v0:.4f} m/s, N = {bs.layout.nodes})"
    )
    return LaneChangeResult(
        success=ok, status=status, message=message, objective=problem.objective,
        entry_speed_m_s=v0, time_s=float(times[1] - times[0]),
        max_lateral_acceleration_m_s2=float(np.abs(out["ay [m/s^2]"][1:]).max()),
        max_slip_angle_deg=float(np.degrees(np.abs(out["beta [rad]"]).max())),
        max_tire_slip_angle_deg=float(np.degrees(np.abs(alphas[:, 1:]).max())),
        max_gate_violation_m=float(gate_violation(course, case.body, X, Y, psi).max()),
        iterations=int(stats["iter_count"]), solve_time_s=float(stats["t_wall_total"]),
        nodes=bs.layout.nodes, t=t, outputs=out, mesh_x=bs.points, course=course,
        body=case.body, replay={"widths": widths},
    )  # fmt: skip


def state_names(states):
    """(name, unit) of each of ``states`` (names of :data:`tmeasy_sym.model.vehicle.STATES`)."""
    from tmeasy_sym.model.vehicle import STATE_UNITS

    return zip(states, STATE_UNITS, strict=True)
