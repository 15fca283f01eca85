"""Solve the double lane change: problem, solver and entry function.

:func:`solve_lane_change` builds (once per structure) IPOPT on the NLP of
:mod:`ocp.problems.lane_change.nlp`, solves it on half the nodes from the
centre path (:func:`~ocp.problems.lane_change.nlp.path_guess`), then on the
requested mesh from that answer (mesh continuation, CASADI_NOTES), replays
the answer's controls with IDAS (:mod:`ocp.problems.lane_change.replay`)
and, where the replay leaves a lane by more than REPLAY_TOLERANCE, solves
once more on twice the nodes.

What was chosen, and why
------------------------
- Time stays the independent variable and the nodes are placed in X by
  bounds (X at each interval's end fixed), each interval with its own time
  T_k: the stop's Radau block, scaled model and compiled derivatives are
  reused unchanged (one kernel-cache entry for both problems), and every
  gate window covers whole intervals (:mod:`.course`).  The spatial
  reformulation (dz/dX = f/Xdot) would have needed a new block and its
  compile.
- The whole body, not the CG: its four corners within the lane while they
  are in its X range, its side lines outside the lanes' end cones; the
  windows are placed at psi = 0 and the corner windows widened by
  CORNER_MARGIN (0.25 m) for the yaw angle (:mod:`.course`).
- Brakes free, no drive torque, steering free within delta_max; the brake
  torques rise and fall in no less than BRAKE_RISE_TIME = 0.1 s (0 to
  TBmax): without that limit the optimum switched 4000 N m from one
  interval to the next, and the wheel's spin-up transient, which the
  collocation does not resolve, made the replay drift (1.9 cm against
  1.3 cm at N = 92, the same mesh).
- max-entry-speed: -v0 + 1e-3*(time); min-time: time - 10*v0 with v0 free
  below the given speed (an exact penalty, scaled).  A too fast v0 is then
  no infeasible NLP (a restoration phase to the iteration limit) but one
  that converges to a lower entry speed; max-entry-speed on the same mesh,
  from that answer, then says whether v0 is above the largest entry speed
  (status Infeasible_Entry_Speed, the message naming both speeds).
- The refined mesh's interval lengths follow half the X and half the time
  of the coarse answer (:func:`~.course.mesh_points`), and the refined solve
  starts from the coarse answer with the polish options of
  :func:`ocp.core.two_track.polish` (33 iterations against 48 with the
  stop's defaults).

Measured (HMMWV on its tires, mu 0.8, default nodes 100: about 114
intervals after the continuation from about 57; a 2-core machine shared with
other jobs, so the times vary by up to 2x; ``tmeasy lane-change [...] --json``):

===============================  ===============  =====  ======  =====  ======  =====  =====
case                             result           iter.  IPOPT   wall   replay  ay     beta
                                                         [s]     [s]    [mm]    [m/s2] [deg]
===============================  ===============  =====  ======  =====  ======  =====  =====
(max-entry-speed)                22.2224 m/s      99     14.6    23.2   7.6     6.29   9.28
--objective min-time --v0 20     4.3837 s         382    95.6    109.6  3.9     6.72   10.69
--objective min-time --v0 21.78  4.6279 s         138    15.5    23.0   4.5     6.67   9.80
--objective min-time --v0 22.667 Infeasible_E...  253    49.4    59.6   -       -      -
===============================  ===============  =====  ======  =====  ======  =====  =====

(result: the entry speed, or the time from X = 0 to 61 m; replay: the IDAS
replay's largest gate violation; ay: the largest lateral acceleration;
beta: the largest vehicle side-slip angle; the largest tire slip angle is
19 to 21 degrees.  22.667 m/s is 1.02 times the largest: exit 3, the
message names 22.2218 m/s, max-entry-speed's on that mesh.)  The penalty
falls short within about 1 % below the largest: the min-time NLP lowers
such an entry speed (to 21.985 to 21.994 m/s); max-entry-speed then finds
v0 feasible, and min-time is solved again from that answer with v0 fixed:
at 22.1 m/s 4.9675 s, replay 2.4 mm, 395 iterations in all, 135.6 s of IPOPT
(158 s wall).  Should that fail too, the status is "Entry_Speed_Not_Reached"
(exit 3), not a wrong "infeasible".  The min-time solve at 20 m/s is slow:
164 iterations on the coarse mesh and 218 on the fine one.

The max-entry-speed answer brakes from 22.2 m/s to about
8 m/s by X = 33 m (lane 3), using the front brakes unequally to yaw the car,
and coasts through lane 5.  The mesh matters: the largest entry speed was
22.389, 22.402 and 22.412 m/s at N = 56, 92 and 133 without the brake-rate
limit, whose replays left the lanes by 56, 18 and 4.8 mm.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from types import SimpleNamespace

import casadi as ca
import numpy as np

from ocp.core.blas import limit_threads
from ocp.core.limits import V0_MAX, V0_MIN
from ocp.core.options import MAX_NODES, SolverOptions
from ocp.core.solve import SOLVED, nlpsol_options
from ocp.core.two_track import (
    nlp_layout,
    numeric_vehicle,
    parameter_vector,
    polish,
    rolling_start,
    scales_function,
    vehicle_solver_options,
)
from tmeasy_sym.cache import call_lock, keyed_cache
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.checks import require_finite
from tmeasy_sym.sim.simulation import structure_key

from .course import VehicleBody, body_of, iso3888_2, mesh_points, x_range
from .nlp import OBJECTIVES, answer_guess, bounds, build_parts, path_guess, start_bounds
from .result import LaneChangeResult, answer, state_names

#: Default number of mesh intervals (about; :func:`~.course.mesh_points`).
DEFAULT_NODES = 100
#: Control penalty (the stop's, :data:`ocp.problems.two_track_braking.solve.CONTROL_PENALTY`).
CONTROL_PENALTY = 1e-4
#: Fewest nodes of the coarse mesh of the continuation (:func:`solve_lane_change`).
COARSE_MIN = 20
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

        ``polished``: IPOPT with the options of :func:`ocp.core.two_track.polish`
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
    coarse: bool = True,
    initial: LaneChangeResult | None = None,
    fixed_entry: bool = False,
) -> LaneChangeResult:
    """The ISO 3888-2 double lane change of ``vehicle`` on ``tire`` (module docstring).

    ``nodes`` is the about-number of mesh intervals (:func:`~.course.mesh_points`).
    min-time: where the NLP's entry speed (free below v0, :mod:`.nlp`) ends
    more than ENTRY_TOLERANCE below v0, the status is :data:`INFEASIBLE` and
    the message names both speeds.  Where the replay leaves a lane by more
    than REPLAY_TOLERANCE and ``refine`` is set, the problem is solved again
    on twice the nodes from the answer; still so, the status is
    "Mesh_Inadequate".  With ``coarse`` (and no ``initial`` answer to start
    from) the problem is solved first on half the nodes from the centre path
    and then on ``nodes`` from that answer (mesh continuation: IPOPT's
    iterations from the centre path are cheaper on the coarse mesh).
    Iterations and times count every solve.  ``fixed_entry`` (min-time) bounds
    the entry speed to v0 exactly (the second try where the penalty fell short).

    Raises
    ------
    ParameterError
        Bad problem values or ``nodes``.
    """
    if isinstance(nodes, bool) or not isinstance(nodes, int) or not 8 <= nodes <= MAX_NODES:
        raise ParameterError("nodes", nodes, f"must be an integer in [8, {MAX_NODES}]")
    solver = solver or vehicle_solver_options()
    if initial is None and coarse and nodes >= 2 * COARSE_MIN:
        first = solve_lane_change(problem, tire=tire, vehicle=vehicle, nodes=nodes // 2,
                                  solver=solver, body=body, replay_controls=False,
                                  refine=False, coarse=False)  # fmt: skip
        if first.status in SOLVED or first.status == INFEASIBLE:
            initial = first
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
    if fixed_entry:
        vx0 = (problem.v0, problem.v0)
    w, stats = bs.solve(case.P, w0, vx0, vehicle.delta_max, polished=initial is not None)
    status = str(stats["return_status"])
    ok = status in SOLVED
    result = answer(bs, case, w, stats, ok, status, problem, tire, vehicle, sc, vp)
    if initial is not None:
        result = replace(result, iterations=result.iterations + initial.iterations,
                         solve_time_s=result.solve_time_s + initial.solve_time_s)  # fmt: skip
    short = problem.v0 is not None and result.entry_speed_m_s < problem.v0 * (1 - ENTRY_TOLERANCE)
    if ok and short and replay_controls:  # min-time: the entry speed had to fall below v0
        return _infeasible(result, problem, tire, vehicle, nodes, solver, body)
    if ok and short:  # a coarse step of the continuation: the fine mesh decides
        return replace(result, success=False, status=INFEASIBLE)
    if ok and replay_controls:
        result = _replayed(result, bs, case, w, sc, tire, vehicle)
        coarse = result.replay_max_gate_violation_m > REPLAY_TOLERANCE
        if coarse and refine and 2 * nodes <= MAX_NODES:
            return solve_lane_change(problem, tire=tire, vehicle=vehicle, nodes=2 * nodes,
                                     solver=solver, body=body, refine=False,
                                     initial=result, fixed_entry=fixed_entry)  # fmt: skip
        if coarse:
            result = _mesh_inadequate(result)
    return result


def _infeasible(result, problem, tire, vehicle, nodes, solver, body) -> LaneChangeResult:
    """``result`` (min-time, its entry speed lowered below v0) checked by max-entry-speed
    on the same mesh from it: INFEASIBLE where v0 is above that largest entry speed."""
    v0 = problem.v0
    best = solve_lane_change(replace(problem, objective="max-entry-speed", v0=None), tire=tire,
                             vehicle=vehicle, nodes=nodes, solver=solver, body=body,
                             replay_controls=False, initial=result)  # fmt: skip
    effort = {"iterations": best.iterations, "solve_time_s": best.solve_time_s}
    if best.status in SOLVED and v0 <= best.entry_speed_m_s:  # v0 can pass: fix it, again
        again = solve_lane_change(problem, tire=tire, vehicle=vehicle, nodes=nodes,
                                  solver=solver, body=body, initial=best,
                                  fixed_entry=True)  # fmt: skip
        if again.status in SOLVED:
            return again
        effort = {"iterations": again.iterations, "solve_time_s": again.solve_time_s}
    if best.status not in SOLVED or v0 <= best.entry_speed_m_s:
        why = (
            f"the min-time NLP lowered the entry speed v0 = {v0:g} m/s to"
            f" {result.entry_speed_m_s:.4f} m/s, and max-entry-speed gave"
            f" {best.entry_speed_m_s:.4f} m/s ({best.status}); with v0 fixed it did not converge"
        )
        return replace(result, success=False, status="Entry_Speed_Not_Reached",
                       message=f"{why}; {result.message}", **effort)  # fmt: skip
    message = (
        f"entry speed v0 = {v0:g} m/s is above the largest entry speed of this course,"
        f" {best.entry_speed_m_s:.4f} m/s (max-entry-speed, N = {best.nodes}; the min-time"
        f" NLP lowered v0 to {result.entry_speed_m_s:.4f} m/s); {result.message}"
    )
    return replace(result, success=False, status=INFEASIBLE, message=message, **effort)


def _mesh_inadequate(result: LaneChangeResult) -> LaneChangeResult:
    """``result`` marked "Mesh_Inadequate": its replay leaves a lane by more than the tolerance."""
    message = (
        f"the replay leaves a lane by {result.replay_max_gate_violation_m:.4f} m (at most"
        f" {REPLAY_TOLERANCE:g} m) at t = {result.replay['violation_time_s']:.3f} s;"
        f" {result.message}"
    )
    return replace(result, success=False, status="Mesh_Inadequate", message=message)


def _replayed(result, bs, case, w, sc, tire, vehicle) -> LaneChangeResult:
    """``result`` with the IDAS replay of its controls (:mod:`.replay`)."""
    from tmeasy_sym.model.vehicle import STATES
    from tmeasy_sym.model.vehicle_loads import WHEELS

    from .replay import measure, replay

    out, d = result.outputs, bs.degree
    names = ("delta [rad]", *(f"TB_{wn} [N m]" for wn in WHEELS))
    U = np.array([out[n][1::d] for n in names])
    x0 = np.array([out[f"{n} [{u}]"][0] for n, u in state_names(STATES)])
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
