"""ocp.drive.search on scripted answers: no NLP, the rules alone.

- try_starts: the first adequate answer ends a mesh's starts; on a refined
  mesh two agreeing answers end them, and on the last mesh only the kept
  adequate answer's start follows; with ``stop_unresolved`` (ocp.drive.drive's
  rule) an unresolved converged answer ends them, but on the last mesh.
- search_meshes: refines until the kept answer is adequate; a failed mesh
  ends the search where ``refine_failed`` is off; the budget's not-run start
  is recorded.
"""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from ocp.core.limits import Budget
from ocp.drive.search import (
    BudgetSpent,
    StartSearch,
    hopeless,
    pursued,
    ranking,
    search_meshes,
    try_starts,
)


class Fake(StartSearch):
    agree, far_worse, pursue_margin, value_key = 1e-3, 0.05, 1e-3, "d"

    @staticmethod
    def value(r):
        return r.d

    @staticmethod
    def resolved(r):
        return r.resolved


def answer(d, resolved=False, success=True, start="s"):
    return SimpleNamespace(d=d, resolved=resolved, success=success, stats={"start": start})


def starts(search, *answers):
    ran = []

    def solve(name, r):
        ran.append(name)
        return r

    return ran, [(n, lambda n=n, r=r: solve(n, r)) for n, r in answers]


def test_the_first_adequate_answer_ends_the_starts():
    s = Fake(Budget(None))
    ran, c = starts(
        s, ("a", answer(2.0, success=False)), ("b", answer(1.5, True)), ("c", answer(1.0, True))
    )
    best, shortest = try_starts(s, c, 40, refined=False, last=True)
    assert ran == ["a", "b"] and best.d == 1.5 and shortest is best and s.adequate is best


def test_two_agreeing_answers_end_a_refined_mesh_and_the_last_keeps_one_start():
    s = Fake(Budget(None))
    ran, c = starts(s, ("a", answer(2.0)), ("b", answer(2.001)), ("c", answer(1.0)))
    best, _ = try_starts(s, c, 80, refined=True, last=False)
    assert ran == ["a", "b"] and best.d == 2.0
    s.adequate = answer(2.1, True, start="k")
    ran, c = starts(
        s, ("a", answer(2.0)), ("b", answer(2.0)), ("c", answer(1.9)), ("k", answer(2.05, True))
    )
    best, _ = try_starts(s, c, 160, refined=True, last=True)
    assert ran == ["a", "b", "k"] and s.skipped == [{"start": "c", "nodes": 160}]
    assert best.d == 2.05  # resolved before unresolved


def test_the_attempt_rules_rank_skip_and_pursue():
    s = Fake(Budget(None))
    ok = "Solve_Succeeded"
    attempts = [
        {"start": "a", "nodes": 80, "status": ok, "d": 2.0},
        {"start": "b", "nodes": 80, "status": ok, "d": 2.2},
        {"start": "c", "nodes": 80, "status": "Maximum_Iterations_Exceeded", "d": 9.0},
    ]
    assert hopeless(s, attempts, 80) == {"b"} and ranking(s, attempts, 80) == {"a": 2.0, "b": 2.2}
    kept = answer(2.0, True)
    assert pursued(s, answer(1.9), kept).d == 1.9 and pursued(s, answer(1.999), kept) is None


def test_search_meshes_refines_until_adequate_and_stops_on_a_failed_mesh():
    script = {40: answer(2.0), 80: answer(1.9, True), 160: answer(1.8, True)}
    seen = []

    def solve_mesh(t, level, previous, hopeless_, ranking_, last):
        seen.append((t.nodes, previous and previous.d, last))
        return script[t.nodes], None

    def run(**options):
        seen.clear()
        return search_meshes(
            Fake(Budget(None)), SimpleNamespace(nodes=40), levels=3, max_nodes=1000,
            refine=lambda t, p: SimpleNamespace(nodes=2 * t.nodes), solve_mesh=solve_mesh,
            **options,
        )  # fmt: skip

    assert run().d == 1.9 and seen == [(40, None, False), (80, 2.0, False)]
    script[40] = answer(2.0, success=False)
    assert run().d == 1.9 and seen == [(40, None, False), (80, None, False)]
    assert run(refine_failed=False).d == 2.0 and seen == [(40, None, False)]


def test_a_spent_budget_records_the_start_that_did_not_run():
    s = Fake(Budget(1e-9))
    with pytest.raises(BudgetSpent):
        s.time_left("a", 40)
    assert s.attempts == [
        {"start": "a", "nodes": 40, "status": "Time_Budget", "iterations": 0, "time_s": 0.0,
         "not_run": True}
    ]  # fmt: skip


class Strict(Fake):
    stop_unresolved = True


def test_stop_unresolved_ends_a_meshs_starts_at_an_unresolved_answer():
    s = Strict(Budget(None))
    ran, c = starts(
        s, ("a", answer(2.0, success=False)), ("b", answer(1.5)), ("c", answer(1.0, True))
    )
    best, _ = try_starts(s, c, 40, refined=False, last=False)
    assert ran == ["a", "b"] and best.d == 1.5


def test_stop_unresolved_tries_the_other_starts_on_the_last_mesh():
    # no finer mesh to move to: an unresolved answer is followed by the next start
    s = Strict(Budget(None))
    ran, c = starts(s, ("a", answer(1.5)), ("b", answer(1.2, True)), ("c", answer(1.0, True)))
    best, _ = try_starts(s, c, 80, refined=False, last=True)
    assert ran == ["a", "b"] and best.d == 1.2 and best.resolved
