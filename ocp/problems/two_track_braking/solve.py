"""Solve the two-track stop: IPOPT from the ABS baseline, never worse than it, on a checked mesh.

:func:`solve_vehicle_braking` is the entry: it simulates the slip-controller
baseline of the same model (``tmeasy_sym.sim``'s ``mu-split-abs`` maneuver,
or ``curve`` with ABS braking in the turn; per-wheel ABS with the driver
holding the lane), solves the NLP (:mod:`.nlp`) from the
starts of :func:`default_starts` in turn, as :mod:`ocp.problems.braking.robust` does for the
quarter car, and keeps the best converged answer.  It then replays the
answer's controls with IDAS (:mod:`.replay`); where the replay
is inadequate, N is doubled once and the stop solved again from the
previous answer.  The starts' loop and the meshes are those of
:mod:`ocp.drive.search` (:func:`~ocp.drive.search.try_starts`,
:func:`~ocp.drive.search.search_meshes`, with the hooks of :class:`_Tries`
and :class:`_Meshes`); this module gives the starts, the baseline, the
replay and the verdict.  Status: IPOPT's, or (``success`` False)
"Worse_Than_Baseline" if no converged answer is at most
(1 + BASELINE_TOLERANCE) times the baseline's distance, or
"Mesh_Inadequate" if the replay of the last answer still fails the check,
or "Time_Budget" past ``time_budget`` (:func:`solve_vehicle_braking`).
Distances are along the lane's centre line for the answer and the
baseline alike (:mod:`.result`).
"""

from __future__ import annotations

import time
from dataclasses import replace
from functools import partial
from types import SimpleNamespace
from typing import Any, NamedTuple

import casadi as ca
import numpy as np

from tmeasy_sym.cache import keyed_cache
from tmeasy_sym.errors import ParameterError, SimulationError
from tmeasy_sym.model.vehicle import STATES
from tmeasy_sym.model.vehicle_functions import two_track_function
from tmeasy_sym.model.vehicle_loads import WHEELS
from tmeasy_sym.sim.simulation import structure_key

from ...core.limits import TIME_BUDGET, Budget, check_time_budget
from ...core.options import MAX_NODES, SolverOptions, TranscriptionOptions
from ...core.solve import SOLVED, IpoptRun
from ...core.transcription import collocation_times, mesh
from ...core.two_track import (
    NX,
    PROBLEM,
    controls,
    nlp_layout,
    numeric_vehicle,
    parameter_vector,
    physical,
    polish,
    rolling_start,
    scales_function,
    vehicle_solver_options,
)
from ...drive.driver import BASELINE_TOLERANCE
from ...drive.search import BudgetSpent, StartSearch, search_meshes, try_starts
from ...verify.replay import MESH_TOLERANCE
from .nlp import along, bounds, build_parts, lane_offset
from .problem import OffLaneStartError, VehicleBrakingProblem, lower_bound
from .replay import LANE_TOLERANCE, adequate, replay
from .result import VehicleBrakingResult, abs_distances, path_length
from .starts import (
    _unit,
    default_starts,
    linear_guess,
    mirror_guess,
    run_guess,
)

#: Default mesh intervals of the vehicle's stop.
DEFAULT_NODES = 60
#: Default weight of the control penalty (TranscriptionOptions.control_penalty) for the vehicle,
#: the quarter car's.  Measured on the HMMWV at 20 m/s, 1e-5 against 1e-4: every distance
#: shorter (0.8/0.2: 50.17323 m against 50.17389 at N = 30, 50.15374 against 50.15513 at
#: N = 50, 50.14200 against 50.14527 at N = 100; uniform 0.8: 28.49824 against 28.49846 at
#: N = 30, 28.49767 against 28.49822 at N = 60) by at most 6.5e-5 relative, the uniform road
#: at N = 50 Solve_Succeeded (95 iterations) instead of the acceptable level (90), but worse
#: convergence elsewhere: uniform N = 60 102 iterations (acceptable level) against 46, N = 100
#: 95 against 30; mu-split N = 100 321 against 272 (acceptable level).  (Uniform N = 200: 133,
#: acceptable level, against 2 x 500, the iteration limit from both starts, with 1e-4.)
#: 1e-3 was worse still (0.8/0.2 at N = 50: 249 iterations, 50.16706 m).
CONTROL_PENALTY = 1e-4


