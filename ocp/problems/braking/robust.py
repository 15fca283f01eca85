"""An answer never worse than the baselines, on an adequate mesh.

:func:`solve_braking` orchestrates the low-level solve of :mod:`.solve`:

1. :func:`.problem.stop_bound` refuses a car that cannot stop (before any
   solve) and gives the point-mass bound of the binding limit;
2. both baselines (:mod:`.baselines`: full brake, slip controller; same
   model, start, brake capacity and rate limit) are simulated;
3. on the mesh (``transcription.nodes``, or :func:`.replay.default_nodes`),
   the NLP is solved from the guess (or ``initial``), and every converged
   answer is replayed (4.).  Where it fails, lands above the best baseline
   by more than BASELINE_TOLERANCE or fails the replay, it is solved again
   from the best baseline's trajectory, from
   the locked wheel with the slip bound lifted (where locking pays, the
   bound excludes the better solutions; the NLP is then a relaxation of the
   same OCP) and from the linear guess; the first adequate answer, else the
   best converged one, is kept and ``stats["start"]`` names its start.  On
   a mesh at least twice as fine as the maneuver's own
   (:func:`.replay.default_nodes`) the first start is that coarse mesh's
   answer (:func:`_from_coarse`; after ``initial`` where one is given);
4. the answer's control is re-simulated with the OCP's model
   (:func:`.replay.replay`: the open loop from the start, and each interval
   from the discrete state at its start); where the replayed distance
   differs from the discrete one by more than MESH_TOLERANCE, or the answer
   is still worse than a baseline, N is doubled (at most MAX_REFINEMENTS
   times), starting from the previous answer and the baselines; where the
   largest defect lies in the brake onset's layer (its interval starts
   before ONSET_LAYERS onset widths of the stop), the onset grading is also
   multiplied by ONSET_REFINEMENT, up to MAX_ONSET_GRADING (:func:`refined`).
   Where the grading stays, the mesh kept no adequate answer and the replay
   failed by more than 32 times the tolerance, N is multiplied by 4 or 8
   instead (:func:`mesh_factor`; never beyond the finest mesh of the
   doublings), and the start the previous answer's chain of meshes began
   from is made afresh first, before the previous answer (:meth:`_Case.starts`).
   A mesh whose kept answer is adequate is refined too where another start
   converged to an answer no worse than the baselines, shorter by more than
   PURSUE_MARGIN, that the mesh could not resolve: the next mesh starts from
   it (:func:`_pursued`), and the adequate answer stays the fallback.
   There is no
   other way to pass: an answer whose replay still differs after the last
   doubling is returned with ``success=False`` and the status
   "Mesh_Inadequate", its message giving the replayed and discrete
   distances and the largest multiple-shooting defect (state, time).

Status of the result: IPOPT's where it converged on an adequate mesh and is
no worse than the baselines (``success``); otherwise ``success=False`` with
the status "Mesh_Inadequate", "Worse_Than_Baseline" or IPOPT's failure.

Tolerance: the answer counts as no worse when its distance is at most
(1 + BASELINE_TOLERANCE) times the best baseline's; within that margin but
above the baseline, the baseline itself is returned as the answer
(:func:`_no_worse`), so a successful result is never longer than a baseline.
1e-4 relative: where a baseline is the optimum itself (a weak brake fully applied), the discrete
distance differs from the simulated one by the mesh's error (measured below
3e-7 on adequate meshes), far within it; a real loss (0.03 % and up) is not.
"""

from __future__ import annotations

import time
from dataclasses import replace
from functools import partial

import numpy as np

from tmeasy_sym.errors import SimulationError, SolverError

from ...core.limits import TIME_BUDGET, Budget, check_time_budget
from ...core.options import MAX_NODES, SolverOptions, TranscriptionOptions
from ...core.solve import SOLVED
from ...core.transcription import ONSET_WIDTH
from ...drive.driver import BASELINE_TOLERANCE
from ...drive.search import (
    BudgetSpent,
    StartSearch,
    agrees,
    hopeless,
    pursued,
    ranking,
    search_meshes,
    try_starts,
)
from ...verify.replay import MESH_TOLERANCE
from .baselines import BaselineRun, locked_wheel, slip_controller
from .guess import check_initial, guess_from_run, guess_run
from .problem import BrakingProblem, free_rolling_state, parameter_vector, stop_bound
from .replay import default_nodes, replay
from .result import BrakingResult
from .solve import braking_solver, numeric_scales, solve_mesh

