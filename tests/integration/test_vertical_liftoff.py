"""A wheel that leaves the road and lands again; rolling over a 5 cm step."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tmeasy_sym.cli.main import main
from tmeasy_sym.params.sets.rill_hirschberg_2009_vertical import car as vertical_car
from tmeasy_sym.params.sets.rill_hirschberg_2009_vertical import tire as vertical_tire
from tmeasy_sym.sim.scenario import IntegratorOptions
from tmeasy_sym.sim.vertical_scenarios import airborne_summary, jump, step
from tmeasy_sym.sim.vertical_simulation import simulate_vertical

CAR = vertical_car()
STATIC = CAR.m * CAR.g


def _run(m, **kw):
    return simulate_vertical(m.scenario, m.road, tire=vertical_tire(), car=CAR,
                             rolling_start=m.rolling_start, **kw)  # fmt: skip


@pytest.fixture(scope="module")
def flight():
    result = _run(jump())
    return result, airborne_summary(result)


def test_wheel_leaves_the_road_and_lands(flight):
    result, air = flight
    assert air["finite"]
    assert air["flights"] == 1
    assert air["airborne_s"] > 0.0  # its length: test_free_flight_lands_where_the_ballistics_say
    assert air["liftoff_s"] > 0.2  # the bump's crest passes at 0.2 s
    # Landing: the load overshoots the static load, below the impact on the bump.
    assert 1.2 * STATIC < air["peak_Fz_landing_N"] < air["peak_Fz_N"]
    # Settled at the end: the static load again.
    assert result.outputs["Fz [N]"][-1] == pytest.approx(STATIC, rel=0.05)


def test_free_flight_lands_where_the_ballistics_say(flight):
    """The flight replayed from the first output without contact (dz = 0) by
    the two-mass free flight written here (vertical_car docstring, alpha = 0,
    no tire force): mC*zC'' = cS*(zW - zC) + dS*(vzW - vzC),
    mW*zW'' = -cS*(zW - zC) - dS*(vzW - vzC) - (mC + mW)*g, until the wheel
    centre is r0 above the flat road behind the bump (which ends at
    x = 3.25 m); v is constant in the air (no tire force).  Its landing
    falls within the output step (0.5 ms) before the first output in contact.
    The wheel counts as airborne (Fz = 0) from a little before the lift-off
    (unloading, the damper would pull), never after the landing."""
    from scipy.integrate import solve_ivp

    result, air = flight
    t, out = result.t, result.outputs
    off = np.flatnonzero(out["dz [m]"] == 0.0)
    i, j = off[0], off[-1] + 1  # first sample in the air, first one in contact again
    mC, mW, cS, dS, g = CAR.chassis_mass, CAR.wheel_mass, CAR.spring_stiffness, CAR.damper, CAR.g
    r0 = vertical_tire().r0

    def flight_ode(_, y):
        zC, vzC, zW, vzW = y
        Fs = cS * (zW - zC) + dS * (vzW - vzC)
        return [vzC, Fs / mC, vzW, (-Fs - (mC + mW) * g) / mW]

    def touchdown(_, y):
        return y[2] - r0

    touchdown.terminal, touchdown.direction = True, -1
    y0 = [out[k][i] for k in ("zC [m]", "vzC [m/s]", "zW [m]", "vzW [m/s]")]
    sol = solve_ivp(flight_ode, (t[i], t[i] + 0.2), y0, events=touchdown, rtol=1e-10, atol=1e-12)
    landing = float(sol.t_events[0][0])
    assert out["x [m]"][i] + out["v [m/s]"][i] * (landing - t[i]) > 3.25 + 0.1  # on the flat
    assert t[j - 1] - 1e-9 <= landing <= t[j] + 1e-9
    assert air["landing_s"] == pytest.approx(t[j], abs=1e-9)
    unloaded_before = (t >= air["liftoff_s"]) & (t < t[i])
    assert air["liftoff_s"] <= t[i] and np.all(out["d(dz)/dt [m/s]"][unloaded_before] < 0)
    assert air["airborne_s"] == pytest.approx(air["landing_s"] - air["liftoff_s"], abs=1e-9)


def test_in_the_air_the_wheel_flies_free(flight):
    """No deflection, Fz = 0 exactly, no tire force, free spin, mW*dvzW/dt = -Fs - mW*g.

    Fz drops to 0 a little before the tire leaves the road: unloading fast,
    the tire damper would pull, and the no-tension rule cuts that off.
    """
    result, _ = flight
    out, t = result.outputs, result.t
    unloaded, off = out["Fz [N]"] == 0.0, out["dz [m]"] == 0.0
    assert np.all(unloaded[off]) and unloaded.sum() > off.sum()
    inner = np.nonzero(off)[0][2:-2]
    assert inner.size > 40
    assert np.max(np.abs(out["Fx [N]"][inner])) < 1e-6
    omega = out["Omega [rad/s]"][inner]
    assert np.ptp(omega) < 1e-6 * np.max(omega)
    accel = np.gradient(out["vzW [m/s]"], t)[inner]
    free = -out["Fs [N]"][inner] / CAR.wheel_mass - CAR.g
    np.testing.assert_allclose(accel, free, rtol=0, atol=0.05)


def test_flight_converges_with_the_step_limit(flight):
    _, air = flight
    fine = airborne_summary(_run(jump(), max_step=2.5e-4, options=IntegratorOptions(reltol=1e-9)))
    assert fine["airborne_s"] == pytest.approx(air["airborne_s"], abs=1e-3)
    assert fine["peak_Fz_landing_N"] == pytest.approx(air["peak_Fz_landing_N"], rel=0.01)
    assert fine["peak_Fz_N"] == pytest.approx(air["peak_Fz_N"], rel=0.01)


def test_rolling_over_a_step():
    """5 cm step at 5 m/s: the wheel climbs, the load peaks, the car loses speed."""
    m = step()
    result = _run(m)
    out = result.outputs
    air = airborne_summary(result)
    assert air["finite"]
    assert air["peak_Fz_N"] > 3 * STATIC
    assert out["v [m/s]"][-1] < 5.0 - 0.1  # the step took energy
    climbed = out["zW [m]"][-1] - out["zW [m]"][0]
    assert climbed == pytest.approx(0.05, abs=0.005)  # up on the step
    steps = sum(p["nsteps"] for p in result.stats["phases"])
    assert steps < 6000  # effort guard (about 2300)


def test_cli_ride(capsys, flight):
    _, air = flight
    assert main(["ride", "--maneuver", "jump", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["airborne_s"] == pytest.approx(air["airborne_s"])
    assert summary["maneuver"] == "jump"