def vehicle_transcription(nodes: int = DEFAULT_NODES, **options) -> TranscriptionOptions:
    """The vehicle's default transcription: N intervals, the control penalty CONTROL_PENALTY."""
    return TranscriptionOptions(nodes=nodes, **{"control_penalty": CONTROL_PENALTY, **options})


class VehicleBrakingSolver:
    """IPOPT on the two-track NLP of one tire structure, path and options."""

    def __init__(self, tire, path: str, transcription: TranscriptionOptions,
                 solver: SolverOptions) -> None:  # fmt: skip
        start = time.perf_counter()
        self.path, self.transcription, self.options = path, transcription, solver
        t = transcription
        parts, self.layout, self.n_eq = build_parts(
            tire, path, t.nodes, t.degree, t.mesh_grading, t.control_penalty
        )
        self.ipopt = IpoptRun("two_track_braking", solver, parts, "two_track_limits")
        self.n_g = self.ipopt.nlp["g"].size1()
        self.solver, self.stop_rule = self.ipopt.solver, self.ipopt.stop_rule
        self.scales = scales_function(tire)
        self.grading = t.mesh_grading
        self.build_time_s = time.perf_counter() - start

    def tau(self) -> np.ndarray:
        """Normalized times of the collocation points."""
        return collocation_times(mesh(self.layout.nodes, self.grading), self.layout.degree)

    def solve(
        self, P: np.ndarray, w0: np.ndarray, delta_max: float, max_wall_time: float | None = None
    ) -> tuple[np.ndarray, dict]:
        """(w, stats) of one IPOPT run from ``w0`` at the parameters ``P``; a run stopped
        by ``max_wall_time`` [s] has the status "Time_Budget"."""
        sc = {k: float(v) for k, v in self.scales(P=P).items()}
        args = {"p": P, "x0": w0, **bounds(self.layout, self.n_eq, self.n_g, sc, delta_max)}
        sol, stats = self.ipopt(max_wall_time=max_wall_time, **args)
        return np.array(sol["x"], dtype=float).ravel(), stats


_SOLVERS = keyed_cache("ocp.problems.two_track_braking.solve._SOLVERS")


def vehicle_solver(tire, path, transcription, solver) -> VehicleBrakingSolver:
    """The cached solver of this structure (built on first use)."""
    key = (structure_key(tire), path, transcription.structure(), solver.structure())
    return _SOLVERS.get(key, lambda: VehicleBrakingSolver(tire, path, transcription, solver))


def abs_baseline(problem: VehicleBrakingProblem, tire, vehicle):
    """(run, summary, brake onset [s]) of the slip-controller baseline on the same model."""
    from tmeasy_sym.sim.vehicle_maneuvers import run_maneuver
    from tmeasy_sym.sim.vehicle_summary import phase_start

    sides = {"mu_left": problem.mu_left, "mu_right": problem.mu_right}
    if problem.path == "straight":
        run, summary = run_maneuver("mu-split-abs", tire=tire, vehicle=vehicle, v0=problem.v0,
                                    **sides)  # fmt: skip
        return run, summary, 0.0
    run, summary = run_maneuver("curve", tire=tire, vehicle=vehicle, v0=problem.v0,
                                radius=problem.curve_radius, **sides)  # fmt: skip
    return run, summary, phase_start(run, "brake")