#: Mesh doublings at most.
MAX_REFINEMENTS = 3
#: Relative margin by which an answer that failed the mesh check must be shorter than the
#: kept one (its discrete distance) for the next mesh to start from it (:func:`_pursued`).
PURSUE_MARGIN = 1e-3
#: Relative margin over the shortest converged answer of a mesh beyond which a start's answer
#: there is hopeless: the next mesh does not try that start again (:func:`_hopeless`).
FAR_WORSE = 0.05
#: Relative margin within which two starts' converged answers on one mesh agree: the
#: mesh's optimum is found, and where it fails the replay, the mesh (not the start) is
#: what is lacking (:func:`_solve_mesh`).  Half the replay's MESH_TOLERANCE: closer than
#: the replay can tell two answers apart.
AGREE = 5e-4
#: The onset's layer, in onset widths of the mesh grading (ONSET_WIDTH of tf).
ONSET_LAYERS = 3.0
#: Factor on the onset grading per refinement where the defect sits there, and its cap.
ONSET_REFINEMENT, MAX_ONSET_GRADING = 10.0, 100.0


def run_baselines(problem, tire, car) -> tuple[dict[str, BaselineRun], dict[str, str]]:
    """Runs of the baselines that stopped, and the reasons of those that did not."""
    runs, failed = {}, {}
    for f in (locked_wheel, slip_controller):
        try:
            run = f(problem, tire=tire, car=car)
            runs[run.name] = run
        except SimulationError as err:
            failed[f.__name__.replace("_", " ")] = str(err)
    return runs, failed


def _as_run(result: BrakingResult) -> BaselineRun:
    """A solution's trajectories as a run (a start on another mesh)."""
    return BaselineRun(
        name="previous mesh",
        stopping_distance_m=result.stopping_distance_m,
        stopping_time_s=result.stopping_time_s,
        t=result.t,
        outputs=result.outputs,
    )


#: The search's time budget ran out (before a start, or during a solve).
_BudgetSpent = BudgetSpent

#: The first start's name on the user's mesh, as the fallback starts name the same run.
_FALLBACK_NAMES = {"slip_controller": "slip controller"}


class _Case(StartSearch):
    """One problem with its baselines; solves it from named starts within a budget.

    The search's hooks (:class:`ocp.drive.search.StartSearch`): the figure is
    the stopping distance, an answer is resolved where its replay passes the
    mesh check (``stats["mesh_check"]``), good where it converged no worse
    than the best baseline; the rules' numbers are this module's.
    """

    agree = AGREE
    far_worse = FAR_WORSE
    pursue_margin = PURSUE_MARGIN
    converged_statuses = SOLVED
    value_key = "distance_m"
    aliases = _FALLBACK_NAMES
    always = frozenset({"previous mesh"})

    def __init__(self, problem, tire, car, solver: SolverOptions, budget: Budget) -> None:
        super().__init__(budget)
        self.problem, self.tire, self.car = problem, tire, car
        self.solver = replace(solver, throw=False)
        self.bound = stop_bound(problem, tire, car)
        self.runs, self.failed = run_baselines(problem, tire, car)
        self.best_baseline = min(
            (r.stopping_distance_m for r in self.runs.values()), default=np.inf
        )
        self.start = free_rolling_state(problem, tire, car)

    @staticmethod
    def value(result: BrakingResult) -> float:
        return result.stopping_distance_m

    @staticmethod
    def resolved(result: BrakingResult) -> bool:
        return bool(result.stats.get("mesh_check"))

    def check(self, result: BrakingResult) -> BrakingResult:
        return _checked(self, result)

    def good(self, result: BrakingResult) -> bool:
        """Converged and no worse than the best baseline."""
        limit = self.best_baseline * (1 + BASELINE_TOLERANCE)
        return result.success and result.stopping_distance_m <= limit

    def solve(self, transcription, name: str, run=None, initial=None, lifted=False):
        """Solve from a run, a vector or the transcription's guess; None on a bad start.

        Raises _BudgetSpent where no time is left before the start, or the
        solve was stopped by the time left (its attempt is recorded first).
        """
        left = self.time_left(name, transcription.nodes)
        started = time.perf_counter()
        problem = replace(self.problem, slip_margin=None) if lifted else self.problem
        if run is not None:
            bs = braking_solver(
                self.tire, problem.rate_limited, transcription, self.solver, problem.friction
            )
            sc = numeric_scales(bs, parameter_vector(problem, self.tire, self.car))
            args = (problem, self.tire, self.car, bs.layout, bs.grading, sc)
            initial = guess_from_run(run, *args)
        try:
            result = solve_mesh(
                problem,
                tire=self.tire,
                car=self.car,
                transcription=transcription,
                solver=self.solver,
                initial=initial,
                max_wall_time=None if left is None else max(left, 1e-3),
            )
        except (RuntimeError, SimulationError) as err:
            wall = time.perf_counter() - started
            self.attempts.append(
                {
                    "start": name,
                    "nodes": transcription.nodes,
                    "status": "error",
                    "error": str(err),
                    "iterations": 0,
                    "time_s": wall,
                }
            )
            return None
        self.attempts.append(
            {
                "start": name,
                "nodes": transcription.nodes,
                "status": result.status,
                "distance_m": result.stopping_distance_m,
                "iterations": result.iterations,
                "time_s": time.perf_counter() - started,
            }
        )
        if result.status == TIME_BUDGET:
            raise _BudgetSpent
        result.stats["start"] = name
        return replace(result, problem=self.problem)

    def starts(
        self,
        previous,
        skip: str | None = None,
        ranking: dict | None = None,
        fresh_first: bool = False,
    ):
        """(name, run, lifted) of the fallback starts, but ``skip``.

        Best baseline first, the linear guess last (``run`` None: made by
        :func:`_linear`); on a refined mesh (``ranking``: a start's converged
        distance on the mesh before, :func:`_ranking`) the starts that
        converged there go first, shortest first, the linear guess among
        them, and the others follow in that order.  Measured on 5 m/s, -20 deg
        (mu = 1, TBmax = 3000 N m): at N = 40 the slip controller's and the
        linear guess's 2.7659 m, the locked wheel's 2.7832 and the lifted
        locked wheel's 2.8911 m; at N = 80, with the linear guess last, the
        lifted locked wheel ran into the iteration limit (500, 4.7 s) before
        the linear guess agreed with the slip controller; ranked, the linear
        guess agrees third and the search takes 2.6 s instead of 7.8, with
        the same 2.764836 m.  ``previous`` (the answer of the mesh before)
        is the first start; with ``fresh_first`` (a mesh more than twice as
        fine as the one before, :func:`mesh_factor`) the start its chain of
        meshes began from (:func:`origin`), made afresh on this mesh, goes
        before it: the coarse answer interpolated onto a mesh 4 or 8 times as
        fine carries the coarse mesh's unresolved onset.  Measured from N = 80
        to 320 (paper tire): 5 m/s on -10 deg, the answer of N = 80 433
        iterations to an unresolved 2.046533 m, the slip controller's start
        afresh 51 to the adequate 2.046790759 m (that of the doublings); 5 m/s
        on -20 deg from N = 40, 363 against 53.
        """
        out = []
        for run in sorted(self.runs.values(), key=lambda r: r.stopping_distance_m):
            if run.name != skip:
                out.append((run.name, run, False))
        if "locked wheel" in self.runs:
            out.append(("locked wheel, slip bound lifted", self.runs["locked wheel"], True))
        out.append(("linear", None, False))  # made by _linear, not from a run
        if ranking:
            out.sort(key=lambda start: ranking.get(start[0], np.inf))  # stable: ties keep order
        if previous is not None:
            out.insert(0, ("previous mesh", _as_run(previous), False))
            own = origin(previous)
            fresh = [start for start in out if start[0] == self.alias(own)]
            if fresh_first and fresh:
                out.remove(fresh[0])
                out.insert(0, fresh[0])
        return out


