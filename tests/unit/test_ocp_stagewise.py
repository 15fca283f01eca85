"""The stage-wise braking NLP (ocp.problems.braking.stagewise): the same NLP as ours, and
fatrop takes it."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from ocp.core.options import SolverOptions, TranscriptionOptions
from ocp.problems.braking.problem import BrakingProblem, parameter_vector
from ocp.problems.braking.solve import BrakingSolver
from ocp.problems.braking.stagewise import StageSolver, build_stage_nlp, fatrop_available
from ocp.problems.braking.transcription import build_nlp
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire


@pytest.mark.parametrize("rate_limited", [False, True])
def test_stage_nlp_is_ours_reordered(rate_limited):
    tire, car = paper_tire(), paper_quarter_car()
    nodes, degree, grading, penalty = 6, 3, (10.0, 3.0), 1e-2
    nlp, layout, _ = build_nlp(tire, rate_limited, nodes, degree, grading, penalty)
    stage = build_stage_nlp(tire, rate_limited, nodes, degree, grading, penalty)
    rng = np.random.default_rng(3)
    problem = BrakingProblem(v0=20.0, rate=2e4 if rate_limited else None)
    P = parameter_vector(problem, tire, car)
    w = rng.uniform(-1.0, 1.0, layout.size)
    w[0] = 1.2
    w[-(nodes - 1) :] = rng.uniform(1.0, 1.4, nodes - 1)
    y = stage.vector(w)
    assert np.array_equal(stage.original(y), w)
    f, g = ca.Function("o", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]])(w, P)
    fs, gs = ca.Function("s", [stage.nlp["x"], stage.nlp["p"]],
                         [stage.nlp["f"], stage.nlp["g"]])(y, P)  # fmt: skip
    g, gs = np.array(g).ravel(), np.array(gs).ravel()
    common = stage.row_source >= 0
    assert float(fs) == pytest.approx(float(f), rel=1e-14)
    np.testing.assert_allclose(gs[common], g[stage.row_source[common]], rtol=1e-13, atol=1e-13)
    # Every original row once; the rest are the copies' gaps (0 at a consistent y)
    # and the stop's v = sigma = 0 (the two last rows).
    assert np.array_equal(np.sort(stage.row_source[common]), np.arange(g.size))
    np.testing.assert_allclose(gs[~common][:-2], 0.0, atol=1e-15)
    # Each original variable carries its bounds once.
    assert np.array_equal(np.sort(stage.source[stage.primary]), np.arange(layout.size))


@pytest.mark.skipif(not fatrop_available(), reason="this CasADi has no fatrop nlpsol plugin")
def test_fatrop_gives_ipopts_distance():
    # N = 40 at 20 m/s on a flat road: fatrop's structure detection takes the
    # stage-wise NLP and converges to IPOPT's optimum (on 5 m/s, -10 deg and
    # at N <= 16 it does not: docs/ocp.md, fatrop).
    tire, car = paper_tire(), paper_quarter_car()
    problem = BrakingProblem(v0=20.0)
    bs = BrakingSolver(tire, transcription=TranscriptionOptions(nodes=40),
                       solver=SolverOptions(throw=False))  # fmt: skip
    ours = bs.solve(problem, tire=tire, car=car)
    fatrop = StageSolver(bs, tire)
    result = fatrop.solve(problem, tire=tire, car=car)
    assert ours.success and result["success"], result["status"]
    assert result["distance_m"] == pytest.approx(ours.stopping_distance_m, rel=1e-6)
    assert result["iterations"] <= 60
    stats = fatrop.solver.stats()
    assert stats["N"] == 40 and set(stats["nx"]) == {6}  # (T_k, z_k, U_{k-1}) per stage
