"""ocp.robust's starts: a mesh much finer than the maneuver's falls back on
the optimum of the maneuver's own mesh (N = default_nodes) when its first
start fails, before the baselines.

The first start is made to fail here (the slip controller's start at
N = 800 and 5 m/s ended at the iteration limit; too slow for the suite).
"""

from __future__ import annotations

import pytest

import ocp.robust as robust
from ocp.options import TranscriptionOptions
from ocp.problem import BrakingProblem
from ocp.replay import default_nodes
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire


@pytest.fixture(scope="module")
def case():
    tire, car = paper_tire(), paper_quarter_car()
    problem = BrakingProblem(v0=10.0, slope_deg=0.0)
    return problem, tire, car, default_nodes(problem, tire, car)


def _solve(case, nodes, monkeypatch=None):
    problem, tire, car, _ = case
    if monkeypatch is not None:
        monkeypatch.setattr(robust, "_first", lambda *args: None)
    t = TranscriptionOptions(nodes=nodes)
    return robust.solve_braking(problem, tire=tire, car=car, transcription=t, refine=False)


def test_a_fine_mesh_starts_from_the_coarse_optimum_when_the_first_start_fails(case, monkeypatch):
    coarse = case[3]
    reference = _solve(case, 2 * coarse)
    result = _solve(case, 2 * coarse, monkeypatch)
    assert result.success and result.nodes == 2 * coarse
    assert result.stats["start"] == "coarse mesh"
    starts = [(a["start"], a["nodes"]) for a in result.stats["attempts"]]
    assert starts[-1] == ("coarse mesh", 2 * coarse)
    assert any(n == coarse for _, n in starts[:-1])  # the coarse mesh was solved first
    assert result.stopping_distance_m == pytest.approx(reference.stopping_distance_m, rel=1e-6)


def test_the_maneuvers_own_mesh_has_no_coarse_start(case, monkeypatch):
    result = _solve(case, case[3], monkeypatch)
    assert result.success
    assert all(a["start"] != "coarse mesh" for a in result.stats["attempts"])
