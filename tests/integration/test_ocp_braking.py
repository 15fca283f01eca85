"""Minimum-distance braking: the 5 x 3 grid of speeds and slopes at N = 60.

Measured on the paper's tire and car (N = 60, default options), IPOPT
iterations 25 to 50 per case, 504 in all; the optimum lies 0.29 % (40 m/s)
to 3.14 % (5 m/s) above the point-mass bound, which the tire's force build-up
explains: the loss d - d_min is about v0 times 8 to 10 ms at every speed.
Halving the mesh width (N = 60 to 120) changes the distance by at most
2.2e-4 relative (tests/integration/test_ocp_accuracy.py); the tolerance on
the bound is 1e-3.
"""

from __future__ import annotations

import numpy as np
import pytest

from ocp.problems.braking.baselines import locked_wheel, lower_bound_distance, slip_controller
from ocp.problems.braking.problem import BrakingProblem
from ocp.problems.braking.solve import solve_mesh
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire

SPEEDS = (5.0, 10.0, 20.0, 30.0, 40.0)
SLOPES = (-10.0, 0.0, 10.0)
CASES = [(v, a) for v in SPEEDS for a in SLOPES]
#: Guards on IPOPT's effort at N = 60 (measured: at most 50 per case, 504 in all).
MAX_ITERATIONS, MAX_TOTAL_ITERATIONS = 75, 650
#: Discretization error of the distance, relative (measured <= 2.2e-4 on halving).
DISCRETIZATION = 1e-3


@pytest.fixture(scope="module")
def paper():
    return paper_tire(), paper_quarter_car()


@pytest.fixture(scope="module")
def grid(paper):
    """Solutions, baselines and bounds of every case, computed once."""
    tire, car = paper
    out = {}
    for v0, slope in CASES:
        problem = BrakingProblem(v0=v0, slope_deg=slope)
        out[v0, slope] = {
            "result": solve_mesh(problem, tire=tire, car=car),
            "bound": lower_bound_distance(problem, tire=tire, car=car),
            "locked": locked_wheel(problem, tire=tire, car=car),
            "slip": slip_controller(problem, tire=tire, car=car),
        }
    return out


def ids(case):
    return f"v0={case[0]:g}-slope={case[1]:g}"


@pytest.mark.parametrize("case", CASES, ids=ids)
def test_solve_succeeded_with_guarded_effort(grid, case):
    result = grid[case]["result"]
    assert result.status == "Solve_Succeeded", result.message
    assert result.success
    assert result.iterations <= MAX_ITERATIONS, result.message


def test_total_effort_on_the_grid_is_guarded(grid):
    total = sum(grid[c]["result"].iterations for c in CASES)
    assert total <= MAX_TOTAL_ITERATIONS


@pytest.mark.parametrize("case", CASES, ids=ids)
def test_distance_is_not_below_the_point_mass_bound(grid, case):
    d, bound = grid[case]["result"].stopping_distance_m, grid[case]["bound"]
    assert d >= bound * (1 - DISCRETIZATION)


@pytest.mark.parametrize("v0", SPEEDS)
def test_flat_road_distance_is_close_to_the_bound(grid, v0):
    ratio = grid[v0, 0.0]["result"].stopping_distance_m / grid[v0, 0.0]["bound"]
    # The tire needs ~10 ms to build its force (relaxation): 3.14 % at 5 m/s.
    assert ratio <= (1.035 if v0 < 10 else 1.03)
    loss_time = (ratio - 1) * grid[v0, 0.0]["bound"] / v0
    assert 0.005 < loss_time < 0.012  # [s]: a dead time of 7 to 10 ms at every speed


@pytest.mark.parametrize("case", CASES, ids=ids)
def test_optimum_beats_both_baselines(grid, case):
    d = grid[case]["result"].stopping_distance_m
    assert d < grid[case]["locked"].stopping_distance_m
    assert d < grid[case]["slip"].stopping_distance_m


@pytest.mark.parametrize("case", CASES, ids=ids)
def test_slip_sits_at_the_force_peak_in_the_main_phase(grid, case, paper):
    tire, _ = paper
    result = grid[case]["result"]
    t, v = result.t, result.outputs["v [m/s]"]
    main = (t > 0.2) & (v > 0.05 * case[0])
    slip = result.outputs["sxN [-]"][main]
    assert main.sum() > 20
    # The slip bound is 0.99*sxM: the peak's side of the characteristic.  At 5 m/s the last
    # points of the window (v ~ 0.26 m/s, about 5 vN) already relax off the bound before the
    # stop: 1.48 % below sxM with the barrier start 1e-5, 1.52 % with 1e-6 (the distances
    # agree to 1e-8 m), so the tolerance is 2 %.
    np.testing.assert_allclose(slip, -tire.sxM, rtol=0.02)
    Fx = result.outputs["Fx [N]"][main]
    np.testing.assert_allclose(Fx, -tire.FxM, rtol=5e-3)  # still building at 5 m/s, 0.2 s


@pytest.mark.parametrize("case", [(20.0, 0.0), (20.0, -10.0)], ids=ids)
def test_terminal_state_is_rest_with_a_deflected_tire(grid, case, paper):
    tire, _ = paper
    tr = grid[case]["result"].outputs
    assert tr["v [m/s]"][-1] == 0.0
    assert tr["r*Omega [m/s]"][-1] == pytest.approx(0.0, abs=1e-12)
    assert np.all(tr["v [m/s]"] >= -1e-9) and np.all(tr["r*Omega [m/s]"] >= -1e-9)
    # xe(tf) is free: the tire still carries about -FxM when the car stops.
    assert tr["xe [m]"][-1] == pytest.approx(-tire.FxM / tire.cx, rel=0.01)