def origin(result: BrakingResult) -> str:
    """The start a result's chain of meshes began from: its own start, or where that is
    "previous mesh", the origin of the answer it was refined from (``stats["origin"]``)."""
    return result.stats.get("origin", result.stats.get("start", ""))


def _first(case: _Case, transcription, initial) -> BrakingResult | None:
    """The solve from ``initial`` or the transcription's guess."""
    if initial is not None:
        return case.solve(transcription, "initial", initial=initial)
    if transcription.guess == "slip_controller" and "slip controller" in case.runs:
        return case.solve(transcription, "slip_controller", run=case.runs["slip controller"])
    return _linear(case, transcription)


def _linear(case: _Case, transcription) -> BrakingResult | None:
    """The solve from the linear guess, made here: a cached solver's own guess option
    is that of the transcription it was built with (the guess is no structure)."""
    run = guess_run(case.problem, case.tire, case.car, "linear")
    return case.solve(replace(transcription, guess="linear"), "linear", run=run)


def _solve_mesh(
    case: _Case,
    transcription,
    initial,
    previous,
    coarse_start: bool = False,
    hopeless: frozenset = frozenset(),
    ranking: dict | None = None,
    last: bool = True,
) -> tuple[BrakingResult | None, BrakingResult | None]:
    """(best, shortest) on one mesh: the first start, then the fallbacks while none is adequate.

    ``best`` is the answer the mesh keeps; ``shortest`` the shortest converged
    answer no worse than the baselines, adequate or not (None if there is none).

    The starts are made here; they run in :func:`ocp.drive.search.try_starts`.
    Every converged answer is replayed (:func:`_checked`); the search stops at
    the first one that is no worse than the baselines and passes the replay
    (adequate), else it keeps the best by :meth:`_Case.rank` (a converged
    answer before a failed one).  A start that converges to an answer the mesh
    cannot resolve (on a refined mesh, typically the previous mesh's answer
    interpolated) thus does not end the search.  ``coarse_start``: the
    user's mesh, which on a mesh at least twice as fine as the maneuver's
    own starts from :func:`_from_coarse` (after ``initial`` where one is
    given, else before the guess).  ``hopeless``: the fallback starts not to
    try (:func:`_hopeless` of the mesh before); ``ranking``: the order of the
    fallback starts (:meth:`_Case.starts`).  On a refined mesh the starts end
    where two of them agree (:func:`_agrees`); on the search's ``last`` mesh
    only the kept adequate answer's start follows.
    """
    candidates = []  # (name, solve)
    if previous is None:
        first = ("first", partial(_first, case, transcription, initial))
        coarse = default_nodes(case.problem, case.tire, case.car) if coarse_start else 0
        if coarse and transcription.nodes >= 2 * coarse:
            from_coarse = ("coarse mesh", partial(_from_coarse, case, transcription, coarse))
            # the caller's own start first; else the coarse mesh's answer, then the guess
            candidates += [first, from_coarse] if initial is not None else [from_coarse, first]
        else:
            candidates.append(first)
    skip = None
    if previous is None and initial is None and transcription.guess == "slip_controller":
        skip = "slip controller"  # the first start was made from it

    def skipped(name: str) -> bool:
        if name in hopeless:
            case.skip(name, transcription.nodes)
            return True
        return False

    # a mesh more than twice as fine as the one before: its chain's own start first
    jump = previous is not None and transcription.nodes > 2 * previous.nodes
    chain = None if previous is None else origin(previous)

    def solve(name, run, lifted):
        found = case.solve(transcription, name, run=run, lifted=lifted)
        if found is not None:
            found.stats["origin"] = chain if name == "previous mesh" else name
        return found

    for name, run, lifted in case.starts(previous, skip, ranking, fresh_first=jump):
        if skipped(name):
            continue
        if run is None:  # the linear guess
            candidates.append((name, partial(_linear, case, transcription)))
        else:
            candidates.append((name, partial(solve, name, run, lifted)))
    return try_starts(case, candidates, transcription.nodes, previous is not None, last)


