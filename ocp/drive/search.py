"""The search over starts and meshes with hooks: the driver of a problem with its own solver.

:func:`ocp.drive.drive` solves an :class:`ocp.core.OptimalControlProblem`
itself.  A problem that builds and solves its NLP its own way (the quarter
car's braking, :func:`ocp.problems.braking.robust.solve_braking`) runs the same kind of search
through the hooks of a :class:`StartSearch`: what a result's figure is
(:meth:`StartSearch.value`, smaller is better), whether it converged, is no
worse than the baselines (:meth:`StartSearch.good`) and passes the replay
(:meth:`StartSearch.resolved`, after :meth:`StartSearch.check`).  The search
itself is generic:

- :func:`try_starts`: the starts of one mesh in turn, until an answer is
  *adequate* (converged, no worse than the baselines, resolved by the mesh);
  the best by :meth:`StartSearch.rank` is kept, and the shortest converged
  answer no worse than the baselines beside it.  The agreement rule
  (``agree``): on a refined mesh two starts whose answers are no worse than
  the baselines and agree within ``agree`` (relative) found the mesh's
  optimum, and the mesh's starts end there; on the search's last mesh only
  the start of the adequate answer kept so far (:attr:`StartSearch.adequate`,
  of an earlier mesh) is still tried.  With ``stop_unresolved`` a converged
  answer the mesh cannot resolve ends the mesh's starts at once, but on the
  search's last mesh (there is no finer one to go to) the other starts
  follow.
- :func:`search_meshes`: the meshes, coarse to fine (``refine`` gives the next
  from the one before and its answer), until the kept answer is adequate and
  no shorter answer is worth a finer mesh (:func:`pursued`); a refined mesh
  starts from the answer before and tries its other starts in the order of
  their figures on the mesh before (:func:`ranking`), leaving out those far
  worse there (:func:`hopeless`).
- the wall-time budget (:class:`ocp.core.limits.Budget`):
  :meth:`StartSearch.time_left` before each start records a start that did
  not run and raises :class:`BudgetSpent`; the problem's result of an
  out-of-time search is its own (its best adequate answer so far,
  :attr:`StartSearch.adequate`).
- the list of attempts (:attr:`StartSearch.attempts`, one dict per solve:
  ``start``, ``nodes``, ``status``, the figure under ``value_key``,
  ``iterations``, ``time_s``) and of the starts left out
  (:attr:`StartSearch.skipped`).

The numbers of the rules (``agree``, ``far_worse``, ``pursue_margin``) are
the problem's (measured on it); None turns a rule off.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping

from ..core.limits import TIME_BUDGET, Budget

#: IPOPT's statuses of a converged solve.
CONVERGED = frozenset({"Solve_Succeeded", "Solved_To_Acceptable_Level"})


class BudgetSpent(Exception):
    """The search's time budget ran out (before a start, or during a solve)."""


