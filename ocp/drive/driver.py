"""One driver for any core problem: starts, mesh refinement, baselines, a time budget.

:func:`drive` solves a :class:`ocp.core.OptimalControlProblem` on a list
of meshes (coarse to fine) from a list of starts and keeps the best
*adequate* answer: a solved NLP whose IDAS replay (:func:`ocp.verify.replay`)
confirms its figure of merit within ``tolerance`` (the problem's
``assess`` decides both the figure and the adequacy).  On the first mesh
every start is tried until one is adequate and no worse than the
baselines; a start that solves but whose replay disagrees (the mesh is too
coarse for it) moves the search to the next mesh at once, which starts
from the best answer so far, interpolated (and, while none is adequate,
from the starts after it).  On the last mesh there is none to move to, so
there an unconfirmed answer is followed by the other starts.

Never worse than the baselines: the baselines are the figures of simple
feasible strategies the problem supplies (simulated, so they are real), and
an answer worse than the best of them is not returned as the optimum: the
result then names the baseline (``answer``) and carries its figure.

Where the problem holds a state at a point the open loop cannot keep (the
launch's driven wheel at the peak of its force), its replay drifts away
from a good answer on any mesh; with ``tracking`` such an answer of the
last mesh (where no finer one can confirm it) is replayed again with one
loop closed around the plan (:class:`ocp.verify.Tracking`); it is adequate
when that replay confirms the figure with a control that stays within
``tolerance`` of its scale from the plan (``Attempt.tracked``), but only
the answer where none of the last mesh's starts is confirmed by the open
loop.  On the meshes before, the open loop alone decides, so an answer it
confirms on a finer mesh is the one it was.

The wall-time budget (:class:`ocp.core.limits.Budget`): every solve gets the
time that is left as its limit; when it is spent the result has the status
``Time_Budget``, ``success`` False, and the best adequate answer so far
(``best_so_far`` True) if there is one.  ``attempts`` lists every solve.

The starts' loop and the meshes' are those of :mod:`ocp.drive.search`
(:func:`~ocp.drive.search.try_starts`, :func:`~ocp.drive.search.search_meshes`)
with the hooks of :class:`_CoreSearch`.  A problem that builds and solves
its own NLP (the braking problems) runs on the same search through hooks of
its own, with further rules (the agreement of two starts, the starts ranked
by the mesh before, hopeless starts left out, a shorter unresolved answer
pursued).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import partial
from typing import NamedTuple

import casadi as ca

from tmeasy_sym.errors import ParameterError

from ..core.limits import TIME_BUDGET, Budget, check_time_budget
from ..core.options import SolverOptions
from ..core.problem import OptimalControlProblem
from ..core.solve import CoreSolver, Guess, OcpSolution
from ..core.transcription import Transcription
from ..verify.replay import MESH_TOLERANCE, Replay, Tracking, replay
from .search import StartSearch, search_meshes, try_starts

#: Status when a baseline beat every adequate answer of the NLP.
BASELINE = "Baseline_Better"
#: Status when no attempt gave an adequate answer.
NOT_ADEQUATE = "No_Adequate_Answer"
#: Relative margin over the best baseline within which the braking problems count an
#: answer as no worse (:func:`ocp.problems.braking.robust.solve_braking`, where its choice
#: is measured, and the two-track stop); :func:`drive`'s own margin is its ``tolerance``.
BASELINE_TOLERANCE = 1e-4


@dataclass(frozen=True, slots=True, kw_only=True)
class Attempt:
    """One solve: mesh, start, IPOPT's outcome, the figure and its check."""

    nodes: int
    start: str
    status: str
    iterations: int
    solve_time_s: float
    value: float | None
    adequate: bool
    replay_error: float | None
    tracked: bool = False

    def as_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__slots__}


@dataclass(frozen=True, slots=True, kw_only=True)
class DriveResult:
    """What :func:`drive` found.

    Attributes
    ----------
    success, status, message
        ``success`` when an adequate answer no worse than the baselines was
        found within the budget (status IPOPT's, or :data:`BASELINE` with a
        baseline as the answer); :data:`ocp.core.limits.TIME_BUDGET` when the
        budget ran out.
    solution, replay : OcpSolution, Replay or None
        The answer's NLP solution and replay (the best adequate one, or the
        best solved one where none is adequate).
    value : float or None
        The answer's figure (the baseline's where a baseline is the answer).
    answer : str
        "nlp" or the baseline's name.
    best_so_far : bool
        The budget ran out and ``solution`` is the best adequate one so far.
    attempts : tuple of Attempt
    wall_time_s : float
    """

    success: bool
    status: str
    message: str
    solution: OcpSolution | None
    replay: Replay | None
    value: float | None
    replay_error: float | None
    answer: str
    best_so_far: bool
    attempts: tuple[Attempt, ...]
    wall_time_s: float
    baselines: dict = field(default_factory=dict)