def _agrees(found: BrakingResult, others: list[BrakingResult]) -> bool:
    """Whether another start's answer on the same mesh is within AGREE of ``found``
    (the agreement rule of :func:`ocp.drive.search.try_starts`, with AGREE).

    On a refined mesh, two starts that converge to one distance (no worse
    than the baselines, both failing the replay) found the mesh's optimum: a
    third start would find it again, and the finer mesh is what the answer
    needs.  Measured on 5 m/s, -10 deg (paper tire): at N = 80 the previous
    mesh's start and the slip controller's both gave 2.046557 m, at N = 160
    2.046760 and 2.046857 m; the further starts there (the locked wheel, the
    lifted locked wheel, 1.45 and 5.15 s, and the linear guess) converged to
    the same or a longer stop: 16.0 s of solves before, 5.2 s after, the same
    2.046791 m.  On 5 m/s, -20 deg at N = 80 2.774592 and 2.775495 m (3.3e-4
    apart), at N = 160 2.774539 and 2.774889 m.  Only on a refined mesh: on the user's mesh the
    fallbacks also look for a different optimum (:func:`_pursued`).  On the
    search's last mesh the start of the adequate answer kept so far (an
    earlier mesh's) is still tried, and only it: resolved on the finest mesh
    it is the answer the search returns (the case of
    ``tests/integration/test_ocp_budget.py``'s SLOW: the lifted locked
    wheel's 2.789861 m at N = 320, against its 2.789969 m at N = 40; the
    locked wheel's start, 500 iterations and 18.7 s there, is left out).
    """
    return agrees(found, others, value=_Case.value, tolerance=AGREE)


def _from_coarse(case: _Case, transcription, coarse: int) -> BrakingResult | None:
    """The solve from the answer on the maneuver's own mesh (N = ``coarse``).

    The first start on a mesh much finer than the maneuver needs (after a
    caller's ``initial``): at low speed the optimum locks and releases the
    wheel in the brake onset, and IPOPT finds that structure on a coarse mesh
    more easily.  Measured with ``tmeasy braking --nodes 800`` (paper tire,
    flat unless said; iterations on the fine mesh, wall time of the command),
    from the coarse answer against the slip controller's start first:

    - 5 m/s: 172 it, 10-12 s, against the iteration limit (500) and then
      this start, 31-38 s; 3 m/s: 247 it, 17 s against 35 s;
    - 5 m/s on -20 deg: 190 it, 13 s, 2.7744 m; the slip controller's start
      failed and the coarse mesh's adequate answer, 2.9029 m, was kept;
    - 5 m/s on 20 deg: 276 it, 15 s (the slip controller's start: 500);
    - 10 and 20 m/s: 49 and 33 it, 4 s each, against 48 and 27 (the same
      distances, the coarse solve's 0.05-0.07 s on top); 40 m/s 23 against 24.
    """
    found, shortest = _solve_mesh(case, replace(transcription, nodes=coarse), None, None)
    # the fine mesh is the coarse one's refinement: it starts from the shortest answer
    # no worse than the baselines, adequate on the coarse mesh or not (its replay is
    # the fine mesh's own check)
    start = shortest or found
    if start is None or not start.success:
        return None
    return case.solve(transcription, "coarse mesh", run=_as_run(start))


