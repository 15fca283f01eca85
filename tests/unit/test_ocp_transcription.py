"""The braking NLP: sparsity linear in N, BrakingSolver's public API, multipliers."""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest

from ocp.core.options import SolverOptions, TranscriptionOptions
from ocp.problems.braking.baselines import locked_wheel
from ocp.problems.braking.problem import BrakingProblem, parameter_vector
from ocp.problems.braking.result import NlpSolution
from ocp.problems.braking.solve import BrakingSolver, braking_solver
from ocp.problems.braking.transcription import bound_terms, build_nlp
from studies.braking import WARM  # the IPOPT settings of warm re-solves from an optimum
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire

#: Distance at v0 = 20 m/s on a flat road of the transcription with one dense
#: tf column (before the per-interval time copies), N = 60 ... 400 [m].
REFERENCE_DISTANCE_M = 25.1588


@pytest.fixture(scope="module")
def paper():
    return paper_tire(), paper_quarter_car()


def _column_counts(sparsity: ca.Sparsity) -> np.ndarray:
    return np.diff(np.array(sparsity.colind()))


@pytest.mark.parametrize("rate_limited", [False, True])
def test_no_dense_column_in_the_jacobian_or_the_hessian(paper, rate_limited):
    tire, _ = paper
    degree, counts = 3, {}
    for nodes in (10, 40):
        nlp, layout, _ = build_nlp(tire, rate_limited, nodes, degree, (10.0, 3.0), 1e-4)
        x, g = nlp["x"], nlp["g"]
        lam = ca.MX.sym("lam", g.size1())
        jac = ca.jacobian(g, x).sparsity()
        hess = ca.hessian(nlp["f"] + ca.dot(lam, g), x)[0].sparsity()
        counts[nodes] = (_column_counts(jac).max(), _column_counts(hess).max())
        # A state at a collocation point enters the d residuals of its interval (and
        # of the next when it ends one), the forward-wheel inequality and nothing else.
        assert counts[nodes][0] <= 2 * layout.states * degree + 2
        assert jac.nnz() <= 20 * layout.states * degree * nodes
    assert counts[10] == counts[40]  # independent of N: no column grows with the mesh


def test_time_copies_are_chained_equalities(paper):
    tire, _ = paper
    nlp, layout, n_eq = build_nlp(tire, False, 8, 3, (0.0, 0.0), 0.0)
    residuals = 8 * 3 * layout.states
    g = ca.Function("g", [nlp["x"], nlp["p"]], [nlp["g"]])
    w = np.zeros(layout.size)
    T = np.arange(1.0, 9.0)  # T_k = k + 1
    w[0], w[layout.size - 7 :] = T[0], T[1:]
    values = np.array(g(w, np.zeros(nlp["p"].size1()))).ravel()
    np.testing.assert_allclose(values[residuals : residuals + 7], np.diff(T))
    assert n_eq == residuals + 7 + 2


@pytest.fixture(scope="module")
def solved(paper):
    tire, car = paper
    bs = BrakingSolver(tire, transcription=TranscriptionOptions(nodes=30))
    problem = BrakingProblem(v0=20.0)
    return bs, problem, bs.solve(problem, tire=tire, car=car)


def test_braking_solver_result_carries_the_nlp_solution(solved):
    bs, _, result = solved
    nlp = result.nlp
    assert result.success and isinstance(nlp, NlpSolution)
    n, m = bs.layout.size, bs.n_g
    for name, size in (("x", n), ("lam_x", n), ("lbx", n), ("ubx", n)):
        assert getattr(nlp, name).shape == (size,), name
    for name in ("g", "lam_g", "lbg", "ubg"):
        assert getattr(nlp, name).shape == (m,), name
    assert nlp.lam_p.shape == nlp.p.shape
    assert np.all(nlp.lbx <= nlp.x + 1e-9) and np.all(nlp.x <= nlp.ubx + 1e-9)
    # f = x(tf)/x_ref + w*sum(du^2) (w = 1e-4, the default) and D = x(tf).
    _, _, Z, U = (np.array(a) for a in bs.layout.split(ca.DM(nlp.x)))
    penalty = 1e-4 * np.sum(np.diff(U.ravel()) ** 2)
    assert nlp.f == pytest.approx(Z[0, -1] + penalty, rel=1e-12)
    assert result.stopping_distance_m == pytest.approx(Z[0, -1] * result.scales["x"], rel=1e-12)
    # Stationarity: x(tf)/x_ref decreases where the end state's x would grow: at least
    # the terminal bounds v = sigma = 0 carry multipliers.
    assert np.count_nonzero(nlp.lam_x) > 0 and np.count_nonzero(nlp.lam_g) > 0