Assess = Callable[[OcpSolution, Replay], tuple[float, float]]


def _better(a: float, b: float | None, maximize: bool) -> bool:
    return b is None or (a > b if maximize else a < b)


class _Try(NamedTuple):
    """One solve: the solution, its figure and whether its replay confirms it."""

    sol: OcpSolution
    value: float | None
    adequate: bool


class _CoreSearch(StartSearch):
    """The hooks of :func:`drive` on :mod:`ocp.drive.search`: a mesh's starts end at the
    first adequate answer no worse than the baselines, or at a solved one the replay does
    not confirm (the mesh is too coarse; not on the last mesh); the meshes end where the
    best adequate answer is no worse than the baselines.  The answer itself is
    :func:`drive`'s own (the best adequate one, else the best solved one)."""

    stop_unresolved = True

    def __init__(self, budget: Budget, maximize: bool, good_enough: Callable) -> None:
        super().__init__(budget)
        self.maximize, self.good_enough = maximize, good_enough

    def value(self, r: _Try) -> float:
        return -r.value if self.maximize else r.value

    def resolved(self, r: _Try) -> bool:
        return r.adequate

    def converged(self, r: _Try) -> bool:
        return bool(r.sol.success)

    def good(self, r: _Try) -> bool:
        return self.converged(r) and self.good_enough(r.value)


def drive(
    problem: OptimalControlProblem,
    *,
    starts: Mapping[str, Guess],
    meshes: Sequence[Transcription],
    assess: Assess,
    maximize: bool = False,
    baselines: Mapping[str, float] | None = None,
    tolerance: float = MESH_TOLERANCE,
    time_budget: float | None = None,
    options: SolverOptions | None = None,
    tracking: Tracking | None = None,
    P=None,
    solvers: dict | None = None,
) -> DriveResult:
    """Solve ``problem`` robustly (module docstring).

    Parameters
    ----------
    starts : mapping name -> Guess
        Initial guesses, tried in order.
    meshes : sequence of Transcription
        Coarse to fine.
    assess : callable (solution, replay) -> (value, error)
        The figure of merit of a solution and its relative error against
        its replay; adequate when error <= ``tolerance``.
    maximize : bool
        Whether a larger value is better.
    baselines : mapping name -> value
        Figures of feasible simple strategies.
    time_budget : float or None
        Wall time [s] of the whole search.
    tracking : Tracking or None
        On the last mesh, where the open loop's figure disagrees, the replay
        with this feedback (:class:`ocp.verify.Tracking`) decides, if the
        control moves from the plan by at most ``tolerance`` times its scale
        (an optimum held where the open loop is unstable: the driven wheel at
        its peak force).
    P : sequence of float or None
        The parameters to solve at (default the problem's values).
    solvers : dict or None
        Built solvers by mesh (Transcription -> CoreSolver), filled as the
        meshes are built and reused where given again: a sweep over P (the
        problem's values that follow p, :mod:`ocp.core.quantity`) builds each
        mesh's NLP once.  They must be solvers of ``problem`` with ``options``.
    """
    if not starts:
        raise ParameterError("starts", starts, "must hold at least one initial guess")
    if not meshes:
        raise ParameterError("meshes", meshes, "must hold at least one Transcription")
    budget = Budget(check_time_budget(time_budget))
    baselines = dict(baselines or {})
    built = {} if solvers is None else solvers
    t0 = time.perf_counter()
    attempts: list[Attempt] = []
    best_baseline = None
    for name, value in baselines.items():
        if value is not None and math.isfinite(value) and _better(value, best_baseline, maximize):
            best_baseline, baseline_name = value, name

    def good_enough(value: float) -> bool:
        if best_baseline is None:
            return True
        slack = tolerance * max(abs(best_baseline), 1e-12)
        return value >= best_baseline - slack if maximize else value <= best_baseline + slack

    search = _CoreSearch(budget, maximize, good_enough)
    # (value, error, solution, replay) of the best adequate answer, of the best solved one
    # and of the best one only the tracked replay confirms (the last mesh's lower tier)
    found: dict = {"best": None, "fallback": None, "tracked": None}

    def solve(solver, tr, start, init, last) -> _Try:
        sol = solver.solve(init, P=P, max_wall_time=budget.left())
        value = error = None
        rep = None
        if sol.success:
            rep = replay(problem, sol)
            value, error = assess(sol, rep)
            if tracking is not None and last and error > tolerance:
                rep, error = _tracked_replay(problem, sol, assess, tracking, tolerance, rep, error)
        adequate = bool(sol.success and error is not None and error <= tolerance)
        tracked = rep is not None and rep.tracking is not None
        attempts.append(
            Attempt(
                nodes=tr.nodes,
                start=start,
                status=sol.status,
                iterations=sol.iterations,
                solve_time_s=sol.solve_time_s,
                value=value,
                adequate=adequate,
                replay_error=error,
                tracked=tracked,
            )
        )
        fallback, best = found["fallback"], found["best"]
        if sol.success and (fallback is None or _better(value, fallback[0], maximize)):
            found["fallback"] = (value, error, sol, rep)
        if adequate and tracked:
            # kept aside: the mesh's other starts may give one the open loop confirms
            kept = found["tracked"]
            if kept is None or _better(value, kept[0], maximize):
                found["tracked"] = (value, error, sol, rep)
            return _Try(sol, value, False)
        if adequate and (best is None or _better(value, best[0], maximize)):
            found["best"] = (value, error, sol, rep)
        return _Try(sol, value, adequate)

    def solve_mesh(_mesh, level, _previous, _hopeless, _ranking, last):
        if budget.spent():
            return None, None
        tr = meshes[level]
        solver = built.get(tr)
        if solver is None:
            solver = built[tr] = CoreSolver(problem, tr, options)
        elif solver.problem is not problem:
            rule = "must hold solvers of this problem (CoreSolver.problem)"
            raise ParameterError("solvers", tr, rule)
        best, fallback = found["best"], found["fallback"]
        if best is None and fallback is None:
            inits = list(starts.items())
        else:
            src = (best or fallback)[2]
            inits = [
                (
                    f"refined from N={src.mesh.size - 1}",
                    Guess(
                        t=src.t,
                        x=src.x,
                        u=src.u,
                        end_time=src.end_time,
                        z=src.z if src.z.size else None,
                    ),
                )
            ]
            inits += list(starts.items()) if best is None else []

        def candidates():
            for start, init in inits:
                if budget.spent():
                    return
                yield start, partial(solve, solver, tr, start, init, last)

        return try_starts(search, candidates(), tr.nodes, False, last)

    search_meshes(
        search,
        meshes[0],
        levels=len(meshes),
        max_nodes=math.inf,
        refine=lambda mesh, previous: mesh,  # the next of ``meshes``: solve_mesh's level
        solve_mesh=solve_mesh,
    )
    best, fallback = found["best"] or found["tracked"], found["fallback"]
    wall = time.perf_counter() - t0
    return _result(
        best,
        fallback,
        attempts,
        budget,
        wall,
        baselines,
        best_baseline,
        locals().get("baseline_name"),
        good_enough,
    )