def _checked(case: _Case, result: BrakingResult) -> BrakingResult:
    """A converged answer with its replay and mesh check (``stats["mesh_check"]``)."""
    check = replay(result, case.problem, case.tire, case.car, case.start)
    result = _with_checks(case, result, check)
    result.stats["mesh_check"] = _mesh_check(result)
    case.offer(result)
    return result


def solve_braking(
    problem: BrakingProblem,
    *,
    tire,
    car,
    transcription: TranscriptionOptions | None = None,
    solver: SolverOptions | None = None,
    initial: np.ndarray | None = None,
    refine: bool = True,
    time_budget: float | None = None,
) -> BrakingResult:
    """Minimum-distance braking to stand-still, checked against baselines and a replay.

    Parameters
    ----------
    problem : BrakingProblem
    tire, car : tmeasy_sym parameters
    transcription : TranscriptionOptions, optional
        Default: the default options with N from :func:`.replay.default_nodes`.
    solver : SolverOptions, optional
    initial : ndarray, optional
        Scaled decision vector of the first solve (``result.stats["w"]`` of a solve
        with the same transcription); checked for length and finite values.
    refine : bool
        Double N where the mesh is inadequate or the answer worse than a baseline.
    time_budget : float, optional
        Wall time [s] of the whole search (> 0 and finite; default None, no
        budget), counted from this call (the baselines' simulations included).
        Before each start the time left is checked, and each IPOPT solve gets
        it as its ``max_wall_time`` (:mod:`ocp.core.limits`).  Past the budget the
        result has the status "Time_Budget" and ``success=False``: the best
        adequate answer so far (``stats["best_so_far"]`` True), or where
        there is none, no answer (``stopping_distance_m`` nan).

    Returns
    -------
    BrakingResult
        With ``lower_bound_m``, ``limit``, ``baselines``, ``replay_distance_m``,
        ``replay_error``; ``stats["start"]`` the start that won, ``stats["attempts"]``
        every solve (start, nodes, status, iterations, ``time_s``: its guess and
        IPOPT's run; a start that raised has status "error", one the budget
        stopped "Time_Budget", with ``not_run`` where it did not begin).  ``solve_time_s``
        is the sum over every attempt, failed ones included;
        ``stats["answer_solve_time_s"]`` IPOPT's time for the answer kept.

    Raises
    ------
    CannotStopError (a ParameterError)
        If the car cannot stop (:func:`.problem.stop_bound`), before solving.
    ParameterError
        If ``initial`` has the wrong length or non-finite entries, or
        ``time_budget`` is not a number > 0 and finite.
    SolverError
        If no adequate answer no worse than the baselines was found (or the
        budget ran out) and ``solver.throw`` is True (the default).
    """
    budget = Budget(check_time_budget(time_budget))
    return _solve(problem, tire, car, transcription, solver, initial, refine, budget)


def _solve(problem, tire, car, transcription, solver, initial, refine, budget):
    solver = solver or SolverOptions()
    if transcription is None:
        transcription = TranscriptionOptions(nodes=default_nodes(problem, tire, car))
    case = _Case(problem, tire, car, solver, budget)
    if initial is not None:
        bs = braking_solver(
            tire, problem.rate_limited, transcription, case.solver, problem.friction
        )
        initial = check_initial(initial, bs.layout)
    try:
        result = _search(case, transcription, initial, refine)
    except _BudgetSpent:
        result = _out_of_time(case, transcription)
    if not result.success and solver.throw:
        raise SolverError(result.message)
    return result


def _search(case: _Case, transcription, initial, refine) -> BrakingResult:
    """The starts on the user's mesh and its refinements (:func:`solve_braking`, 3. and 4.),
    searched by :func:`ocp.drive.search.search_meshes`."""
    levels = MAX_REFINEMENTS + 1 if refine else 1

    settled = {}  # nodes -> whether the mesh kept an adequate answer

    def solve_mesh(t, level, previous, hopeless, ranking, last):
        # the coarse start on the user's mesh only: a refined mesh has the one before
        start = initial if level == 0 else None
        found, shortest = _solve_mesh(
            case, t, start, previous, level == 0, hopeless, ranking, last
        )
        settled[t.nodes] = found is not None and case.is_adequate(found)
        return found, shortest

    finest = min(transcription.nodes * 2**MAX_REFINEMENTS, MAX_NODES)

    fresh_starts = {name for name, _, _ in case.starts(None)}

    def refine(t, previous):
        # a mesh refined by more than 2 starts from its chain's own start made afresh
        own = None if previous is None else origin(previous)
        fresh = case.alias(own) in fresh_starts
        return refined(t, previous, finest, settled.get(t.nodes, False) or not fresh)

    best = search_meshes(
        case, transcription, levels=levels, max_nodes=finest, refine=refine,
        solve_mesh=solve_mesh,
    )  # fmt: skip
    return _final(case, best, transcription)