def trajectories(bs, tire, P, sc: dict, vp, w, problem) -> tuple[np.ndarray, dict, float]:
    """(t [s], named trajectories, tf [s]) of a scaled solution ``w``."""
    tf_s, _, Z, U = (np.array(a) for a in bs.layout.split(ca.DM(w)))
    tf = float(tf_s.item()) * sc["time"]
    x0 = np.asarray(P[len(PROBLEM) - len(STATES) : len(PROBLEM)], dtype=float)
    cols = [np.array(physical(ca.DM(Z[:, k]), sc, vp)[0]).ravel() for k in range(Z.shape[1])]
    X = np.column_stack([x0, *cols])
    acc = np.column_stack([Z[NX : NX + 2, :1] * sc["a"], Z[NX : NX + 2] * sc["a"]])
    Uk = np.repeat(U, bs.layout.degree, axis=1)
    Uk = np.hstack([Uk[:, :1], Uk])
    u = np.array([np.array(controls(ca.DM(Uk[:, k]), sc)).ravel() for k in range(Uk.shape[1])]).T
    layout = nlp_layout(tire)
    parts = [np.array(layout.part(ca.DM(P), g)).ravel() for g in ("road", "tire", "vehicle")]
    F = two_track_function(tire, "SX", "dae", "torque").map(X.shape[1])
    out = F(X, acc, u, *parts)
    sxN, TB = np.array(out[5]), np.array(out[7])
    radius = problem.curve_radius or 0.0
    traj = {f"{n} [{_unit(n)}]": X[i] for i, n in enumerate(STATES)}
    traj["e [m]"] = np.array(lane_offset(X[0], X[1], radius, problem.path), dtype=float).ravel()
    traj["s [m]"] = np.ravel(np.array(along(X[0], X[1], radius, problem.path), dtype=float))
    traj["s [m]"] = traj["s [m]"] - traj["s [m]"][0]
    traj["ax [m/s^2]"], traj["ay [m/s^2]"] = acc
    traj["delta [rad]"] = u[0]
    for i, wname in enumerate(WHEELS):
        traj[f"sxN_{wname} [-]"], traj[f"TB_{wname} [N m]"] = sxN[i], TB[i]
    t = np.concatenate([[0.0], bs.tau()]) * tf
    return t, traj, tf


def solve_vehicle_braking(
    problem: VehicleBrakingProblem,
    *,
    tire,
    vehicle,
    transcription: TranscriptionOptions | None = None,
    solver: SolverOptions | None = None,
    starts: tuple[str, ...] | None = None,
    check_mesh: bool = True,
    refine: bool = True,
    time_budget: float | None = None,
) -> VehicleBrakingResult:
    """Minimum-distance stop of the two-track vehicle (module docstring).

    ``starts`` are the guesses to try in turn ("slip controller", "linear",
    "mirror"), by default :func:`default_starts`.  With ``check_mesh`` the
    answer's controls are replayed (:mod:`.replay`); where the
    replay is not adequate and ``refine`` is set, N is doubled once and the
    stop solved again from the previous answer (then from the default
    starts); an answer whose replay is still inadequate has the status
    "Mesh_Inadequate" and ``success`` False.  Iterations and time count
    every solve.

    ``time_budget`` [s] (> 0 and finite; default None, no budget) bounds the
    wall time of the whole stop, counted from this call (the ABS baseline's
    simulation and the solvers' builds included), as
    :func:`ocp.problems.braking.robust.solve_braking`'s does: before each start the time left
    is checked, and each IPOPT run gets it as its wall-time limit (the
    solver's :class:`~ocp.core.limits.StopRule`; the mirror start's side-swapped
    stop gets what is left).  Past it the result has the status
    "Time_Budget" and ``success`` False: the best adequate answer so far
    (converged, no worse than ABS, its replay passed; ``best_so_far`` True),
    or where there is none, no answer (``stopping_distance_m`` nan).  The
    search ends at its first adequate answer, so a cut stop has none.
    ``attempts`` lists what ran, the run the budget stopped with the status
    "Time_Budget" (a start it stopped before it began has ``not_run``).
    ``time_budget_s`` holds the budget.

    Raises
    ------
    ParameterError
        Bad problem values, or ``time_budget`` not a number > 0 and finite.
    OffLaneStartError
        A curve whose start (the slip-controller run's state at the brake
        onset) lies outside the lane (:func:`check_start_in_lane`), before
        any solve.
    """
    budget = Budget(check_time_budget(time_budget))
    transcription = transcription or vehicle_transcription()
    solver = solver or vehicle_solver_options()
    case = _case(problem, tire, vehicle)
    check_start_in_lane(case)
    order = default_starts(problem) if starts is None else starts
    meshes: list[VehicleBrakingResult] = []  # each mesh's answer, before its check
    nodes: list[int] = []
    search = _Meshes(budget)
    log: list[dict] = []  # every attempt, the meshes' in turn (an out-of-time result's)

    def solve_mesh(t, level, previous, hopeless, ranking, last):
        first = order if previous is None else ("previous mesh", *order)
        result = _solve_mesh(case, t, solver, first, previous, budget, log)
        meshes.append(result)
        nodes.append(t.nodes)
        if check_mesh and result.success:
            result = _checked(case, result, list(nodes))
        search.offer(result)
        return result, None

    try:
        best = search_meshes(
            search, transcription, levels=2 if check_mesh and refine else 1,
            max_nodes=MAX_NODES, refine=_doubled, solve_mesh=solve_mesh, refine_failed=False,
        )  # fmt: skip
    except BudgetSpent:
        return _out_of_time(case, search.adequate, budget, log, transcription)
    if not best.mesh_check:
        return replace(best, time_budget_s=budget.seconds)  # not checked: failed, or off
    if len(meshes) > 1:
        first, again = meshes
        best = replace(best, iterations=first.iterations + again.iterations,
                       solve_time_s=first.solve_time_s + again.solve_time_s,
                       attempts=first.attempts + again.attempts)  # fmt: skip
    return replace(_final(best), time_budget_s=budget.seconds)


