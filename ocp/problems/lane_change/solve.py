"""Solve the double lane change: problem, solver and entry function.

:func:`solve_lane_change` builds (once per structure) IPOPT on the NLP of
:mod:`ocp.problems.lane_change.nlp`, solves it on half the nodes from the
centre path (:func:`~ocp.problems.lane_change.nlp.path_guess`), then on the
requested mesh from that answer (mesh continuation, CASADI_NOTES), replays
the answer's controls with IDAS (:mod:`ocp.problems.lane_change.replay`)
and, where the replay leaves a lane by more than REPLAY_TOLERANCE, solves
once more on twice the nodes.  The meshes are the search of
:mod:`ocp.drive.search` (:func:`~ocp.drive.search.search_meshes`, one start per
mesh), which lists every solve as an attempt and holds the wall-time budget
(``time_budget``: each IPOPT run gets the time left, through the solver's
:class:`~ocp.core.limits.StopRule`).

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
  stop's defaults) where that start is near feasible: its largest
  constraint violation at most POLISH_VIOLATION; a start farther off (such
  as the coarse answer of min-time at 20 m/s from a guess at the full speed,
  whose brakes past the course's end did not carry over to the finer mesh)
  gets the default options, with which it converged instead of ending at the
  iteration limit.
- The centre-path guess runs at GUESS_SPEED (three quarters) of the
  reference speed: at the full speed its turns ask five times the tire's
  grip, and the searches took more iterations, on one machine none at
  20 m/s (the table below).

Measured (HMMWV on its tires, mu 0.8, default nodes 100: about 114
intervals after the continuation from 65; a 2-core machine about three
times slower than the one of earlier figures, two commands at a time, each
on a core of its own, a warm kernel cache; ``tmeasy lane-change [...]
--json``, whose ``attempts`` list the solves):

===============================  ===============  =====  ======  =====  ======  =====  =====
case                             result           iter.  IPOPT   wall   replay  ay     beta
                                                         [s]     [s]    [mm]    [m/s2] [deg]
===============================  ===============  =====  ======  =====  ======  =====  =====
(max-entry-speed)                22.2226 m/s      95     25.7    32.7   7.4     6.29   9.28
--objective min-time --v0 20     4.3817 s         217    78.8    85.2   3.5     6.70   10.67
--objective min-time --v0 21.78  4.6279 s         134    40.4    47.2   4.5     6.67   9.80
--objective min-time --v0 22.667 Infeasible_E...  149    49.0    57.4   -       -      -
--objective min-time --v0 22.1   4.9675 s         334    150.7   165.5  2.4     6.42   9.66
===============================  ===============  =====  ======  =====  ======  =====  =====

(result: the entry speed, or the time from X = 0 to 61 m; replay: the IDAS
replay's largest gate violation; ay: the largest lateral acceleration;
beta: the largest vehicle side-slip angle.  22.667 m/s is 1.02 times the
largest: exit 3, the message names 22.2218 m/s, max-entry-speed's on that
mesh.)  The penalty falls short within about 1 % below the largest: the
min-time NLP lowers such an entry speed (to 21.985 to 21.994 m/s);
max-entry-speed then finds v0 feasible, and min-time is solved again from
that answer with v0 fixed: at 22.1 m/s four solves, 76 + 34 (min-time), 66
(max-entry-speed) and 158 iterations (v0 fixed).  Should that fail too,
the status is "Entry_Speed_Not_Reached" (exit 3), not a wrong
"infeasible".  The coarse mesh starts from the centre path at GUESS_SPEED
times the reference speed; at the full speed the same cases took 99, 664
(min-time at 20 m/s: 164 on the coarse mesh, then IPOPT's limit of 500 on
the fine one, no answer), 138, 253 and 395 iterations on this machine, to
the same answers or worse ones (the largest entry speed 22.2223648 m/s).

The max-entry-speed answer brakes from 22.2 m/s to about
8 m/s by X = 33 m (lane 3), using the front brakes unequally to yaw the car,
and coasts through lane 5.  The mesh matters: the largest entry speed was
22.389, 22.402 and 22.412 m/s at N = 56, 92 and 133 without the brake-rate
limit, whose replays left the lanes by 56, 18 and 4.8 mm.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from types import SimpleNamespace

import casadi as ca
import numpy as np

from ocp.core.limits import TIME_BUDGET, V0_MAX, V0_MIN, Budget, check_time_budget
from ocp.core.options import MAX_NODES, SolverOptions
from ocp.core.solve import SOLVED, IpoptRun
from ocp.core.two_track import (
    nlp_layout,
    numeric_vehicle,
    parameter_vector,
    polish,
    rolling_start,
    scales_function,
    vehicle_solver_options,
)
from ocp.drive.search import BudgetSpent, StartSearch, search_meshes, try_starts
from tmeasy_sym.cache import keyed_cache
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
#: Speed of the centre-path guess as a fraction of the reference speed (v0 for min-time).
#: The centre path's turns (curvature up to about 0.1 1/m) ask 39 m/s^2 at 20 m/s, five
#: times the tire's grip; at three quarters of it IPOPT converged on each case of the table
#: below in as many or fewer iterations, to the same answers or better (at the full speed
#: on another machine min-time at 20 m/s ended at the iteration limit on the fine mesh:
#: the coarse answer differs with the machine's rounding).
GUESS_SPEED = 0.75
#: Largest gate violation [m] of the replay on an adequate mesh.
REPLAY_TOLERANCE = 0.01
#: Relative shortfall of the answer's entry speed below a fixed v0 that means infeasible.
ENTRY_TOLERANCE = 1e-6
#: Status of a fixed entry speed above the course's largest.
INFEASIBLE = "Infeasible_Entry_Speed"
#: Largest constraint violation of a start from an answer (in the NLP's scaled units,
#: :meth:`LaneChangeSolver.start_violation`) that the polish options are used from; a
#: start farther off is solved with the default options.  Measured over the searches of
#: the table below and ``--nodes 30`` (with the guess at the full speed, before
#: GUESS_SPEED): the starts from an answer 2.5 to 1.7e3, each converged polished (the
#: coarse answer on the default mesh: max-entry-speed 1.0e3, min-time at 21.78 m/s 2.6e2,
#: 31 and 52 iterations); at 20 m/s 4.4e5 (the brakes of the untimed tail past X = 61 m,
#: up to 1440 N m on one wheel, interpolated onto the finer mesh), where the polish
#: options ran into IPOPT's restoration phase and its limit of 500 iterations and the
#: default options converged in 145.  With GUESS_SPEED the table's starts from an answer
#: lie at 2.5 to 9.9e2.
POLISH_VIOLATION = 1e4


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
    """IPOPT on the lane-change NLP of one tire structure, course, body, mesh and objective.

    Each of its IPOPT Functions (the default options and, built on first use,
    the polish options) carries a :class:`~ocp.core.limits.StopRule`, which
    holds one solve's wall-time limit (:meth:`solve`'s ``max_wall_time``).
    """

    def __init__(self, tire, course, body, points, objective, margin, solver) -> None:
        start = time.perf_counter()
        self.course, self.body, self.points = course, body, np.asarray(points, dtype=float)
        self.objective, self.margin, self.degree = objective, margin, 3
        parts, self.layout, self.n_eq = build_parts(
            tire, course, body, self.points, self.degree, objective, CONTROL_PENALTY, margin
        )
        self.ipopt = IpoptRun("lane_change", solver, parts)
        self.n_g = self.ipopt.nlp["g"].size1()
        self.solver = self.ipopt.solver
        self._polish = lambda: IpoptRun("lane_change_polished", polish(solver), parts)
        self._polished = None
        self._nlp, self._violation = parts.nlp(), None
        self.scales = scales_function(tire)
        self.build_time_s = time.perf_counter() - start

    def numeric_scales(self, P) -> dict:
        return {k: float(v) for k, v in self.scales(P=P).items()}

    def start_violation(self, P, w0) -> float:
        """The largest violation of the NLP's constraints at ``w0`` (its scaled units).

        The equalities (the collocation and the interval times) by their
        magnitude, the inequalities (bounded below by 0) by how far below 0.
        """
        if self._violation is None:  # built on first use
            nlp = self._nlp
            self._violation = ca.Function("lane_change_g", [nlp["x"], nlp["p"]], [nlp["g"]])
        g = np.array(self._violation(w0, P), dtype=float).ravel()
        worst = max(np.max(np.abs(g[: self.n_eq]), initial=0.0),
                    np.max(-g[self.n_eq :], initial=0.0))  # fmt: skip
        return float(worst)

    def solve(self, P, w0, vx0, delta_max, polished=False, max_wall_time=None):
        """(w, stats) of one IPOPT run from ``w0``; ``vx0`` the entry speed's (lo, hi) [m/s].

        ``polished``: IPOPT with the options of :func:`ocp.core.two_track.polish`
        (a start near the optimum: a small barrier, bounds pushed little).
        ``max_wall_time`` [s]: the run's wall-time limit (None: none); a run
        it stops has the status :data:`~ocp.core.limits.TIME_BUDGET`.
        """
        sc = self.numeric_scales(P)
        y0 = start_bounds(self.course, self.body, self.points[0], self.margin)
        b = bounds(self.layout, self.n_eq, self.n_g, sc, self.points, y0, vx0, delta_max)
        if polished and self._polished is None:  # built on first use
            self._polished = self._polish()
        run = self._polished if polished else self.ipopt
        sol, stats = run(max_wall_time=max_wall_time, p=P, x0=w0, **b)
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
    time_budget: float | None = None,
) -> LaneChangeResult:
    """The ISO 3888-2 double lane change of ``vehicle`` on ``tire`` (module docstring).

    ``nodes`` is the about-number of mesh intervals (:func:`~.course.mesh_points`).
    The search runs on :mod:`ocp.drive.search`: with ``coarse`` (and no
    ``initial`` answer to start from) the problem is solved first on half the
    nodes from the centre path, not replayed (mesh continuation: IPOPT's
    iterations from the centre path are cheaper on the coarse mesh), then on
    ``nodes`` from that answer (from the centre path where the coarse solve
    failed), replayed with IDAS; where the replay leaves a lane by more than
    REPLAY_TOLERANCE and ``refine`` is set, once more on twice the nodes from
    the answer; still so, the status is "Mesh_Inadequate".
    min-time: where the NLP's entry speed (free below v0, :mod:`.nlp`) ends
    more than ENTRY_TOLERANCE below v0 on a replayed mesh, max-entry-speed on
    that mesh says whether v0 is too fast (status :data:`INFEASIBLE`, the
    message naming both speeds) or not (min-time again with the entry speed
    fixed, ``fixed_entry``: its bound is v0 exactly).
    Iterations and times count every solve; ``attempts`` lists them.

    ``time_budget`` [s] (> 0 and finite; None: no budget) bounds the wall
    time of the whole search, counted from this call (the solvers' builds
    and the replays included): before each solve the time left is checked,
    and each IPOPT run gets it as its wall-time limit.  Past it the result has
    the status "Time_Budget", ``success`` False and no answer (its figures
    nan): the search ends at its first adequate answer, so one the budget
    cuts has none.

    Raises
    ------
    ParameterError
        Bad problem values, ``nodes``, or ``time_budget`` not a number > 0
        and finite.
    """
    if isinstance(nodes, bool) or not isinstance(nodes, int) or not 8 <= nodes <= MAX_NODES:
        raise ParameterError("nodes", nodes, f"must be an integer in [8, {MAX_NODES}]")
    run = _Run(problem, Budget(check_time_budget(time_budget)))
    options = {"tire": tire, "vehicle": vehicle, "solver": solver or vehicle_solver_options(),
               "body": body}  # fmt: skip
    try:
        result = _solve(problem, run, options, nodes=nodes, replay_controls=replay_controls,
                        refine=refine, coarse=coarse, initial=initial,
                        fixed_entry=fixed_entry)  # fmt: skip
    except BudgetSpent:
        return _out_of_time(run, case_of(problem, tire, vehicle, body), nodes)
    return replace(result, **run.effort())


class _Run:
    """One call of :func:`solve_lane_change`: its problem, budget and attempts.

    The searches of the call (the min-time problem's, max-entry-speed's check,
    the fixed-entry solve) share the budget and append to ``attempts``.
    """

    def __init__(self, problem: LaneChangeProblem, budget: Budget) -> None:
        self.problem, self.budget = problem, budget
        self.attempts: list[dict] = []

    def effort(self) -> dict:
        """Iterations and IPOPT's time over every attempt, the attempts, the budget."""
        return {
            "iterations": sum(a["iterations"] for a in self.attempts),
            "solve_time_s": sum(a["time_s"] for a in self.attempts),
            "attempts": tuple(self.attempts),
            "time_budget_s": self.budget.seconds,
        }