def _hopeless(attempts: list[dict], nodes: int) -> frozenset:
    """The starts of one mesh whose answer was more than FAR_WORSE longer than its shortest.

    ``attempts`` are the mesh's (those on ``nodes``; a coarse mesh's inside
    them are left out).  A start that converged there to a stop longer than
    (1 + FAR_WORSE) times the mesh's shortest converged one is not tried on
    the next mesh: it starts from the same baseline run, and on the finer
    mesh it converged longer again or ran into the iteration limit.  A start
    that failed is tried again (it may converge on the finer mesh).
    Measured on the slowest known case (issue 24: 5.708 m/s, -7.514 deg,
    vN 0.0352, m 429.44): "locked wheel" converged at N = 160 to 2.9759 m
    against the shortest 2.7054 m (10 % longer), and then took 500
    iterations and 15.8 s at N = 320 for nothing; the lifted locked wheel,
    3.1 % longer at N = 160, gave the answer at N = 320.  Replaying the
    attempts of the envelope benchmark (540 cases), skipping the starts
    beyond 5 % or 10 % never skipped the answer or a start that ended its
    mesh's search (and saved 27 of the 577 s of its solves); skipping the
    failed starts too skipped the slow case's answer and that of one
    envelope case (paper, 20 m/s, -20 deg, mu 0.5, 1000 N m), and iteration
    caps (3 times the iterations of a converged
    start, at least 100) would have cut 17 starts that converged.
    """
    return hopeless(_Case, attempts, nodes)


def _ranking(attempts: list[dict], nodes: int) -> dict:
    """Start name -> its converged distance on the mesh of ``nodes`` (the shortest if twice).

    The next mesh tries its fallback starts in this order (:meth:`_Case.starts`):
    the start that found the shortest stop tends to find it again.  Measured on
    5 m/s, -20 deg (paper tire): at N = 80 and 160 the locked wheel (2.7883,
    2.8050 m) was tried before the slip controller (2.7755 m at N = 80) in the
    baselines' order, and at N = 320 it took 500 iterations and 13 s before the
    slip controller's start gave the answer, 2.7744 m, in 53.
    """
    return ranking(_Case, attempts, nodes)


def _pursued(shortest: BrakingResult | None, best: BrakingResult) -> BrakingResult | None:
    """A shorter answer than ``best`` that failed the mesh check and is worth a finer mesh.

    Some start may converge, on a mesh that cannot resolve it, to an answer
    no worse than the baselines but shorter by more than PURSUE_MARGIN than
    the adequate one the search kept.  The next mesh then starts from it
    instead of ending the search; the adequate answer stays the fallback,
    and the doublings are MAX_REFINEMENTS as ever.  Measured: 5 m/s on
    -20 deg (TBmax 2000 N m, paper tire) at N = 40, the slip controller's
    start converged to 2.7768 m (replay failed) and the lifted locked
    wheel's to an adequate 2.9030 m, which ended the search; pursued, N = 320
    gives an adequate 2.7744 m (20.7 s against 1.4 s).  On the envelope
    benchmark 8 of 540 cases shorten (by 0.02 % to 2.1 %), and its time grows
    by 16 % (paper) and 8 % (chrono); where the shorter answer's replay stays
    off on every mesh (5 m/s, 20 deg, 3000 N m: 1.1309 m, replayed 1.140 to
    1.159 m) the search runs its doublings for nothing (0.5 s -> 26.6 s).
    """
    return pursued(_Case, shortest, best)


def refined(
    transcription: TranscriptionOptions,
    previous: BrakingResult | None,
    finest: int = MAX_NODES,
    settled: bool = False,
):
    """The next mesh: N doubled, and the onset graded finer where the defect sits there;
    or N times 4, 8, ... where the replay failed far (:func:`mesh_factor`).

    ``previous`` is the answer on the mesh before (None if no start converged
    there): where its largest multiple-shooting defect starts within
    ONSET_LAYERS onset widths (ONSET_WIDTH of the stop time) of the brake
    onset, the onset grading is multiplied by ONSET_REFINEMENT, at most to
    MAX_ONSET_GRADING.  Measured on the paper tire, 20 deg downhill, where
    the wheel locks within milliseconds of the onset: at 1 m/s (mu 0.5,
    TB 1000 and 3000 N m) doubling N alone still failed the replay at
    N = 400 (0.992 m replayed against 0.883 m), N = 100 with the grading
    100 passes it (3.3e-4 and 6.9e-6); at 5 m/s (mu 1, TB 3000 N m) the
    optimum locks the wheel for a moment at 7 ms and N = 240 with grading
    100 passes (9.2e-6), N = 240 and 480 with grading 1000 did not.

    Where the grading stays and the mesh kept no adequate answer (``settled``
    False: the search goes on for the mesh, not to pursue a shorter answer;
    :func:`_search` also sets it where the previous answer's chain of meshes
    began from no baseline run, which the finer mesh could make afresh),
    N is multiplied by :func:`mesh_factor` instead, at most to ``finest``.
    """
    t = replace(transcription, nodes=2 * transcription.nodes)
    if previous is not None and transcription.grading < MAX_ONSET_GRADING:
        layer = ONSET_LAYERS * ONSET_WIDTH * previous.stopping_time_s
        if previous.stats.get("defect_time_s", np.inf) < layer:
            grading = max(transcription.grading, 1.0) * ONSET_REFINEMENT
            t = replace(t, grading=min(grading, MAX_ONSET_GRADING))
    if settled or t.grading != transcription.grading:
        return t  # the grading is the remedy, or a pursuit: N doubled
    factor = mesh_factor(transcription.nodes, previous, finest, transcription.degree)
    return replace(t, nodes=factor * transcription.nodes)


