"""ocp.problems.braking.robust's starts.

- A mesh at least twice as fine as the maneuver's starts from the optimum of
  the maneuver's own mesh (N = default_nodes), before the guess; the guess
  follows where that start fails, and a caller's ``initial`` goes first.
- A mesh that kept an adequate answer goes on to a finer mesh where another
  start converged to an answer shorter by more than PURSUE_MARGIN that the
  mesh could not resolve (:func:`ocp.problems.braking.robust._pursued`).
- A refined mesh tries its fallback starts in the order of their distances
  on the mesh before (:func:`ocp.problems.braking.robust._ranking`), and ends its starts where
  two converged answers agree (:func:`ocp.problems.braking.robust._agrees`).
"""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import pytest

import ocp.problems.braking.robust as robust
from ocp.core.options import SolverOptions, TranscriptionOptions
from ocp.problems.braking.problem import BrakingProblem
from ocp.problems.braking.replay import default_nodes
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire


@pytest.fixture(scope="module")
def case():
    tire, car = paper_tire(), paper_quarter_car()
    problem = BrakingProblem(v0=10.0, slope_deg=0.0)
    return problem, tire, car, default_nodes(problem, tire, car)


def _solve(case, nodes, **options):
    problem, tire, car, _ = case
    t = TranscriptionOptions(nodes=nodes)
    return robust.solve_braking(problem, tire=tire, car=car, transcription=t, **options)


def _starts(result):
    return [(a["start"], a["nodes"]) for a in result.stats["attempts"]]


def test_a_fine_mesh_starts_from_the_coarse_optimum(case, monkeypatch):
    coarse = case[3]
    result = _solve(case, 2 * coarse, refine=False)
    assert result.success and result.nodes == 2 * coarse
    assert result.stats["start"] == "coarse mesh"
    starts = _starts(result)
    assert starts[0][1] == coarse and starts[-1] == ("coarse mesh", 2 * coarse)
    # the same optimum as the solve from the guess on the fine mesh
    monkeypatch.setattr(robust, "_from_coarse", lambda *args: None)
    reference = _solve(case, 2 * coarse, refine=False)
    assert reference.stats["start"] == "slip_controller"
    assert result.stopping_distance_m == pytest.approx(reference.stopping_distance_m, rel=1e-6)


def test_the_guess_follows_where_the_coarse_start_fails(case, monkeypatch):
    coarse = case[3]
    monkeypatch.setattr(robust, "_from_coarse", lambda *args: None)
    result = _solve(case, 2 * coarse, refine=False)
    assert result.success and result.stats["start"] == "slip_controller"
    assert _starts(result)[0] == ("slip_controller", 2 * coarse)


def test_a_callers_initial_goes_before_the_coarse_start(case):
    coarse = case[3]
    first = _solve(case, 2 * coarse, refine=False)
    again = _solve(case, 2 * coarse, refine=False, initial=first.stats["w"])
    assert again.success and _starts(again)[0] == ("initial", 2 * coarse)
    assert again.stopping_distance_m == pytest.approx(first.stopping_distance_m, rel=1e-8)


def test_the_maneuvers_own_mesh_has_no_coarse_start(case):
    result = _solve(case, case[3], refine=False)
    assert result.success
    assert all(a["start"] != "coarse mesh" for a in result.stats["attempts"])


def _answer(distance, adequate):
    return SimpleNamespace(
        stopping_distance_m=distance, stats={"mesh_check": adequate and "replay"}
    )


def test_only_a_shorter_unresolved_answer_is_pursued():
    kept = _answer(2.903, True)
    shorter = _answer(2.777, False)
    assert robust._pursued(shorter, kept) is shorter
    assert robust._pursued(None, kept) is None
    assert robust._pursued(kept, kept) is None
    assert robust._pursued(_answer(2.777, True), kept) is None  # adequate: it would be kept
    margin = kept.stopping_distance_m * (1 - 0.5 * robust.PURSUE_MARGIN)
    assert robust._pursued(_answer(margin, False), kept) is None  # within the margin


def test_the_search_refines_from_a_shorter_unresolved_answer(monkeypatch, case):
    """Scripted meshes: N = 40 keeps an adequate 2.9 m beside an unresolved 2.77 m;
    the next mesh starts from the 2.77 m answer and resolves it."""
    problem, tire, car, _ = case
    calls = []

    def result(distance, nodes, adequate):
        return SimpleNamespace(
            success=True, stopping_distance_m=distance, nodes=nodes, stopping_time_s=1.0,
            stats={"mesh_check": "replay" if adequate else "", "start": "s"},
        )  # fmt: skip

    adequate_40, shorter_40 = result(2.9, 40, True), result(2.77, 40, False)
    script = {40: (adequate_40, shorter_40), 80: (result(2.775, 80, True),) * 2}

    def solve_mesh(
        case_,
        t,
        initial,
        previous,
        coarse_start=False,
        hopeless=frozenset(),
        ranking=None,
        last=True,
    ):
        calls.append((t.nodes, previous))
        return script[t.nodes]

    monkeypatch.setattr(robust, "_solve_mesh", solve_mesh)
    monkeypatch.setattr(robust, "_final", lambda case_, best, t: best)
    monkeypatch.setattr(robust._Case, "good", lambda self, r: True)
    out = robust.solve_braking(
        problem, tire=tire, car=car, transcription=TranscriptionOptions(nodes=40)
    )
    assert calls == [(40, None), (80, shorter_40)]
    assert out.stopping_distance_m == 2.775 and out.nodes == 80