class StartSearch:
    """The state of one search (budget, attempts, the kept adequate answer) and its hooks.

    Subclass it and give :meth:`value`, :meth:`resolved` and, where the
    problem has baselines, :meth:`good`; set the rules' numbers as class
    attributes.
    """

    #: Relative agreement of two starts' answers that ends a refined mesh's starts.
    agree: float | None = None
    #: Relative margin over a mesh's shortest converged answer beyond which a start is not
    #: tried on the next mesh.
    far_worse: float | None = None
    #: Relative margin by which an unresolved answer must beat the kept one to be pursued.
    pursue_margin: float | None = None
    #: Statuses of a converged attempt.
    converged_statuses: frozenset = CONVERGED
    #: The key of an attempt's figure.
    value_key: str = "value"
    #: A start's name as the fallback starts name the same start.
    aliases: Mapping[str, str] = {}
    #: Starts never left out as hopeless (the answer of the mesh before).
    always: frozenset = frozenset()
    #: Whether a converged answer the mesh cannot resolve ends the mesh's starts (the mesh,
    #: not the start, is then what is lacking: :func:`ocp.drive.drive`'s rule).
    stop_unresolved: bool = False

    def __init__(self, budget: Budget) -> None:
        self.budget = budget
        self.attempts: list[dict] = []
        #: (nodes, start) of the starts not tried (:func:`hopeless`, the last mesh's rule)
        self.skipped: list[dict] = []
        #: the best adequate answer so far (the answer of a search cut by the budget)
        self.adequate = None

    # -- the hooks ------------------------------------------------------------------------
    def value(self, result) -> float:
        """The figure of merit of a result (smaller is better)."""
        raise NotImplementedError

    def resolved(self, result) -> bool:
        """Whether the replay confirms the (checked) result on its mesh."""
        raise NotImplementedError

    def converged(self, result) -> bool:
        return bool(result.success)

    def good(self, result) -> bool:
        """Converged and no worse than the baselines (none: converged)."""
        return self.converged(result)

    def check(self, result):
        """The converged ``result`` with its replay (offered as the kept answer)."""
        self.offer(result)
        return result

    def start_of(self, result) -> str:
        """The start a result came from."""
        return result.stats.get("start", "")

    @classmethod
    def alias(cls, name: str) -> str:
        """``name`` as the fallback starts name the same start (:attr:`aliases`)."""
        return cls.aliases.get(name, name)

    # -- the rules ------------------------------------------------------------------------
    def is_adequate(self, result) -> bool:
        return self.good(result) and self.resolved(result)

    def rank(self, result) -> tuple:
        """Resolved answers first, then the smaller figure."""
        return (not self.resolved(result), self.value(result))

    def better(self, a, b):
        """The converged one of the two with the smaller figure (a failed one if none)."""
        if a is None or (not self.converged(a) and b is not None):
            return b
        if b is None or not self.converged(b):
            return a
        return a if self.value(a) <= self.value(b) else b

    def offer(self, result) -> None:
        """Keep ``result`` as the best so far if adequate and better than the one kept."""
        if self.is_adequate(result) and (
            self.adequate is None or self.value(result) < self.value(self.adequate)
        ):
            self.adequate = result

    def time_left(self, name: str, nodes: int) -> float | None:
        """The time left for a start; records it as not run and raises BudgetSpent if none."""
        left = self.budget.left()
        if left is not None and left <= 0:
            self.record(name, nodes, TIME_BUDGET, 0, 0.0, not_run=True)
            raise BudgetSpent
        return left

    def record(self, name, nodes, status, iterations, time_s, **more) -> None:
        self.attempts.append(
            {
                "start": name,
                "nodes": nodes,
                "status": status,
                "iterations": iterations,
                "time_s": time_s,
                **more,
            }
        )

    def skip(self, name: str, nodes: int) -> None:
        self.skipped.append({"start": name, "nodes": nodes})


def try_starts(
    search: StartSearch,
    candidates: Iterable[tuple[str, Callable]],
    nodes: int,
    refined: bool,
    last: bool,
):
    """(best, shortest) on one mesh from ``candidates`` (name, solve) in turn (module docstring).

    ``best`` is the answer the mesh keeps; ``shortest`` the best converged
    answer no worse than the baselines, resolved or not (None if there is
    none).  A solve returns a result or None (a bad start).  ``refined``: the
    mesh refines one before (the agreement rule applies); ``last``: the
    search's last mesh.
    """
    best = None
    shortest, good, only = None, [], None
    for name, attempt in candidates:
        if only is not None and name != only:
            search.skip(name, nodes)
            continue
        found = attempt()
        if found is None or not search.converged(found):
            if best is None or not search.converged(best):  # no converged answer yet
                best = search.better(best, found)
            continue
        found = search.check(found)
        if search.good(found) and (
            shortest is None or search.value(found) < search.value(shortest)
        ):
            shortest = found
        if best is None or not search.converged(best) or search.rank(found) < search.rank(best):
            best = found
        if search.is_adequate(found):
            break
        if search.stop_unresolved and not last and not search.resolved(found):
            break
        if refined and only is None and search.good(found):
            if agrees(found, good, value=search.value, tolerance=search.agree):
                if not last or search.adequate is None:
                    break
                # the last mesh: the kept adequate answer's start, resolved on it
                kept = search.start_of(search.adequate)
                only = search.alias(kept)
            good.append(found)
    return best, shortest