def _out_of_time(case, best, budget: Budget, log: list, transcription) -> VehicleBrakingResult:
    """The result of a stop the budget cut: the best adequate answer so far, or none.

    The answer is what the search had when the time ran out, not its end:
    ``success`` False, the status "Time_Budget", ``best_so_far`` True where an
    adequate answer exists; without one the distance and times are nan.
    Iterations and time count every attempt that ran (``log``).
    """
    ran = sum(1 for a in log if not a.get("not_run"))
    spent = f"the time budget of {budget.seconds:g} s ran out after {ran} solves"
    effort = {
        "iterations": sum(a["iterations"] for a in log),
        "solve_time_s": sum(a["time_s"] for a in log),
        "attempts": tuple(log),
        "time_budget_s": budget.seconds,
        "best_so_far": best is not None,
        "success": False,
        "status": TIME_BUDGET,
    }
    if best is not None:
        message = (
            f"{TIME_BUDGET}: {spent}; the best adequate answer so far:"
            f" {best.stopping_distance_m:.6g} m (start: {best.start}, N = {best.nodes}),"
            " not the end of the search"
        )
        return replace(best, message=message, **effort)
    empty = np.zeros(0)
    problem = case.problem
    return VehicleBrakingResult(
        message=f"{TIME_BUDGET}: {spent}, before any adequate answer",
        stopping_distance_m=np.nan,
        stopping_time_s=np.nan,
        lower_bound_m=lower_bound(problem, case.tire, case.vehicle),
        abs_distance_m=case.abs_d,
        abs_path_length_m=case.abs_path,
        max_lateral_offset_m=np.nan,
        nodes=transcription.nodes,
        start=None,
        t=empty,
        outputs={},
        mesh=empty,
        problem=problem,
        **effort,
    )


def _doubled(transcription: TranscriptionOptions, previous) -> TranscriptionOptions:
    return replace(transcription, nodes=2 * transcription.nodes)


class _Try(NamedTuple):
    """One start's solve on a mesh: its name, IPOPT converged, the distance, IPOPT's
    stats, the times, trajectories and stop time."""

    name: str
    ok: bool
    distance: float
    stats: dict
    t: Any
    traj: dict
    tf: float