def mesh_factor(
    nodes: int, previous: BrakingResult | None, finest: int = MAX_NODES, degree: int = 3
) -> int:
    """The factor 2**k (k >= 1) on ``nodes`` of the next mesh, from ``previous``'s replay error.

    The smallest k with (2**k)**p >= e/MESH_TOLERANCE (e the replay error of
    ``previous``, p = 2*degree - 1 the Radau collocation's order, the fastest
    a finer mesh can bring the error down), at most ``finest`` (the finest
    such multiple within it).  So N is doubled unless even that order could
    not make the doubled mesh pass: the replay failed by more than 2**p = 32
    times the tolerance (degree 3).  Where ``previous`` passed the replay or
    has no finite error, or there is none, N is doubled.  Measured (paper
    tire; replay errors of the answer the next mesh starts from): 5 m/s on
    -10 deg, 4.8e-2 at N = 80 (grading 100): N = 320 at once, the same
    answer in 6 solves instead of 9; 1 m/s, mu 0.2, 300 N m, 20 kN m/s,
    1.0e-2 at N = 40, and 2.8e-5 at 80 (a drop beyond third order); 2 m/s
    on 20 deg, 7.1e-3 at N = 80 and 1.4e-3 at 160.  Assuming the first or
    the third order instead took such cases to a finer mesh, past the
    adequate answer of the one in between, to a longer answer (docs/ocp.md).
    """
    error = np.inf if previous is None else previous.replay_error
    if not (np.isfinite(error) and error > MESH_TOLERANCE):
        return 2
    order = 2.0 * degree - 1.0
    k = max(1, int(np.ceil(np.log2(error / MESH_TOLERANCE) / order - 1e-9)))
    while k > 1 and nodes * 2**k > finest:
        k -= 1
    return 2**k


def _with_checks(case: _Case, result: BrakingResult, check) -> BrakingResult:
    distances = {name: None for name in case.failed}
    distances.update({name: r.stopping_distance_m for name, r in case.runs.items()})
    result.stats["attempts"] = list(case.attempts)
    result.stats["baseline_runs"] = dict(case.runs)
    result.stats["defect_state"] = check.defect_state
    result.stats["defect_time_s"] = check.defect_time_s
    return replace(
        result,
        lower_bound_m=case.bound.distance_m,
        limit=case.bound.limit,
        baselines=distances,
        replay_distance_m=check.distance_m,
        replay_error=check.error,
        replay_defect=check.defect,
    )


def _mesh_check(result: BrakingResult) -> str:
    """ "replay" if the replayed distance is within MESH_TOLERANCE, else ""."""
    return "replay" if result.replay_error <= MESH_TOLERANCE else ""


def _final(case: _Case, best: BrakingResult | None, transcription) -> BrakingResult:
    """The kept answer with its honest status, message and time.

    Every start counts in ``solve_time_s`` (a failed one too); the answer's
    own IPOPT time stays in ``stats["answer_solve_time_s"]``.
    """
    result = _verdict(case, best, transcription)
    return replace(
        result,
        solve_time_s=sum(a["time_s"] for a in case.attempts),
        stats={
            **result.stats,
            "attempts": list(case.attempts),
            "answer_solve_time_s": result.solve_time_s,
            "best_so_far": False,
            "time_budget_s": case.budget.seconds,
            "skipped_starts": list(case.skipped),
        },
    )