def test_braking_solver_refuses_mismatched_input(paper, solved):
    tire, car = paper
    bs, problem, result = solved
    with pytest.raises(ParameterError, match="rate"):
        bs.solve(dataclasses.replace(problem, rate=20000.0), tire=tire, car=car)
    with pytest.raises(ParameterError, match="initial"):
        bs.solve(problem, tire=tire, car=car, initial=result.nlp.x[:-1])
    bad = result.nlp.x.copy()
    bad[3] = np.nan
    with pytest.raises(ParameterError, match="initial"):
        bs.solve(problem, tire=tire, car=car, initial=bad)
    assert BrakingSolver.for_problem(problem, tire=tire) is BrakingSolver.for_problem(
        problem, tire=tire
    )


def test_bounds_function_matches_the_numeric_bounds(paper, solved):
    tire, car = paper
    bs, problem, result = solved
    free = result.nlp.slip_free
    P = parameter_vector(problem, tire, car)
    numeric = bs.bounds(bs.numeric_scales(P), problem, free)
    symbolic = bs.bounds_function(problem, free)(P=P)
    for key in ("lbx", "ubx", "lbg"):
        expected = np.where(np.isfinite(numeric[key]), numeric[key], 0.0)
        np.testing.assert_allclose(np.array(symbolic[key]).ravel(), expected, rtol=1e-14)
    # The lower bound of sigma away from the slip bound is -2 v0/vN in sigma's scale
    # sxM/hx (hx = 1 without lateral data): -2*20/0.05/0.1 = -8000.
    sigma_lo = numeric["lbx"][bs.layout.state_index(2, np.flatnonzero(free)[0])]
    assert sigma_lo == pytest.approx(-2 * 20.0 / 0.05 / 0.1)
    assert bound_terms(bs.numeric_scales(P))["sigma_lock"] == pytest.approx(8000.0)


def test_distance_converges_with_the_mesh(paper):
    tire, car = paper
    problem = BrakingProblem(v0=20.0)
    for nodes in (50, 100, 200):
        bs = braking_solver(tire, False, TranscriptionOptions(nodes=nodes), SolverOptions())
        result = bs.solve(problem, tire=tire, car=car)
        assert result.success, result.message
        assert result.stopping_distance_m == pytest.approx(REFERENCE_DISTANCE_M, rel=2e-4)
        assert result.iterations <= 50  # measured 31, 35, 47


def test_lam_p_is_the_derivative_of_the_optimum(paper, solved):
    """df*/dv0 = -lam_p[v0] - lam . d(bound)/dv0 against central differences of re-solves."""
    tire, car = paper
    _, problem, _ = solved
    t = TranscriptionOptions(nodes=30)
    tight = SolverOptions(tol=1e-11)
    first = braking_solver(tire, False, t, tight).solve(problem, tire=tire, car=car)
    warm = braking_solver(tire, False, t, SolverOptions(tol=1e-11, ipopt=WARM))
    nlp = first.nlp
    P = ca.SX.sym("P", nlp.p.size)
    out = warm.bounds_function(problem, nlp.slip_free)(P=P)
    bound_rate = ca.Function("rate", [P], [ca.jacobian(out["lbx"], P)[:, 0]])
    active_lo = nlp.lam_x < 0
    bound_part = -nlp.lam_x[active_lo] @ np.array(bound_rate(nlp.p)).ravel()[active_lo]
    predicted = -nlp.lam_p[0] + bound_part
    h, values = 1e-3 * problem.v0, []
    for sign in (1.0, -1.0):
        P1 = nlp.p.copy()
        P1[0] += sign * h
        result = warm.solve(problem, tire=tire, car=car, initial=nlp, parameters=P1)
        assert result.success, result.message
        values.append(result.nlp.f)
    assert predicted == pytest.approx((values[0] - values[1]) / (2 * h), rel=2e-3)


@pytest.mark.parametrize("slope", [-10.0, -20.0])
def test_low_speed_optimum_beats_the_locked_wheel(paper, slope):
    tire, car = paper
    problem = BrakingProblem(v0=1.0, slope_deg=slope)
    result = BrakingSolver.for_problem(problem, tire=tire).solve(problem, tire=tire, car=car)
    assert result.success, result.message
    assert result.nlp.slip_free.all()  # 0.1 m of stop < 0.18 m relaxation length
    assert (
        result.stopping_distance_m <= locked_wheel(problem, tire=tire, car=car).stopping_distance_m
    )