class _Tries(StartSearch):
    """The starts of one mesh (:func:`ocp.drive.search.try_starts`): a try's figure is its
    distance; it ends the mesh's starts where it converged no worse than the ABS baseline
    (by at most BASELINE_TOLERANCE); the replay checks the mesh's answer, not each try;
    where none converged, the shortest is kept."""

    def __init__(self, abs_d: float | None) -> None:
        super().__init__(Budget(None))
        self.abs_d = abs_d

    @staticmethod
    def value(tr: _Try) -> float:
        return tr.distance

    @staticmethod
    def resolved(tr: _Try) -> bool:
        return True

    def converged(self, tr: _Try) -> bool:
        return tr.ok

    def good(self, tr: _Try) -> bool:
        limit = None if self.abs_d is None else self.abs_d * (1 + BASELINE_TOLERANCE)
        return tr.ok and (limit is None or tr.distance <= limit)

    def better(self, a, b):
        if a is None or (b is not None and self.converged(b) and not self.converged(a)):
            return b
        if b is None or self.converged(a) != self.converged(b):
            return a
        return b if self.value(b) < self.value(a) else a  # the first of the shortest


class _Meshes(StartSearch):
    """The meshes of the stop (:func:`ocp.drive.search.search_meshes`): a mesh's answer is
    adequate where it succeeded and its replay passed (or was not asked for); the finer
    mesh's answer is kept over the coarser one's."""

    @staticmethod
    def value(result: VehicleBrakingResult) -> float:
        return result.stopping_distance_m

    @staticmethod
    def resolved(result: VehicleBrakingResult) -> bool:
        return bool(result.mesh_check.get("adequate", True))

    def rank(self, result: VehicleBrakingResult) -> tuple:
        return (not self.resolved(result), -result.nodes, self.value(result))


def _case(problem, tire, vehicle) -> SimpleNamespace:
    """The problem with its ABS baseline, start state and parameters P."""
    try:
        run, base, t0 = abs_baseline(problem, tire, vehicle)
    except SimulationError:
        run, base, t0 = None, {"stopped": False}, 0.0
    x0 = _start(problem, vehicle, run, t0)
    abs_d, abs_path = abs_distances(run, t0, base, problem)
    return SimpleNamespace(
        problem=problem, tire=tire, vehicle=vehicle, run=run, base=base, t0=t0, x0=x0,
        P=parameter_vector(problem, tire, vehicle, x0), abs_d=abs_d, abs_path=abs_path,
    )  # fmt: skip


def check_start_in_lane(case) -> None:
    """Refuse a stop whose start lies outside its lane (:class:`.problem.OffLaneStartError`).

    In a curve the stop starts from the slip-controller run's state at the
    brake onset (the driver model holding the lane while it corners up to
    it); where that run has already left the lane, no control keeps the
    lane from the first collocation point on, and IPOPT would spend the
    budget on an infeasible NLP (measured: HMMWV, 20 m/s, R = 60 m, 4.39 m
    off the centre line: Infeasible_Problem_Detected in 139 iterations from
    the run, then the budget of 60 s used up from the linear guess).
    """
    problem, x0 = case.problem, case.x0
    e = float(lane_offset(x0[0], x0[1], problem.curve_radius or 0.0, problem.path))
    half = 0.5 * problem.lane_width
    if abs(e) <= half:
        return
    rule = (
        f"at v0 = {problem.v0:g} m/s the stop starts {abs(e):.3g} m off the lane's centre"
        f" line, outside the lane (|e| <= W/2 = {half:g} m): the slip-controller run it"
        f" starts from, the driver holding the lane, has drifted there by the brake onset"
        f" at t = {case.t0:g} s; a larger curve radius, a wider lane or a lower speed"
    )
    raise OffLaneStartError("curve_radius", problem.curve_radius, rule)


