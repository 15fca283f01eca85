"""Solve the double lane change: problem, solver and entry function.

:func:`solve_lane_change` builds (once per structure) IPOPT on the NLP of
:mod:`ocp.problems.lane_change.nlp`, starts it from the centre path
(:func:`~ocp.problems.lane_change.nlp.path_guess`) and replays the answer's
controls with IDAS (:mod:`ocp.problems.lane_change.replay`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from types import SimpleNamespace

import casadi as ca
import numpy as np

from ocp.blas import limit_threads
from ocp.options import MAX_NODES, SolverOptions
from ocp.problem import V0_MAX, V0_MIN
from ocp.solve import SUCCESS, nlpsol_options
from ocp.two_track import parameter_vector, rolling_start, scales_function
from ocp.two_track_nlp import numeric_vehicle
from ocp.two_track_solve import VEHICLE_BARRIER, VEHICLE_PIVOT_ORDER, polish
from tmeasy_sym.cache import call_lock, keyed_cache
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.checks import require_finite
from tmeasy_sym.sim.simulation import structure_key

from .course import Course, VehicleBody, body_of, iso3888_2, mesh_points, x_range
from .nlp import OBJECTIVES, answer_guess, bounds, build_parts, path_guess, start_bounds

#: Default number of mesh intervals (about; :func:`~.course.mesh_points`).
DEFAULT_NODES = 80
#: Control penalty (the stop's, :data:`ocp.two_track_solve.CONTROL_PENALTY`).
CONTROL_PENALTY = 1e-4
#: Reference speed [m/s] of the scales and of the guess for max-entry-speed.
V_REF = 15.0
#: Largest gate violation [m] of the replay on an adequate mesh.
REPLAY_TOLERANCE = 0.01
#: Relative shortfall of the answer's entry speed below a fixed v0 that means infeasible.
ENTRY_TOLERANCE = 1e-6
#: Status of a fixed entry speed above the course's largest.
INFEASIBLE = "Infeasible_Entry_Speed"


@dataclass(frozen=True, slots=True, kw_only=True)
class LaneChangeProblem:
    """The double lane change of one vehicle.

    Attributes
    ----------
    objective : str
        "max-entry-speed" (the entry speed free, the largest wanted) or
        "min-time" (the entry speed ``v0`` fixed, the time from X = 0 to the
        course's end the least).
    v0 : float or None
        Entry speed [m/s] of min-time, V0_MIN to V0_MAX; None for max-entry-speed.
    mu : float
        Friction factor of the road on the tire's ``mu`` [-] > 0.
    gate_margin : float
        The lanes narrowed by this much on each edge in the NLP [m] >= 0
        (the replay is measured against the true lanes).
    """

    objective: str = "max-entry-speed"
    v0: float | None = field(default=None, metadata={"unit": "m/s"})
    mu: float = field(default=1.0, metadata={"unit": "-"})
    gate_margin: float = field(default=0.0, metadata={"unit": "m"})

    def __post_init__(self) -> None:
        if self.objective not in OBJECTIVES:
            raise ParameterError(
                "objective", self.objective, f"must be one of {', '.join(OBJECTIVES)}"
            )
        if self.objective == "min-time":
            if self.v0 is None:
                raise ParameterError("v0", None, "is needed by objective min-time")
            if not V0_MIN <= require_finite("v0", self.v0) <= V0_MAX:
                raise ParameterError("v0", self.v0, f"must be in [{V0_MIN:g}, {V0_MAX:g}] m/s")
        elif self.v0 is not None:
            raise ParameterError("v0", self.v0, "applies to objective min-time only")
        if not require_finite("mu", self.mu) > 0:
            raise ParameterError("mu", self.mu, "must be > 0")
        if not require_finite("gate_margin", self.gate_margin) >= 0:
            raise ParameterError("gate_margin", self.gate_margin, "must be >= 0 m")


class LaneChangeSolver:
    """IPOPT on the lane-change NLP of one tire structure, course, body, mesh and objective."""

    def __init__(self, tire, course, body, points, objective, margin, solver) -> None:
        start = time.perf_counter()
        self.course, self.body, self.points = course, body, np.asarray(points, dtype=float)
        self.objective, self.margin, self.degree = objective, margin, 3
        parts, self.layout, self.n_eq = build_parts(
            tire, course, body, self.points, self.degree, objective, CONTROL_PENALTY, margin
        )
        nlp = parts.nlp()
        self.n_g = nlp["g"].size1()
        limit_threads(solver.blas_threads)
        self.solver = ca.nlpsol("lane_change", "ipopt", nlp, nlpsol_options(solver, parts))
        self._polish = lambda: ca.nlpsol("lane_change_polished", "ipopt", nlp,
                                         nlpsol_options(polish(solver), parts))  # fmt: skip
        self._polished = None
        self.scales = scales_function(tire)
        self.build_time_s = time.perf_counter() - start

    def numeric_scales(self, P) -> dict:
        return {k: float(v) for k, v in self.scales(P=P).items()}

    def solve(self, P, w0, vx0, delta_max, polished=False) -> tuple[np.ndarray, dict]:
        """(w, stats) of one IPOPT run from ``w0``; ``vx0`` the entry speed's (lo, hi) [m/s].

        ``polished``: IPOPT with the options of :func:`ocp.two_track_solve.polish`
        (a start near the optimum: a small barrier, bounds pushed little).
        """
        sc = self.numeric_scales(P)
        y0 = start_bounds(self.course, self.body, self.points[0], self.margin)
        b = bounds(self.layout, self.n_eq, self.n_g, sc, self.points, y0, vx0, delta_max)
        if polished and self._polished is None:  # built on first use
            self._polished = self._polish()
        solver = self._polished if polished else self.solver
        with call_lock(solver):
            start = time.perf_counter()
            sol = solver(p=P, x0=w0, **b)
            stats = {**solver.stats(), "t_wall_total": time.perf_counter() - start}
        return np.array(sol["x"], dtype=float).ravel(), stats


_SOLVERS = keyed_cache("ocp.problems.lane_change.solve._SOLVERS")


def lane_change_solver(tire, course, body, points, objective, margin, solver) -> LaneChangeSolver:
    """The cached solver of this structure (built on first use)."""
    key = (structure_key(tire), course, body, tuple(points), objective, margin,
           solver.structure())  # fmt: skip
    return _SOLVERS.get(
        key, lambda: LaneChangeSolver(tire, course, body, points, objective, margin, solver)
    )


def lane_change_solver_options(**options) -> SolverOptions:
    """The stop's solver options (:func:`ocp.two_track_solve.vehicle_solver_options`)."""
    defaults = {"throw": False, "mumps_pivot_order": VEHICLE_PIVOT_ORDER, **VEHICLE_BARRIER}
    return SolverOptions(**{**defaults, **options})


def case_of(problem: LaneChangeProblem, tire, vehicle, body: VehicleBody | None = None):
    """Course, body and P of ``problem`` (P's start speed the reference speed)."""
    body = body or body_of(vehicle, tire)
    course = iso3888_2(body.width)
    v_ref = V_REF if problem.v0 is None else problem.v0
    x0 = rolling_start(vehicle, v_ref)
    x0[0] = x_range(course, body)[0]
    road = SimpleNamespace(lane_width=0.0, curve_radius=None, mu_left=problem.mu,
                           mu_right=problem.mu, path="lane change")  # fmt: skip
    P = parameter_vector(road, tire, vehicle, x0)
    return SimpleNamespace(course=course, body=body, P=P, v_ref=v_ref)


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
    collocation points), ``mesh_x`` the mesh points of the CG's X.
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

    def summary(self) -> dict:
        """The JSON keys of ``tmeasy lane-change`` (the speed or the time by objective)."""
        keys = ["success", "status", "message", "objective"]
        keys.append("entry_speed_m_s" if self.objective == "max-entry-speed" else "time_s")
        keys += ["max_lateral_acceleration_m_s2", "max_slip_angle_deg",
                 "max_tire_slip_angle_deg", "max_gate_violation_m", "iterations",
                 "solve_time_s", "nodes", "replay_max_gate_violation_m",
                 "replay_time_s"]  # fmt: skip
        out = {k: getattr(self, k) for k in keys}
        if self.objective == "max-entry-speed":
            out["time_s"] = self.time_s
        else:
            out["entry_speed_m_s"] = self.entry_speed_m_s
        out["vehicle_width_m"] = self.body.width
        out["lanes"] = [[ln.x_start, ln.x_end, ln.y_right, ln.y_left] for ln in self.course.lanes]
        return out


