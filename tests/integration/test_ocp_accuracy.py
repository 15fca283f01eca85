"""Braking OCP: mesh convergence, initial guesses, regularization, derivatives, rate limit."""

from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from ocp.core.options import SolverOptions, TranscriptionOptions
from ocp.problems.braking.baselines import lower_bound_distance
from ocp.problems.braking.diagnostics import check_derivatives, parse_derivative_checker
from ocp.problems.braking.problem import BrakingProblem
from ocp.problems.braking.robust import solve_braking as robust_solve
from ocp.problems.braking.solve import _SOLVERS, solve_mesh
from tmeasy_sym.errors import SolverError
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.params.tires import load_tire


@pytest.fixture(scope="module")
def paper():
    return paper_tire(), paper_quarter_car()


def solve(problem, paper, **transcription):
    tire, car = paper
    return solve_mesh(
        problem, tire=tire, car=car, transcription=TranscriptionOptions(**transcription)
    )


@pytest.mark.parametrize("case", [(5.0, 0.0), (20.0, 0.0), (40.0, -10.0)])
def test_halving_the_mesh_width_changes_the_distance_by_less_than_0_1_percent(paper, case):
    problem = BrakingProblem(v0=case[0], slope_deg=case[1])
    coarse, fine = solve(problem, paper, nodes=60), solve(problem, paper, nodes=120)
    assert fine.success and coarse.success
    change = abs(fine.stopping_distance_m / coarse.stopping_distance_m - 1)
    assert change < 1e-3  # measured: 2.2e-4 (5 m/s), 1.9e-5 (20 m/s), 1.8e-5 (40 m/s)


def test_three_initial_guesses_find_the_same_optimum(paper):
    problem = BrakingProblem(v0=20.0, slope_deg=0.0)
    ref = solve(problem, paper)
    linear = solve(problem, paper, guess="linear")
    # A solution of another case: the NLP's variables are scaled, so it fits.
    other = solve(BrakingProblem(v0=40.0, slope_deg=10.0), paper)
    tire, car = paper
    warm = solve_mesh(problem, tire=tire, car=car, initial=other.stats["w"])
    for result, limit in ((ref, 40), (linear, 60), (warm, 60)):  # measured 31, 39, 35
        assert result.status == "Solve_Succeeded"
        assert result.iterations <= limit
        # The end game is flat (the tire carries the force whatever the wheel
        # does below ~0.2 m/s): the optima agree to 1e-6 (0.03 mm), not to tol.
        assert result.stopping_distance_m == pytest.approx(ref.stopping_distance_m, rel=1e-5)


def test_regularization_widths_change_the_optimum_negligibly(paper):
    tire, car = paper
    problem = BrakingProblem(v0=20.0, slope_deg=-10.0)
    base = solve_mesh(problem, tire=tire, car=car).stopping_distance_m
    for change in ({"eps_v": 10 * tire.eps_v}, {"eps_s": 10 * tire.eps_s}):
        other = solve_mesh(problem, tire=replace(tire, **change), car=car)
        assert other.success
        # measured: 1e-15 (eps_v) and 1e-8 (eps_s): the smoothed regions are
        # |r*Omega| < eps_v (the last 0.1 ms) and |sxN| < eps_s (the start).
        assert abs(other.stopping_distance_m / base - 1) < 1e-6


def test_ipopt_derivative_checker_finds_no_error(paper):
    tire, car = paper
    check = check_derivatives(BrakingProblem(v0=20.0, slope_deg=5.0), tire=tire, car=car)
    assert check.ran
    assert check.errors == 0, check.log


def test_derivative_checker_parser_sees_a_wrong_derivative(tmp_path):
    class WrongSine(ca.Callback):
        """sin(x) with the derivative 2*cos(x): a deliberate error."""

        def __init__(self):
            ca.Callback.__init__(self)
            self.construct("wrong_sine", {})

        def eval(self, arg):
            return [ca.sin(arg[0])]

        def has_jacobian(self):
            return True

        def get_jacobian(self, name, inames, onames, opts):
            x, out = ca.MX.sym("x"), ca.MX.sym("out")
            return ca.Function(name, [x, out], [2 * ca.cos(x)], inames, onames, opts)

    wrong = WrongSine()
    x = ca.MX.sym("x", 2)
    log = tmp_path / "ipopt.log"
    ipopt = {
        "derivative_test": "first-order",
        "output_file": str(log),
        "file_print_level": 5,
        "max_iter": 0,
        "hessian_approximation": "limited-memory",
        "print_level": 0,
        "sb": "yes",
    }
    nlp = ca.nlpsol(
        "s", "ipopt", {"x": x, "f": wrong(x[0]) + x[1] ** 2}, {"print_time": False, "ipopt": ipopt}
    )
    nlp(x0=[0.3, 0.1])
    check = parse_derivative_checker(log.read_text())
    assert check.ran and check.errors >= 1