def search_meshes(
    search: StartSearch,
    first,
    *,
    levels: int,
    max_nodes: int,
    refine: Callable,
    solve_mesh: Callable,
    refine_failed: bool = True,
):
    """The best answer over ``first`` and up to ``levels - 1`` refinements (module docstring).

    ``refine(mesh, previous)`` gives the next mesh (its ``nodes`` at most
    ``max_nodes``, at least twice the one before); ``solve_mesh(mesh, level, previous,
    hopeless, ranking, last)`` gives (best, shortest) on one mesh
    (:func:`try_starts`).  A mesh where no start converged goes on to the next
    one where ``refine_failed``, else it ends the search.  The best answer is
    the best by :meth:`StartSearch.rank` of the meshes' (a converged one
    before a failed one).
    """
    best, previous, t, hopeless_, ranking_ = None, None, first, frozenset(), None
    for level in range(levels):
        if level:
            if 2 * t.nodes > max_nodes:
                break  # no finer mesh within the transcription's bound
            t = refine(t, previous)
        begin = len(search.attempts)
        last = level == levels - 1 or 2 * t.nodes > max_nodes
        found, shortest = solve_mesh(t, level, previous, hopeless_, ranking_, last)
        hopeless_ = hopeless(search, search.attempts[begin:], t.nodes)
        ranking_ = ranking(search, search.attempts[begin:], t.nodes)
        if found is None or not search.converged(found):
            best = best or found
            if refine_failed:
                continue
            break
        if best is None or not search.converged(best) or search.rank(found) < search.rank(best):
            best = found
        pursue = pursued(search, shortest, best)
        if search.is_adequate(best) and pursue is None:
            break
        previous = pursue or found
    return best


def agrees(found, others: list, *, value: Callable, tolerance: float | None) -> bool:
    """Whether another answer of ``others`` is within ``tolerance`` (relative) of ``found``."""
    if tolerance is None:
        return False
    d = value(found)
    return any(abs(value(o) - d) <= tolerance * d for o in others)


def hopeless(search: StartSearch, attempts: list[dict], nodes: int) -> frozenset:
    """The starts of the mesh of ``nodes`` whose figure was more than ``far_worse``
    (relative) above its best converged one (a failed start is tried again)."""
    if search.far_worse is None:
        return frozenset()
    key = search.value_key
    mesh = [a for a in attempts if a["nodes"] == nodes]
    converged = [a for a in mesh if a["status"] in search.converged_statuses]
    if not converged:
        return frozenset()
    limit = (1 + search.far_worse) * min(a[key] for a in converged)
    far = [a["start"] for a in converged if a[key] > limit]
    names = {search.alias(name) for name in far}
    return frozenset(names - search.always)


def ranking(search: StartSearch, attempts: list[dict], nodes: int) -> dict:
    """Start name -> its converged figure on the mesh of ``nodes`` (the smallest if twice)."""
    out: dict[str, float] = {}
    for a in attempts:
        if a["nodes"] == nodes and a["status"] in search.converged_statuses:
            name = search.alias(a["start"])
            out[name] = min(out.get(name, float("inf")), a[search.value_key])
    return out


def pursued(search: StartSearch, shortest, best):
    """An unresolved answer better than ``best`` by more than ``pursue_margin``, or None."""
    if search.pursue_margin is None:
        return None
    if shortest is None or shortest is best or search.resolved(shortest):
        return None
    if search.value(shortest) < search.value(best) * (1 - search.pursue_margin):
        return shortest
    return None
