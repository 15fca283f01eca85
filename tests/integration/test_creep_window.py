"""hill_summary measures the creep only once the car stands still."""

from __future__ import annotations

import json
import math

import pytest

from tmeasy_sym.cli.main import main
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.sim.hill import creep_window, hill_scenario, hill_summary, stop_time
from tmeasy_sym.sim.simulation import simulate


def creep_balance_mm_s(tire, car, alpha_deg) -> float:
    """Steady creep, positive downhill, from the two balances of the held car:
    the deflection carries the downhill force, cx*xe = m*g*|sin(alpha)| = Fx, and the
    steady slip gives it, f(s)*s = Fx with s = |v|/vN (the wheel is locked, so
    sxN = -v/vN).  On the first segment of the characteristic (spec section 2)
    f = dF0/(1 + sigma*(sigma + k - 2)), sigma = s/sM, k = dF0*sM/FM, so
    dF0*s = Fx*(1 + sigma^2 + (k - 2)*sigma): a quadratic in s (smaller root)."""
    Fx = car.m * car.g * abs(math.sin(math.radians(alpha_deg)))
    dF0, FM, sM = tire.dFx0, tire.FxM, tire.sxM
    k = dF0 * sM / FM
    a, b, c = Fx / sM**2, Fx * (k - 2) / sM - dF0, Fx
    s = (-b - math.sqrt(b * b - 4 * a * c)) / (2 * a)
    return s * tire.vN * 1000


def test_downhill_hold_creeps_at_the_balance_after_the_late_stop():
    tire, car = paper_tire(), paper_quarter_car()
    result = simulate(hill_scenario(alpha_deg=-15.0), tire=tire, car=car)
    summary = hill_summary(result, car)
    expected = creep_balance_mm_s(tire, car, -15.0)  # 0.581 mm/s
    assert expected == pytest.approx(0.581, abs=5e-4)
    assert summary["creep_velocity_mm_s"] == pytest.approx(expected, rel=1e-3)
    start, end = summary["creep_window_s"]
    assert start > stop_time(result) > 10.0 and end == 90.0  # the stop at 11.7 s is late
    assert summary["hold_force_N_at_10s"] is None  # still sliding at 10 s
    assert "10 s" in summary["hold_force_note"]
    # at rest dv/dt = (Fx - m*g*sin(alpha))/m = 0
    assert summary["hold_force_N_at_90s"] == pytest.approx(summary["downhill_force_N"], rel=1e-3)


def test_paper_hill_keeps_the_10_to_90_s_window():
    tire, car = paper_tire(), paper_quarter_car()
    result = simulate(hill_scenario(), tire=tire, car=car)
    summary = hill_summary(result, car)
    assert summary["creep_window_s"] == [10.0, 90.0]
    x10, x90 = result.at("x [m]", 10.0), result.at("x [m]", 90.0)
    assert summary["creep_velocity_mm_s"] == -(x90 - x10) / 80.0 * 1000.0
    assert "creep_velocity_note" not in summary and "hold_force_note" not in summary


def test_no_stop_gives_none_with_a_reason():
    # 100 N m of brake cannot hold the car on -15 degrees: 100/0.3 = 333 N < m*g*sin = 1016 N,
    # so after the brake onset it keeps rolling downhill and never stops
    tire, car = paper_tire(), paper_quarter_car()
    result = simulate(hill_scenario(alpha_deg=-15.0, TBmax=100.0), tire=tire, car=car)
    summary = hill_summary(result, car)
    assert isinstance(creep_window(result), str)
    assert summary["creep_velocity_mm_s"] is None and summary["stop_time_s"] is None
    assert "does not come to rest" in summary["creep_velocity_note"]
    assert summary["hold_force_N_at_10s"] is None and summary["hold_force_N_at_90s"] is None


def test_a_turnaround_is_no_stand_still():
    # uphill with 100 N m: v crosses zero (the car turns round) but then rolls away
    tire, car = paper_tire(), paper_quarter_car()
    summary = hill_summary(simulate(hill_scenario(TBmax=100.0), tire=tire, car=car), car)
    assert summary["creep_velocity_mm_s"] is None
    assert summary["creep_velocity_note"].startswith("no stand-still")


def test_cli_json_reports_the_downhill_creep(capsys):
    assert main(["hill", "--set", "alpha_deg=-15", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["creep_velocity_mm_s"] == pytest.approx(0.581, abs=1e-3)