def test_tire_and_car_values_are_nlp_parameters(paper):
    tire, car = paper
    problem = BrakingProblem(v0=20.0, slope_deg=0.0)
    base = solve_mesh(problem, tire=tire, car=car)
    built = len(_SOLVERS)
    grippy = solve_mesh(
        problem, tire=replace(tire, FxM=3600.0, cx=150_000.0), car=replace(car, m=380.0)
    )
    assert len(_SOLVERS) == built  # re-solved, not rebuilt
    assert grippy.success
    # The point-mass bound scales with m/FxM: 25 m * (380/3600)/(400/3200).
    assert grippy.stopping_distance_m < base.stopping_distance_m
    bound = lower_bound_distance(
        problem, tire=replace(tire, FxM=3600.0), car=replace(car, m=380.0)
    )
    assert bound == pytest.approx(25.0 * (380 / 3600) / (400 / 3200), rel=1e-12)
    assert 1.0 < grippy.stopping_distance_m / bound < 1.03


def test_brake_rate_limit_is_respected_and_costs_distance(paper):
    tire, car = paper
    free = solve_mesh(BrakingProblem(v0=20.0), tire=tire, car=car).stopping_distance_m
    distances = []
    for rate in (1e5, 1e6, 1e7):
        limited = solve_mesh(BrakingProblem(v0=20.0, rate=rate), tire=tire, car=car)
        assert limited.status == "Solve_Succeeded" and limited.iterations <= 60  # measured <= 38
        TB, t = limited.outputs["TB [N m]"], limited.t
        assert TB[0] == 0.0
        assert np.max(np.abs(np.diff(TB) / np.diff(t))) <= rate * (1 + 1e-6)
        distances.append(limited.stopping_distance_m)
    assert distances[0] > distances[1] >= distances[2] - 1e-6 > free
    # dTB/dt is constant per interval, so TB ramps over the first interval
    # (2 ms at N = 60) however fast the brake may be: 0.17 % at 20 m/s.
    assert distances[2] == pytest.approx(free, rel=3e-3)


def test_failure_raises_or_returns_an_unsuccessful_result(paper):
    tire, car = paper
    problem = BrakingProblem(v0=20.0)
    with pytest.raises(SolverError, match="Maximum_Iterations_Exceeded"):
        solve_mesh(problem, tire=tire, car=car, solver=SolverOptions(max_iter=3))
    result = solve_mesh(problem, tire=tire, car=car, solver=SolverOptions(max_iter=3, throw=False))
    assert not result.success
    assert result.status == "Maximum_Iterations_Exceeded"
    assert "v0 = 20" in result.message


def test_a_coarse_mesh_whose_replay_differs_is_no_success(paper):
    # N = 5 without refinement: the replayed distance differs by ~2 % (measured 2.4e-2)
    tire, car = paper
    problem = BrakingProblem(v0=20.0)
    coarse = TranscriptionOptions(nodes=5)
    result = robust_solve(
        problem,
        tire=tire,
        car=car,
        transcription=coarse,
        solver=SolverOptions(throw=False),
        refine=False,
    )
    assert not result.success and result.status == "Mesh_Inadequate"
    assert result.replay_error > 1e-3
    assert f"{result.replay_distance_m:.6g} m" in result.message
    assert "largest defect" in result.message
    with pytest.raises(SolverError, match="Mesh_Inadequate"):
        robust_solve(problem, tire=tire, car=car, transcription=coarse, refine=False)


def test_low_speed_optimum_replays_through_the_ocp_model():
    # 1 m/s on the HMMWV set: the optimum locks and releases the wheel; its control
    # replayed through the OCP's model stops within 1e-3 of the discrete distance
    car = paper_quarter_car()
    problem = BrakingProblem(v0=1.0, TBmax=1000.0)
    result = robust_solve(problem, tire=load_tire("hmmwv"), car=car)
    assert result.success and result.replay_error <= 1e-3
    assert result.stats["mesh_check"] == "replay"
    assert result.stopping_distance_m <= min(result.baselines.values())