def test_a_refined_mesh_tries_first_the_starts_that_converged_shortest_before(case):
    """The fallbacks follow the mesh before's distances, the linear guess's among them; the
    untried keep the baselines' order, the linear guess last."""
    problem, tire, car, _ = case
    c = robust._Case(problem, tire, car, SolverOptions(), robust.Budget(None))
    plain = [name for name, _, _ in c.starts(None)]
    assert plain[-2:] == ["locked wheel, slip bound lifted", "linear"]
    attempts = [
        {"start": "locked wheel", "nodes": 80, "status": "Solve_Succeeded", "distance_m": 2.79},
        {"start": "slip_controller", "nodes": 80, "status": "Solve_Succeeded", "distance_m": 2.78},
        {"start": "linear", "nodes": 40, "status": "Solve_Succeeded", "distance_m": 2.0},
        {"start": "linear", "nodes": 80, "status": "Maximum_Iterations_Exceeded"},
    ]
    ranking = robust._ranking(attempts, 80)
    assert ranking == {"locked wheel": 2.79, "slip controller": 2.78}
    ordered = [name for name, _, _ in c.starts(None, None, ranking)]
    assert ordered[:2] == ["slip controller", "locked wheel"] and ordered[-1] == "linear"
    assert sorted(ordered) == sorted(plain)
    # the linear guess converged shortest on the mesh before: it goes first
    attempts[-1] = {**attempts[-1], "status": "Solve_Succeeded", "distance_m": 2.77}
    ordered = [name for name, _, _ in c.starts(None, None, robust._ranking(attempts, 80))]
    assert ordered[:3] == ["linear", "slip controller", "locked wheel"]


def test_two_agreeing_starts_end_a_refined_meshs_search():
    d = 2.0465
    assert robust._agrees(_answer(d, False), [_answer(d * (1 + 0.9 * robust.AGREE), False)])
    assert not robust._agrees(_answer(d, False), [_answer(d * (1 + 1.1 * robust.AGREE), False)])
    assert not robust._agrees(_answer(d, False), [])


def test_a_better_optimum_the_default_mesh_cannot_resolve_is_found():
    """5 m/s on -20 deg: at N = 40 the lifted locked wheel's adequate 2.9030 m ended
    the search, though the slip controller's start had converged to 2.7768 m."""
    tire, car = paper_tire(), paper_quarter_car()
    problem = BrakingProblem(v0=5.0, slope_deg=-20.0)
    result = robust.solve_braking(problem, tire=tire, car=car)
    assert result.success and result.stats["mesh_check"] == "replay"
    assert result.stopping_distance_m < 2.78
    assert result.replay_error <= 1e-3


def _failed_by(error):
    return SimpleNamespace(replay_error=error, stopping_time_s=1.0, stats={})


def test_a_replay_far_off_refines_by_4_or_8_within_the_finest_mesh():
    """N doubled unless even fifth order (the collocation's) would not pass on 2N."""
    assert robust.mesh_factor(80, _failed_by(4.8e-2), 320) == 4  # 5 m/s, -10 deg
    assert robust.mesh_factor(40, _failed_by(1.0e-2), 320) == 2  # 10 < 2**5
    assert robust.mesh_factor(40, _failed_by(2.0), 320) == 8
    assert robust.mesh_factor(40, _failed_by(2.0), 160) == 4  # the finest mesh bounds it
    for passed in (_failed_by(1e-4), _failed_by(float("inf")), None):
        assert robust.mesh_factor(40, passed, 320) == 2


def test_a_pursuit_or_a_finer_onset_grading_doubles_the_mesh():
    t = TranscriptionOptions(nodes=80, grading=robust.MAX_ONSET_GRADING)
    far = SimpleNamespace(replay_error=4.8e-2, stopping_time_s=1.0, stats={"defect_time_s": 0.5})
    assert robust.refined(t, far, 320).nodes == 320
    assert robust.refined(t, far, 320, settled=True).nodes == 160  # a pursuit
    onset = SimpleNamespace(replay_error=4.8e-2, stopping_time_s=1.0, stats={"defect_time_s": 0.0})
    coarse = replace(t, nodes=40, grading=10.0)
    finer = robust.refined(coarse, onset, 320)
    assert (finer.nodes, finer.grading) == (80, robust.MAX_ONSET_GRADING)


def test_a_mesh_refined_by_more_than_2_starts_from_its_chains_own_start(case):
    problem, tire, car, _ = case
    c = robust._Case(problem, tire, car, SolverOptions(), robust.Budget(None))
    run = c.runs["slip controller"]
    previous = SimpleNamespace(
        stopping_distance_m=run.stopping_distance_m, stopping_time_s=run.stopping_time_s,
        t=run.t, outputs=run.outputs,
        stats={"start": "previous mesh", "origin": "slip_controller"},
    )  # fmt: skip
    assert robust.origin(previous) == "slip_controller"
    assert next(n for n, _, _ in c.starts(previous)) == "previous mesh"
    fresh = [n for n, _, _ in c.starts(previous, fresh_first=True)]
    assert fresh[:2] == ["slip controller", "previous mesh"]