def solve_lane_change(
    problem: LaneChangeProblem,
    *,
    tire,
    vehicle,
    nodes: int = DEFAULT_NODES,
    solver: SolverOptions | None = None,
    body: VehicleBody | None = None,
    replay_controls: bool = True,
    refine: bool = True,
    initial: LaneChangeResult | None = None,
) -> LaneChangeResult:
    """The ISO 3888-2 double lane change of ``vehicle`` on ``tire`` (module docstring).

    ``nodes`` is the about-number of mesh intervals (:func:`~.course.mesh_points`).
    min-time: where the NLP's entry speed (free below v0, :mod:`.nlp`) ends
    more than ENTRY_TOLERANCE below v0, the status is :data:`INFEASIBLE` and
    the message names both speeds.  Where the replay leaves a lane by more
    than REPLAY_TOLERANCE and ``refine`` is set, the problem is solved again
    on twice the nodes from the answer; still so, the status is
    "Mesh_Inadequate".

    Raises
    ------
    ParameterError
        Bad problem values or ``nodes``.
    """
    if isinstance(nodes, bool) or not isinstance(nodes, int) or not 8 <= nodes <= MAX_NODES:
        raise ParameterError("nodes", nodes, f"must be an integer in [8, {MAX_NODES}]")
    solver = solver or lane_change_solver_options()
    case = case_of(problem, tire, vehicle, body)
    pace = None
    if initial is not None:  # the refined mesh follows the answer's time (course.mesh_points)
        pace = (initial.outputs["X [m]"], 1.0 / np.maximum(initial.outputs["vx [m/s]"], 0.1))
    points = mesh_points(case.course, case.body, nodes, pace)
    bs = lane_change_solver(tire, case.course, case.body, points, problem.objective,
                            problem.gate_margin, solver)  # fmt: skip
    sc, vp = bs.numeric_scales(case.P), numeric_vehicle(vehicle)
    if initial is None:
        w0 = path_guess(bs.layout, case.course, points, case.v_ref, sc, vp)
    else:
        w0 = answer_guess(bs.layout, points, initial.t, initial.outputs, sc, vp)
    vx0 = (V0_MIN, V0_MAX if problem.v0 is None else problem.v0)
    w, stats = bs.solve(case.P, w0, vx0, vehicle.delta_max, polished=initial is not None)
    status = str(stats["return_status"])
    ok = status in SUCCESS
    result = _result(bs, case, w, stats, ok, status, problem, tire, vehicle, sc, vp)
    if initial is not None:
        result = replace(result, iterations=result.iterations + initial.iterations,
                         solve_time_s=result.solve_time_s + initial.solve_time_s)  # fmt: skip
    short = problem.v0 is not None and result.entry_speed_m_s < problem.v0 * (1 - ENTRY_TOLERANCE)
    if ok and short:  # min-time: the entry speed had to fall below v0
        return _infeasible(result, problem.v0)
    if ok and replay_controls:
        result = _replayed(result, bs, case, w, sc, tire, vehicle)
        coarse = result.replay_max_gate_violation_m > REPLAY_TOLERANCE
        if coarse and refine and 2 * nodes <= MAX_NODES:
            return solve_lane_change(problem, tire=tire, vehicle=vehicle, nodes=2 * nodes,
                                     solver=solver, body=body,
                                     refine=False, initial=result)  # fmt: skip
        if coarse:
            result = _mesh_inadequate(result)
    return result