def _solve_mesh(
    case, transcription, solver, order, previous, budget: Budget | None = None,
    log: list | None = None,
) -> VehicleBrakingResult:  # fmt: skip
    """The best answer on one mesh from the starts ``order`` in turn.

    Within ``budget`` (:func:`solve_vehicle_braking`): BudgetSpent where it ran
    out before a start or stopped a run; the mesh's attempts, the stopped one
    last, are appended to ``log`` either way.
    """
    budget = budget or Budget(None)
    log = [] if log is None else log
    problem, tire, vehicle, P = case.problem, case.tire, case.vehicle, case.P
    attempts, effort = [], {"iterations": 0, "time_s": 0.0}
    nested: list = []  # the side-swapped solve behind the mirror start: its effort counts

    def time_left(name: str) -> float | None:
        """The time left for the start ``name``; BudgetSpent (recorded) where none is."""
        left = budget.left()
        if left is not None and left <= 0:
            attempts.append({"start": name, "nodes": transcription.nodes, "status": TIME_BUDGET,
                             "iterations": 0, "time_s": 0.0, "not_run": True})  # fmt: skip
            raise BudgetSpent
        return None if left is None else max(left, 1e-3)

    def logged() -> list[dict]:
        """The attempts, the mirror start's own solves before them, named as such."""
        mirror = [{**a, "start": f"mirror: {a['start']}"} for o in nested for a in o.attempts]
        return mirror + attempts

    try:
        time_left(order[0] if order else "")  # before the solver's build
    except BudgetSpent:
        log.extend(logged())
        raise
    bs = vehicle_solver(tire, problem.path, transcription, solver)
    vp = numeric_vehicle(vehicle)
    sc = {k: float(v) for k, v in bs.scales(P=P).items()}
    abs_d, base = case.abs_d, case.base
    makers = {
        "slip controller": lambda: run_guess(bs, case.run, case.t0, base["stopping_time_s"],
                                             sc, vp),
        "linear": lambda: linear_guess(bs, case.x0, sc, vp),
        "mirror": lambda: mirror_guess(
            bs, problem, tire, vehicle, transcription, solver, sc, vp, nested, nested_solve,
        ),
        "previous mesh": lambda: run_guess(
            bs, SimpleNamespace(t=previous.t, outputs=previous.outputs), 0.0,
            previous.stopping_time_s, sc, vp,
        ),
    }  # fmt: skip

    def nested_solve(*args, **options) -> VehicleBrakingResult:
        """The side-swapped stop of the mirror start, within the time left."""
        other = solve_vehicle_braking(*args, time_budget=time_left("mirror"), **options)
        if other.status == TIME_BUDGET:
            nested.append(other)
            raise BudgetSpent
        return other

    def solve_from(name: str) -> _Try:
        time_left(name)
        solver_of_start = bs
        if name == "mirror":  # the swapped optimum mirrored: polished, not solved afresh
            solver_of_start = vehicle_solver(tire, problem.path, transcription, polish(solver))
        w0 = makers[name]()
        w, stats = solver_of_start.solve(P, w0, vehicle.delta_max, time_left(name))
        effort["iterations"] += int(stats["iter_count"])
        effort["time_s"] += float(stats["t_wall_total"])
        t, traj, tf = trajectories(bs, tire, P, sc, vp, w, problem)
        ok = str(stats["return_status"]) in SOLVED
        tried = _Try(name, ok, float(traj["s [m]"][-1]), stats, t, traj, tf)
        attempts.append(
            {
                "start": name,
                "nodes": transcription.nodes,
                "status": str(stats["return_status"]),
                "distance_m": tried.distance,
                "iterations": int(stats["iter_count"]),
                "time_s": float(stats["t_wall_total"]),
            }
        )
        if tried.stats["return_status"] == TIME_BUDGET:
            raise BudgetSpent
        return tried

    def candidates():
        for name in order:
            if name not in makers:
                raise ParameterError("starts", name, f"must be among {', '.join(makers)}")
            if name == "slip controller" and abs_d is None:
                continue
            yield name, partial(solve_from, name)

    try:
        best, _ = try_starts(_Tries(abs_d), candidates(), transcription.nodes, False, True)
    finally:
        log.extend(logged())
    total_iter = effort["iterations"] + sum(other.iterations for other in nested)
    total_time = effort["time_s"] + sum(other.solve_time_s for other in nested)
    kept = [] if best is None else [best]  # none: no start to try (min() raises as before)
    return replace(_result(case, bs, kept, total_iter, total_time), attempts=tuple(logged()))


