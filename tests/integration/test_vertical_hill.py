"""The vertical quarter car on the paper's hill against the rigid quarter car."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from tmeasy_sym.cli.main import main
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.params.sets.rill_hirschberg_2009_vertical import car as vertical_car
from tmeasy_sym.params.sets.rill_hirschberg_2009_vertical import tire as vertical_tire
from tmeasy_sym.road.surfaces import Plane
from tmeasy_sym.sim.hill import hill_scenario, hill_summary
from tmeasy_sym.sim.simulation import simulate
from tmeasy_sym.sim.vertical_scenarios import airborne_summary, hill_bump
from tmeasy_sym.sim.vertical_simulation import simulate_vertical


@pytest.fixture(scope="module")
def rigid():
    result = simulate(hill_scenario(), tire=paper_tire(), car=paper_quarter_car())
    return result, hill_summary(result, paper_quarter_car())


@pytest.fixture(scope="module")
def vertical():
    result = simulate_vertical(
        hill_scenario(), Plane(slope_deg=15.0), tire=vertical_tire(), car=vertical_car()
    )
    return result, hill_summary(result, vertical_car())


def test_plane_reproduces_the_rigid_fig5(rigid, vertical):
    """On the plane the vertical states stay at their equilibrium, with
    Fz = m*g*cos(alpha) = FzN and rS = rD = 0.3 m (the assumed vertical set is
    built so), so the longitudinal equations are the rigid car's: the figures
    agree to the integration error (reltol 1e-8 on a 33 m, 100 s run), not
    merely to the paper's digits.
    """
    (r_rigid, s_rigid), (r_vert, s_vert) = rigid, vertical
    tolerances = {
        "stop_time_s": 1e-6,  # both on the 5 ms grid: the same grid point
        "stop_position_m": 1e-5,
        "position_m_at_10s": 1e-5,
        "position_m_at_90s": 1e-5,
        "hold_force_N_at_10s": 1e-3,
        "hold_force_N_at_90s": 1e-6,
        "creep_velocity_mm_s": 1e-6,  # 0.58 mm/s
        "oscillation_frequency_hz": 1e-4,
        "velocity_m_s_at_100s": 1e-6,
    }
    for key, tol in tolerances.items():
        assert s_vert[key] == pytest.approx(s_rigid[key], abs=tol), key
    np.testing.assert_allclose(r_vert.outputs["Fx [N]"], r_rigid.outputs["Fx [N]"], atol=0.05)
    # The paper's figures, as the rigid car's test reads them.
    assert s_vert["stop_time_s"] == pytest.approx(6.0, abs=0.05)
    assert s_vert["stop_position_m"] == pytest.approx(32.6, abs=0.1)
    assert s_vert["hold_force_N_at_90s"] == pytest.approx(s_vert["downhill_force_N"], abs=0.01)


def test_vertical_states_stay_at_equilibrium(vertical):
    result, _ = vertical
    out = result.outputs
    car = vertical_car()
    static = car.m * car.g * math.cos(math.radians(15.0))
    assert np.ptp(out["zW [m]"]) < 1e-9 and np.ptp(out["zC [m]"]) < 1e-9
    np.testing.assert_allclose(out["Fz [N]"], static, atol=1e-4)
    np.testing.assert_allclose(out["rS [m]"], 0.3, atol=1e-9)
    # effort guard: the plane needs no step limit, so about the rigid car's steps
    steps = sum(p["nsteps"] for p in result.stats["phases"])
    assert steps < 8000


def test_hill_with_a_bump():
    """Crossing a 2 cm bump while sliding: the load swings, the car still stops
    and holds; the stop moves by millimetres (less friction while unloaded)."""
    m = hill_bump()
    result = simulate_vertical(m.scenario, m.road, tire=vertical_tire(), car=vertical_car())
    summary, air = hill_summary(result, vertical_car()), airborne_summary(result)
    static = vertical_car().m * 9.81 * math.cos(math.radians(15.0))
    assert air["finite"]
    assert air["peak_Fz_N"] > 1.5 * static and air["min_Fz_N"] < 0.5 * static
    assert summary["stop_time_s"] == pytest.approx(6.0, abs=0.05)
    assert summary["stop_position_m"] == pytest.approx(32.667, abs=0.02)
    assert summary["hold_force_N_at_90s"] == pytest.approx(summary["downhill_force_N"], abs=0.01)
    t, x = result.t, result.outputs["x [m]"]
    crossing = t[np.argmax(result.outputs["Fz [N]"])]
    assert 4.505 < crossing < 6.0  # while braking
    assert x[np.searchsorted(t, crossing)] * math.cos(math.radians(15)) == pytest.approx(
        26.0, abs=0.5
    )


def test_cli_vertical_hill(capsys, vertical):
    _, s_vert = vertical
    assert main(["hill", "--vertical", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["stop_position_m"] == pytest.approx(s_vert["stop_position_m"], abs=1e-9)
    assert summary["flights"] == 0
    code = main(["hill", "--road", "slope:10", "--set", "alpha_deg=15"])
    assert code == 2
    assert "must equal its slope 10 deg" in capsys.readouterr().err


def test_bad_inputs_are_refused():
    with pytest.raises(ParameterError, match="no vertical stiffness"):
        simulate_vertical(hill_scenario(), Plane(slope_deg=15), tire=paper_tire(),
                          car=vertical_car())  # fmt: skip
    with pytest.raises(ParameterError, match=r"alpha_deg = 15\.0"):
        simulate_vertical(hill_scenario(), Plane(), tire=vertical_tire(), car=vertical_car())
    with pytest.raises(ParameterError, match="damper"):
        vertical_car().__class__(chassis_mass=1, wheel_mass=1, Theta=1, spring_stiffness=1,
                                 damper=-1.0)  # fmt: skip
