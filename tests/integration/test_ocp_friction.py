"""The braking OCP on a road of friction mu and across a mu-jump (ocp.problems.braking.road).

Expected values from the point-mass formulas of the paper's car: FxM/m = 3200/400
= 8 m/s^2 at mu0 = 1, so a = 8*mu on a flat road.
"""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

from ocp.problems.braking.problem import BrakingProblem, stop_bound
from ocp.problems.braking.road import mu_jump
from ocp.problems.braking.robust import solve_braking
from ocp.problems.braking.transcription import slip_peak_factor
from tmeasy_sym.cli.main import main
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.params.tires import load_tire

CAR = paper_quarter_car()


def test_braking_on_mu_0_3_lands_within_4_percent_of_the_point_mass_stop(capsys):
    assert main(["braking", "--v0", "20", "--set", "mu=0.3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    bound = 20.0**2 / (2 * 0.3 * 3200.0 / 400.0)  # 83.33 m
    assert out["success"] and out["lower_bound_m"] == pytest.approx(bound, rel=1e-12)
    assert bound <= out["stopping_distance_m"] <= 1.04 * bound


def test_mu_jump_reads_levels_relative_to_the_tire_mu():
    tire = replace(paper_tire(), mu=0.5)
    profile = mu_jump("10:1.0,0.3,2", tire)
    assert profile.x == (10.0,) and profile.width == 2.0
    assert profile.factors == pytest.approx((2.0, 0.6))  # MU/mu with mu = 0.5
    assert mu_jump("10:1.0,0.3", tire).width == 1.0


@pytest.mark.parametrize("spec", ["10", "10:1.0", "a:1,2", "10:1,2,3,4", "10:0,1", "10:1,nan"])
def test_bad_mu_jump_names_the_field(spec):
    with pytest.raises(ParameterError) as err:
        mu_jump(spec, paper_tire())
    assert err.value.field == "mu_jump"


def test_the_bound_over_a_jump_is_the_piecewise_point_mass_stop():
    # 1.0 -> 0.3 at 10 m: v^2 = 400 - 2*8*10 = 240 there, then 240/(2*2.4) = 50 m more;
    # the C2 step is symmetric about its centre, so the work over it is that of a
    # sharp step: 60 m
    problem = BrakingProblem(v0=20.0, friction=mu_jump("10:1.0,0.3", paper_tire()))
    bound = stop_bound(problem, paper_tire(), CAR)
    assert bound.distance_m == pytest.approx(60.0, rel=1e-5)
    assert bound.a_grip == pytest.approx(0.3 * 8.0)  # the lowest level, for the refusals


def test_the_road_is_the_solvers_and_a_problem_on_another_road_is_refused():
    from ocp.core.options import TranscriptionOptions
    from ocp.problems.braking.solve import BrakingSolver

    tire, t = paper_tire(), TranscriptionOptions(nodes=8)
    problem = BrakingProblem(v0=20.0, friction=mu_jump("10:1.0,0.3", tire))
    uniform = BrakingSolver.for_problem(BrakingProblem(v0=20.0), tire=tire, transcription=t)
    with pytest.raises(ParameterError, match="friction"):
        uniform.solve(problem, tire=tire, car=CAR)
    on_road = BrakingSolver.for_problem(problem, tire=tire, transcription=t)
    assert on_road.friction is problem.friction and on_road is not uniform
    assert uniform.friction is None


def test_optimum_across_a_mu_jump_is_above_the_bound_and_below_the_baselines():
    problem = BrakingProblem(v0=20.0, friction=mu_jump("10:1.0,0.3", paper_tire()))
    result = solve_braking(problem, tire=paper_tire(), car=CAR)
    assert result.success and result.replay_error <= 1e-3
    assert 60.0 < result.stopping_distance_m < 1.05 * 60.0
    assert result.stopping_distance_m <= min(result.baselines.values()) * (1 + 1e-4)


def test_the_slip_bound_follows_a_road_above_the_tires_own_friction():
    """The hmmwv tire (mu = mu0 = 0.8) onto a road of 1.0: the slips scale with the road's
    friction, so the bound is at the largest factor's peak (slip_peak_factor).  At the
    tire's own peak the slip was held below the peak of the 1.0 road and the stop was
    24.577 m, 2.4 % over the point-mass bound (a closed loop that did not know the road
    stopped at 24.268 m)."""
    tire = load_tire("hmmwv")
    friction = mu_jump("10:0.3,1.0", tire)
    assert slip_peak_factor(friction) == pytest.approx(1.25)
    assert slip_peak_factor(None) == 1.0
    assert slip_peak_factor(mu_jump("10:0.5,0.3", tire)) == 1.0  # below the tire's own
    result = solve_braking(BrakingProblem(v0=20.0, friction=friction), tire=tire, car=CAR)
    assert result.success and result.replay_error <= 1e-3
    assert result.lower_bound_m < result.stopping_distance_m < 1.01 * result.lower_bound_m