def _infeasible(result: LaneChangeResult, v0: float) -> LaneChangeResult:
    """``result`` marked INFEASIBLE: its entry speed had to fall below the given v0."""
    message = (
        f"entry speed v0 = {v0:g} m/s is above the largest entry speed of this course, about"
        f" {result.entry_speed_m_s:.4f} m/s (the min-time NLP lowered it; N = {result.nodes});"
        f" {result.message}"
    )
    return replace(result, success=False, status=INFEASIBLE, message=message)


def _mesh_inadequate(result: LaneChangeResult) -> LaneChangeResult:
    """``result`` marked "Mesh_Inadequate": its replay leaves a lane by more than the tolerance."""
    message = (
        f"the replay leaves a lane by {result.replay_max_gate_violation_m:.4f} m (at most"
        f" {REPLAY_TOLERANCE:g} m) at t = {result.replay['violation_time_s']:.3f} s;"
        f" {result.message}"
    )
    return replace(result, success=False, status="Mesh_Inadequate", message=message)


def trajectories(bs, case, w, sc, vp, tire) -> tuple[np.ndarray, dict, np.ndarray]:
    """(t [s], named trajectories on the start and the collocation points, widths [s])."""
    from ocp.two_track import NX, controls, physical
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
    out = {f"{n} [{u}]": X[i] for i, (n, u) in enumerate(_units(STATES))}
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


def _result(bs, case, w, stats, ok, status, problem, tire, vehicle, sc, vp) -> LaneChangeResult:
    from .course import gate_violation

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


def _replayed(result, bs, case, w, sc, tire, vehicle) -> LaneChangeResult:
    """``result`` with the IDAS replay of its controls (:mod:`.replay`)."""
    from ocp.two_track import nlp_layout
    from tmeasy_sym.model.vehicle import STATES
    from tmeasy_sym.model.vehicle_loads import WHEELS

    from .replay import measure, replay

    out, d = result.outputs, bs.degree
    names = ("delta [rad]", *(f"TB_{wn} [N m]" for wn in WHEELS))
    U = np.array([out[n][1::d] for n in names])
    x0 = np.array([out[f"{n} [{u}]"][0] for n, u in _units(STATES)])
    layout = nlp_layout(tire)
    model = np.concatenate([np.array(layout.part(ca.DM(case.P), g)).ravel()
                            for g in ("road", "tire", "vehicle")])  # fmt: skip
    try:
        t, X = replay(tire, x0, model, result.replay["widths"], U)
    except RuntimeError as err:
        return replace(result, success=False, status="Replay_Failed",
                       message=f"IDAS failed in the replay: {err}; {result.message}")  # fmt: skip
    m = measure(case.course, case.body, t, X)
    return replace(result, replay_max_gate_violation_m=m["max_gate_violation_m"],
                   replay_time_s=m["time_s"],
                   replay={**result.replay, "t": t, "states": X, "violation": m["violation"],
                           "violation_time_s": m["max_gate_violation_time_s"]})  # fmt: skip


def _units(states):
    from tmeasy_sym.model.vehicle import STATE_UNITS

    return zip(states, STATE_UNITS, strict=True)