class _Short(Exception):
    """min-time: a replayed mesh's answer whose entry speed fell below v0 (:func:`_solve`),
    and the about-number of intervals asked of its mesh."""

    def __init__(self, result: LaneChangeResult, nodes: int) -> None:
        super().__init__(result.message)
        self.result, self.nodes = result, nodes


@dataclass(frozen=True, slots=True)
class _Mesh:
    """A mesh of the search: the about-number of intervals asked, the CG's X at its points,
    and whether its answer is replayed."""

    nodes: int
    points: np.ndarray
    replayed: bool


class _Search(StartSearch):
    """The hooks of :mod:`ocp.drive.search` for the lane change.

    A result's figure is -entry speed (max-entry-speed) or the time (min-time);
    it is resolved where its IDAS replay passes every gate within
    REPLAY_TOLERANCE (a mesh not replayed resolves nothing); among unresolved
    answers the finer mesh ranks first (its replay is the nearer).
    """

    value_key = "figure"

    def __init__(self, run: _Run, problem: LaneChangeProblem) -> None:
        super().__init__(run.budget)
        self.problem = problem
        self.attempts = run.attempts  # one list for the call's searches

    def value(self, result) -> float:
        if self.problem.objective == "max-entry-speed":
            return -result.entry_speed_m_s
        return result.time_s

    def converged(self, result) -> bool:
        return result.status in SOLVED or result.status == "Replay_Failed"

    def resolved(self, result) -> bool:
        return bool(result.replay_max_gate_violation_m <= REPLAY_TOLERANCE)

    def rank(self, result) -> tuple:
        return (not self.resolved(result), -result.nodes, self.value(result))

    def short(self, result) -> bool:
        v0 = self.problem.v0
        return v0 is not None and result.entry_speed_m_s < v0 * (1 - ENTRY_TOLERANCE)