def _tracked_replay(problem, sol, assess, tracking, tolerance, rep, error):
    """(replay, error): the tracked replay's where it confirms the figure with a control
    within ``tolerance`` of its scale from the plan, else the open loop's."""
    tracked = replay(problem, sol, tracking=tracking)
    _, tracked_error = assess(sol, tracked)
    control = next(c for c in problem.controls if c.name == tracking.control)
    scale = float(control.scale_at(problem.parameters, ca.DM(sol.P)))
    if tracked_error <= tolerance and tracked.max_correction <= tolerance * scale:
        return tracked, tracked_error
    return rep, error


def _result(
    best, fallback, attempts, budget, wall, baselines, best_baseline, baseline_name, good_enough
) -> DriveResult:
    common = {"attempts": tuple(attempts), "wall_time_s": wall, "baselines": baselines}
    answer = best or fallback
    sol = answer[2] if answer else None
    rep = answer[3] if answer else None
    value = answer[0] if answer else None
    error = answer[1] if answer else None
    if budget.spent() and not (best is not None and good_enough(best[0])):
        message = (
            f"the time budget of {budget.seconds:g} s ran out after {len(attempts)}"
            " solves"
            + ("; the answer is the best adequate one so far" if best else "; no adequate answer")
        )
        return DriveResult(
            success=False,
            status=TIME_BUDGET,
            message=message,
            solution=sol,
            replay=rep,
            value=value,
            replay_error=error,
            answer="nlp",
            best_so_far=best is not None,
            **common,
        )
    if best is None:
        status = attempts[-1].status if attempts else NOT_ADEQUATE
        message = f"no adequate answer in {len(attempts)} solves (last: {status})"
        return DriveResult(
            success=False,
            status=status if status != "Solve_Succeeded" else NOT_ADEQUATE,
            message=message,
            solution=sol,
            replay=rep,
            value=value,
            replay_error=error,
            answer="nlp",
            best_so_far=False,
            **common,
        )
    if not good_enough(best[0]):
        message = (
            f"the baseline {baseline_name!r} ({best_baseline:.6g}) beats the NLP's"
            f" best adequate answer ({best[0]:.6g})"
        )
        return DriveResult(
            success=True,
            status=BASELINE,
            message=message,
            solution=sol,
            replay=rep,
            value=best_baseline,
            replay_error=error,
            answer=baseline_name,
            best_so_far=False,
            **common,
        )
    return DriveResult(
        success=True,
        status=sol.status,
        message=sol.message,
        solution=sol,
        replay=rep,
        value=value,
        replay_error=error,
        answer="nlp",
        best_so_far=False,
        **common,
    )