def _out_of_time(case: _Case, transcription) -> BrakingResult:
    """The result of a search the budget cut: the best adequate answer so far, or none.

    The answer is what the search had when the time ran out, not its end (a
    later start or mesh might have shortened it): ``success`` is False, the
    status "Time_Budget", ``stats["best_so_far"]`` True where an adequate
    answer (converged, no worse than the baselines, passing the replay) exists.
    Without one the distance and time are nan.
    """
    ran = sum(1 for a in case.attempts if not a.get("not_run"))
    spent = f"the time budget of {case.budget.seconds:g} s ran out after {ran} solves"
    best = case.adequate
    if best is None:
        result = _no_answer(case, transcription)
        message = f"{TIME_BUDGET}: {spent}, before any adequate answer"
    else:
        result = _no_worse(case, best)
        message = (
            f"{TIME_BUDGET}: {spent}; the best adequate answer so far:"
            f" {result.stopping_distance_m:.6g} m (start: {best.stats['start']},"
            f" N = {best.nodes}), not the end of the search"
        )
    return replace(
        result,
        success=False,
        status=TIME_BUDGET,
        message=message,
        solve_time_s=sum(a["time_s"] for a in case.attempts),
        stats={
            **result.stats,
            "attempts": list(case.attempts),
            "answer_solve_time_s": result.solve_time_s,
            "best_so_far": best is not None,
            "time_budget_s": case.budget.seconds,
            "skipped_starts": list(case.skipped),
        },
    )


def _no_answer(case: _Case, transcription) -> BrakingResult:
    """A result without an answer: no distance, the bound and baselines only."""
    distances = {name: None for name in case.failed}
    distances.update({name: r.stopping_distance_m for name, r in case.runs.items()})
    empty = np.zeros(0)
    return BrakingResult(
        status=TIME_BUDGET,
        success=False,
        message="",
        stopping_distance_m=np.nan,
        stopping_time_s=np.nan,
        t=empty,
        outputs={},
        iterations=0,
        solve_time_s=0.0,
        nodes=transcription.nodes,
        mesh=empty,
        objective=np.nan,
        stats={"start": None, "answer": None, "baseline_runs": dict(case.runs)},
        problem=case.problem,
        lower_bound_m=case.bound.distance_m,
        limit=case.bound.limit,
        baselines=distances,
    )


def _verdict(case: _Case, best: BrakingResult | None, transcription) -> BrakingResult:
    """The kept answer with its honest status and message."""
    if best is None:
        raise SolverError(
            f"no solve of the braking NLP ran (N = {transcription.nodes}):"
            f" {case.attempts[-1].get('error', '') if case.attempts else ''}"
        )
    if not best.success:
        best = _with_checks(case, best, _NO_REPLAY)
        return replace(best, message=best.message + "; no start converged")
    if not best.stats.get("mesh_check"):
        status = "Mesh_Inadequate"
        why = (
            f"the replayed distance {best.replay_distance_m:.6g} m differs from the discrete"
            f" {best.stopping_distance_m:.6g} m by {best.replay_error:.2e} > {MESH_TOLERANCE:g};"
            f" largest defect {best.replay_defect:.2e} in {best.stats['defect_state']}"
            f" at t = {best.stats['defect_time_s']:.4g} s"
        )
    elif not case.good(best):
        status = "Worse_Than_Baseline"
        why = (
            f"the distance {best.stopping_distance_m:.6g} m exceeds the best baseline"
            f" {case.best_baseline:.6g} m"
        )
    else:
        best = replace(best, message=best.message + f"; start: {best.stats['start']}")
        return _no_worse(case, best)
    return replace(
        best, success=False, status=status, message=f"{status}: {why} (N = {best.nodes})"
    )


def _no_worse(case: _Case, best: BrakingResult) -> BrakingResult:
    """The answer, or the best baseline where it is shorter still (within the tolerance).

    Where a baseline is itself the optimum (a weak brake applied at once, at its
    rate), the discrete optimum can only match it up to the mesh's error, which
    has either sign.  A control that the baseline shows to stop shorter on the
    same model is then the better answer: it is returned, its simulated
    trajectory replacing the collocation's, with ``stats["answer"]`` naming it
    and the message giving both distances.  The NLP's own figures stay in
    ``stats`` (``nlp_distance_m``, ``nlp_replay_distance_m``) and ``nlp``.
    """
    best.stats["answer"] = "nlp"
    if not case.runs or best.stopping_distance_m <= case.best_baseline:
        return best
    run = min(case.runs.values(), key=lambda r: r.stopping_distance_m)
    gap = best.stopping_distance_m / run.stopping_distance_m - 1
    stats = {
        **best.stats,
        "answer": f"baseline: {run.name}",
        "nlp_distance_m": best.stopping_distance_m,
        "nlp_replay_distance_m": best.replay_distance_m,
    }
    note = (
        f"; the {run.name} baseline stops in {run.stopping_distance_m:.6g} m, {gap:.1e}"
        f" relative shorter than the discrete optimum {best.stopping_distance_m:.6g} m"
        f" (within the mesh's error): the baseline is the answer"
    )
    return replace(
        best,
        stopping_distance_m=run.stopping_distance_m,
        stopping_time_s=run.stopping_time_s,
        t=run.t,
        outputs=run.outputs,
        replay_distance_m=run.stopping_distance_m,
        replay_error=0.0,
        stats=stats,
        message=best.message + note,
    )


class _NoReplay:
    distance_m = np.nan
    error = np.nan
    defect = np.nan
    defect_state = ""
    defect_time_s = np.nan


_NO_REPLAY = _NoReplay()