def _solve(problem, run, options, *, nodes, replay_controls, refine, coarse, initial,
           fixed_entry) -> LaneChangeResult:  # fmt: skip
    """One search of ``problem`` within ``run`` (:func:`solve_lane_change`'s docstring)."""
    tire, vehicle, body = options["tire"], options["vehicle"], options["body"]
    case = case_of(problem, tire, vehicle, body)
    search = _Search(run, problem)
    vp = numeric_vehicle(vehicle)
    vx0 = (V0_MIN, V0_MAX if problem.v0 is None else problem.v0)
    if fixed_entry:
        vx0 = (problem.v0, problem.v0)

    def mesh(n: int, previous, replayed: bool) -> _Mesh:
        pace = None
        if previous is not None:  # the mesh follows the answer's time (course.mesh_points)
            out = previous.outputs
            pace = (out["X [m]"], 1.0 / np.maximum(out["vx [m/s]"], 0.1))
        return _Mesh(n, mesh_points(case.course, case.body, n, pace), replayed)

    def attempt(name: str, m: _Mesh, previous):
        """The solve of mesh ``m`` from ``previous`` (None: the centre path), recorded."""
        n = m.points.size - 1  # the mesh's intervals
        search.time_left(name, n)
        bs = lane_change_solver(tire, case.course, case.body, m.points, problem.objective,
                                problem.gate_margin, options["solver"])  # fmt: skip
        left = search.time_left(name, n)  # after the build: what the run may take
        sc = bs.numeric_scales(case.P)
        if previous is None:
            w0 = path_guess(bs.layout, case.course, m.points, GUESS_SPEED * case.v_ref, sc, vp)
        else:
            w0 = answer_guess(bs.layout, m.points, previous.t, previous.outputs, sc, vp)
        # the polish options for an answer's start that is near feasible (POLISH_VIOLATION)
        violation = bs.start_violation(case.P, w0)
        polished = previous is not None and violation <= POLISH_VIOLATION
        w, stats = bs.solve(case.P, w0, vx0, vehicle.delta_max, polished=polished,
                            max_wall_time=left)  # fmt: skip
        status = str(stats["return_status"])
        result = answer(bs, case, w, stats, status in SOLVED, status, problem, tire, vehicle,
                        sc, vp)  # fmt: skip
        search.record(name, n, status, result.iterations, result.solve_time_s,
                      objective=problem.objective, figure=search.value(result),
                      entry_speed_m_s=result.entry_speed_m_s, start_violation=violation,
                      options="polish" if polished else "default")  # fmt: skip
        if status == TIME_BUDGET:
            raise BudgetSpent
        if status in SOLVED and m.replayed:
            if search.short(result):
                raise _Short(result, m.nodes)
            result = _replayed(result, bs, case, w, sc, tire, vehicle)
        return result

    first_start = ("given answer", initial) if initial is not None else ("centre path", None)
    if initial is None and coarse and nodes >= 2 * COARSE_MIN:  # the continuation's first mesh
        half = mesh(nodes // 2, None, False)
        found, _ = try_starts(search, [("centre path", lambda: attempt("centre path", half,
                                                                     None))],
                              half.nodes, refined=False, last=False)  # fmt: skip
        if found is not None and found.status in SOLVED:
            first_start = ("coarse mesh", found)
    name, start = first_start
    first = mesh(nodes, start, replay_controls)

    def solve_mesh(m, level, previous, hopeless, ranking, last):
        if level == 0:
            return try_starts(search, [(name, lambda: attempt(name, m, start))], m.nodes,
                              refined=False, last=last)  # fmt: skip
        return try_starts(search, [("mesh before", lambda: attempt("mesh before", m, previous))],
                          m.nodes, refined=True, last=last)  # fmt: skip

    def refined(m: _Mesh, previous) -> _Mesh:
        return mesh(2 * m.nodes, previous, True)

    levels = 2 if refine and replay_controls else 1
    try:
        best = search_meshes(search, first, levels=levels, max_nodes=MAX_NODES, refine=refined,
                             solve_mesh=solve_mesh, refine_failed=False)  # fmt: skip
    except _Short as short:
        return _infeasible(short.result, problem, run, options, short.nodes)
    if best.status in SOLVED and replay_controls and not search.resolved(best):
        best = _mesh_inadequate(best)
    return best


def _infeasible(result, problem, run, options, nodes) -> LaneChangeResult:
    """``result`` (min-time, its entry speed lowered below v0) checked by max-entry-speed
    on the same mesh from it: INFEASIBLE where v0 is above that largest entry speed."""
    v0 = problem.v0
    check = replace(problem, objective="max-entry-speed", v0=None)
    best = _solve(check, run, options, nodes=nodes, replay_controls=False, refine=True,
                  coarse=True, initial=result, fixed_entry=False)  # fmt: skip
    if best.status in SOLVED and v0 <= best.entry_speed_m_s:  # v0 can pass: fix it, again
        again = _solve(problem, run, options, nodes=nodes, replay_controls=True, refine=True,
                       coarse=True, initial=best, fixed_entry=True)  # fmt: skip
        if again.status in SOLVED:
            return again
    if best.status not in SOLVED or v0 <= best.entry_speed_m_s:
        why = (
            f"the min-time NLP lowered the entry speed v0 = {v0:g} m/s to"
            f" {result.entry_speed_m_s:.4f} m/s, and max-entry-speed gave"
            f" {best.entry_speed_m_s:.4f} m/s ({best.status}); with v0 fixed it did not converge"
        )
        return replace(result, success=False, status="Entry_Speed_Not_Reached",
                       message=f"{why}; {result.message}")  # fmt: skip
    message = (
        f"entry speed v0 = {v0:g} m/s is above the largest entry speed of this course,"
        f" {best.entry_speed_m_s:.4f} m/s (max-entry-speed, N = {best.nodes}; the min-time"
        f" NLP lowered v0 to {result.entry_speed_m_s:.4f} m/s); {result.message}"
    )
    return replace(result, success=False, status=INFEASIBLE, message=message)


def _out_of_time(run: _Run, case, nodes: int) -> LaneChangeResult:
    """The result of a search the budget cut: no answer (its figures nan).

    The search ends at its first adequate answer (converged, replayed through
    the gates within REPLAY_TOLERANCE, at the asked entry speed), so a search
    the budget cuts has none to offer; iterations and times count every
    attempt that ran, the attempts list them (the one the budget stopped with
    the status "Time_Budget", a start it stopped before it began ``not_run``).
    """
    ran = sum(1 for a in run.attempts if not a.get("not_run"))
    spent = f"the time budget of {run.budget.seconds:g} s ran out after {ran} solves"
    nan, empty = math.nan, np.zeros(0)
    return LaneChangeResult(
        success=False, status=TIME_BUDGET,
        message=f"{TIME_BUDGET}: {spent}, before any adequate answer",
        objective=run.problem.objective,
        entry_speed_m_s=nan if run.problem.v0 is None else run.problem.v0, time_s=nan,
        max_lateral_acceleration_m_s2=nan, max_slip_angle_deg=nan,
        max_tire_slip_angle_deg=nan, max_gate_violation_m=nan, nodes=nodes, t=empty,
        outputs={}, mesh_x=empty, course=case.course, body=case.body, **run.effort(),
    )  # fmt: skip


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
