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


def test_hill_with_a_bump(vertical):
    """Crossing a 2 cm bump while sliding: the load swings, the car still stops
    and holds, near the plane's stop.

    The expectations are relations, not stored figures:

    - the peak load comes while the contact point is on the bump's base
      (elsewhere the road is the plane);
    - the stop moves from the plane run's by at most the distance bought by
      losing all friction where the load is below static: the locked wheel
      slides beyond sS, so Fx = -FS*Fz/FzN (the set's forces scale with the
      load), the friction impulse lost is at most (FS/FzN)*D with D the
      integral of max(0, Fz_static - Fz), the velocity gained dv = that/m, and
      on the plane's constant deceleration a = (FS/FzN)*g*cos(alpha) - g*sin(alpha)
      the stop moves by v*dv/a (v the speed at the crossing);
    - the hold force is m*g*sin(alpha) (the car at rest on the plane after the bump).
    """
    m = hill_bump()
    car, tire = vertical_car(), vertical_tire()
    result = simulate_vertical(m.scenario, m.road, tire=tire, car=car)
    summary, air = hill_summary(result, car), airborne_summary(result)
    alpha = math.radians(15.0)
    static = car.m * car.g * math.cos(alpha)
    assert air["finite"]
    assert air["peak_Fz_N"] > 1.5 * static and air["min_Fz_N"] < 0.5 * static
    t, out = result.t, result.outputs
    peak = np.argmax(out["Fz [N]"])
    assert 4.505 < t[peak] < 6.0  # while braking (the program brakes from 4.5 s)
    # the contact point's horizontal position at the peak lies on the bump's base
    bump = m.road.feature_range()
    assert bump == pytest.approx((25.75, 26.25))  # position 26 m, length 0.5 m
    assert bump[0] <= out["Qx [m]"][peak] <= bump[1]
    # the stop, against the plane run of the same car
    _, plane = vertical
    mu_sliding = tire.FxS / tire.FzN
    assert out["sxN [-]"][peak] < -tire.sxS  # sliding beyond sS at the crossing
    before = t <= summary["stop_time_s"]  # (from 90 s the car rolls back over the bump)
    deficit = np.trapezoid(np.maximum(0.0, static - out["Fz [N]"][before]), t[before])
    dv = mu_sliding * deficit / car.m
    a = mu_sliding * car.g * math.cos(alpha) - car.g * math.sin(alpha)
    shift = out["v [m/s]"][peak] * dv / a
    assert 0.0 < shift < 0.5  # the bound is below the bump's length
    assert summary["stop_position_m"] == pytest.approx(plane["stop_position_m"], abs=shift)
    assert summary["stop_time_s"] == pytest.approx(plane["stop_time_s"], abs=dv / a)
    downhill = car.m * car.g * math.sin(alpha)
    assert summary["hold_force_N_at_90s"] == pytest.approx(downhill, abs=0.01)


def test_cli_vertical_hill(capsys, vertical):
    _, s_vert = vertical
    assert main(["hill", "--vertical", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["stop_position_m"] == pytest.approx(s_vert["stop_position_m"], abs=1e-9)
    assert summary["flights"] == 0
    code = main(["hill", "--road", "slope:10", "--set", "alpha_deg=15"])
    assert code == 2
    assert "must equal its slope 10 deg" in capsys.readouterr().err


def test_a_road_profile_lies_on_the_hill_slope(capsys):
    """--road without a plane term is laid on the hill's slope (it replaced the 15 deg
    slope by a flat road before): the same run as the spec that writes the slope out."""
    bump = "bump:0.02,1@25"
    assert main(["hill", "--road", bump, "--set", "alpha_deg=12", "--json"]) == 0
    on_hill = json.loads(capsys.readouterr().out)
    assert on_hill["road"] == f"slope:12+{bump}" and on_hill["road_slope_deg"] == 12.0
    car = vertical_car()
    downhill = car.m * car.g * math.sin(math.radians(12.0))
    assert on_hill["hold_force_N_at_90s"] == pytest.approx(downhill, rel=1e-6)
    assert main(["hill", "--road", f"slope:12+{bump}", "--json"]) == 0
    written = json.loads(capsys.readouterr().out)
    assert written["road"] == f"slope:12+{bump}" and written["road_slope_deg"] == 12.0
    for key in ("stop_time_s", "stop_position_m", "creep_velocity_mm_s", "peak_Fz_N"):
        assert on_hill[key] == pytest.approx(written[key], rel=1e-12, abs=1e-12), key


def test_bad_inputs_are_refused():
    with pytest.raises(ParameterError, match="no vertical stiffness"):
        simulate_vertical(hill_scenario(), Plane(slope_deg=15), tire=paper_tire(),
                          car=vertical_car())  # fmt: skip
    with pytest.raises(ParameterError, match=r"alpha_deg = 15\.0"):
        simulate_vertical(hill_scenario(), Plane(), tire=vertical_tire(), car=vertical_car())
    with pytest.raises(ParameterError, match="damper"):
        vertical_car().__class__(chassis_mass=1, wheel_mass=1, Theta=1, spring_stiffness=1,
                                 damper=-1.0)  # fmt: skip