def _checked(case, result: VehicleBrakingResult, nodes: list) -> VehicleBrakingResult:
    """``result`` with its replay's figures and ``mesh_check``."""
    check = replay(result, case.P, case.tire)
    ok = adequate(check, case.problem.lane_width)
    mesh_check = {"check": "replay", "adequate": ok, "nodes": nodes,
                  "tolerance": MESH_TOLERANCE, "lane_tolerance_m": LANE_TOLERANCE,
                  "defect_state": check.defect_state,
                  "defect_time_s": check.defect_time_s}  # fmt: skip
    return replace(
        result,
        replay_distance_m=check.distance_m,
        replay_relative_error=check.error,
        replay_max_lateral_offset_m=check.max_lateral_offset_m,
        replay_defect=check.defect,
        mesh_check=mesh_check,
    )


def _final(result: VehicleBrakingResult) -> VehicleBrakingResult:
    """``result``, or it marked "Mesh_Inadequate" where its replay fails the check."""
    if result.mesh_check["adequate"]:
        return result
    why = (
        f"the replayed distance {result.replay_distance_m:.6g} m differs from"
        f" the discrete {result.stopping_distance_m:.6g} m by {result.replay_relative_error:.2e}"
        f" (at most {MESH_TOLERANCE:g}), its largest lane offset"
        f" {result.replay_max_lateral_offset_m:.4g} m (at most W/2 + {LANE_TOLERANCE:g} m);"
        f" largest interval defect {result.replay_defect:.2e} in"
        f" {result.mesh_check['defect_state']} at t = {result.mesh_check['defect_time_s']:.4g} s;"
        f" N = {' then '.join(str(n) for n in result.mesh_check['nodes'])}"
    )
    return replace(result, success=False, status="Mesh_Inadequate",
                   message=f"{why}; {result.message}")  # fmt: skip


def _start(problem, vehicle, run, t0: float) -> np.ndarray:
    if problem.path == "straight" or run is None:
        yaw = 0.0 if problem.path == "straight" else problem.v0 / problem.curve_radius
        return rolling_start(vehicle, problem.v0, yaw)
    return np.array([np.interp(t0, run.t, run.outputs[f"{n} [{_unit(n)}]"]) for n in STATES])


def _result(case, bs, tries, total_iter, total_time) -> VehicleBrakingResult:
    problem, abs_d = case.problem, case.abs_d
    converged = [tr for tr in tries if tr[1]]
    name, ok, d, stats, t, traj, tf = min(converged or tries, key=lambda tr: tr[2])
    status = str(stats["return_status"])
    success = ok
    if ok and abs_d is not None and d > abs_d * (1 + BASELINE_TOLERANCE):
        status, success = "Worse_Than_Baseline", False
    message = (
        f"IPOPT: {stats['return_status']} after {stats['iter_count']} iterations from the"
        f" {name} guess (v0 = {problem.v0:g} m/s, mu = {problem.mu_left:g}/{problem.mu_right:g},"
        f" N = {bs.layout.nodes})"
    )
    return VehicleBrakingResult(
        success=success,
        status=status,
        message=message,
        stopping_distance_m=d,
        path_length_m=path_length(t, traj, bs.layout.nodes, bs.layout.degree),
        stopping_time_s=tf,
        lower_bound_m=lower_bound(problem, case.tire, case.vehicle),
        abs_distance_m=abs_d,
        abs_path_length_m=case.abs_path,
        max_lateral_offset_m=float(np.abs(traj["e [m]"]).max()),
        iterations=total_iter,
        solve_time_s=total_time,
        nodes=bs.layout.nodes,
        start=name,
        t=t,
        outputs=traj,
        mesh=mesh(bs.layout.nodes, bs.grading) * tf,
        problem=problem,
    )
