"""The paper's Fig. 5 maneuver on IDAS and on the compiled RODAS (docs/model/quarter_car.md)."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from tmeasy_sym.codegen.generate import find_compiler
from tmeasy_sym.errors import SimulationError
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.sim.hill import hill_scenario, hill_summary, hold_linearization
from tmeasy_sym.sim.scenario import IntegratorOptions
from tmeasy_sym.sim.simulation import simulate


@pytest.fixture(scope="module", params=["idas", "rodas"])
def run(request):
    if request.param == "rodas" and find_compiler() is None:
        pytest.skip("no C compiler")
    tire, car = paper_tire(), paper_quarter_car()
    options = IntegratorOptions(method=request.param)
    result = simulate(hill_scenario(), tire=tire, car=car, options=options)
    assert {p["method"] for p in result.stats["phases"]} == {request.param}
    return result, hill_summary(result, car), tire, car


def test_hold_force_equals_the_downhill_force(run):
    _, summary, _, car = run
    downhill = car.m * car.g * math.sin(math.radians(15.0))
    assert downhill == pytest.approx(1015.6, abs=0.05)  # the paper's 1.0156 kN
    assert summary["hold_force_N_at_90s"] == pytest.approx(downhill, rel=2e-3)
    # the paper: 1.0165 kN decaying to 1.0156 kN; ours decays towards the same value
    assert summary["hold_force_N_at_10s"] > summary["hold_force_N_at_90s"]
    assert summary["hold_force_N_at_10s"] == pytest.approx(1016.5, abs=1.0)


def test_creep_and_release(run):
    _, summary, _, _ = run
    # (a 0.45-0.7 mm/s band without a source before): the value is checked against the
    # creep balance in test_creep_matches_the_creep_balance; here it is the mean creep
    # of the window, downhill distance over 80 s (the paper: 43 mm, 0.54 mm/s)
    creep_mm = (summary["position_m_at_10s"] - summary["position_m_at_90s"]) * 1000.0
    assert creep_mm > 0.0
    assert summary["creep_velocity_mm_s"] == pytest.approx(creep_mm / 80.0, rel=1e-9)
    assert summary["velocity_m_s_at_100s"] < -1.0  # rolling downhill after the release


def test_stop_lands_where_the_paper_stops(run):
    _, summary, _, _ = run
    assert summary["stop_time_s"] == pytest.approx(6.0, abs=0.05)
    assert summary["position_m_at_10s"] == pytest.approx(32.615, abs=0.01)
    # the paper creeps to 32.572 m at 90 s: 43 mm; the model creeps 46.5 mm
    assert summary["position_m_at_90s"] == pytest.approx(32.572, abs=0.01)


def creep_balance_mm_s(tire, car) -> float:
    """Steady creep: cx*xe = m*g*sin(alpha) and f(s)*|v| = vN*Fx with s = |v|/vN."""
    Fx = car.m * car.g * math.sin(math.radians(15.0))
    # first segment: f = dF0/(1 + sigma*(sigma + k - 2)), sigma = s/sM, k = dF0*sM/FM;
    # f*s = Fx  =>  dF0*s = Fx*(1 + sigma^2 + (k - 2)*sigma): a quadratic in s
    dF0, FM, sM = tire.dFx0, tire.FxM, tire.sxM
    k = dF0 * sM / FM
    a, b, c = Fx / sM**2, Fx * (k - 2) / sM - dF0, Fx
    s = (-b - math.sqrt(b * b - 4 * a * c)) / (2 * a)
    return s * tire.vN * 1000


def test_creep_matches_the_creep_balance(run):
    _, summary, tire, car = run
    assert summary["creep_velocity_mm_s"] == pytest.approx(creep_balance_mm_s(tire, car), rel=1e-3)


def test_hold_oscillation_against_the_paper_and_the_linearization(run):
    _result, summary, tire, car = run
    lin = hold_linearization(tire, car, alpha_deg=15.0, TBmax=2000.0)
    assert lin.sticking_frequency_hz == pytest.approx(3.4, abs=0.03)  # sqrt(cx/m)/(2 pi)
    f = summary["oscillation_frequency_hz"]
    # (was 3.4 Hz +- 10 %, without a source): the paper's 3.4 Hz is the sticking patch's
    # sqrt(cx/m)/(2 pi) = 3.376 Hz; the creeping patch is slower, and its frequency falls
    # with the amplitude toward the linearized one (docs, the hold frequency period by
    # period: 3.14-3.24 Hz, 3.122 Hz late), so the mean over the window lies between.
    assert lin.frequency_hz <= f < lin.sticking_frequency_hz
    assert f == pytest.approx(lin.frequency_hz, rel=0.03)
    assert 0.0 < lin.damping_ratio < 0.2
    assert lin.state[0] == pytest.approx(-summary["creep_velocity_mm_s"] / 1000, rel=1e-3)


def test_integrator_effort_is_guarded(run):
    result, summary, _, _ = run
    steps = sum(p["nsteps"] for p in result.stats["phases"])
    assert steps < 8000  # 5013 (IDAS) and 3072 (RODAS) measured at reltol 1e-8
    assert next(p["phase"] for p in result.stats["phases"]) == "roll back"
    assert summary["integration_wall_time_s"] > 0


def test_vN_changes_creep_as_the_balance_says():
    car = paper_quarter_car()
    tire = replace(paper_tire(), vN=0.1)
    summary = hill_summary(simulate(hill_scenario(), tire=tire, car=car), car)
    assert summary["creep_velocity_mm_s"] == pytest.approx(creep_balance_mm_s(tire, car), rel=1e-3)
    assert summary["creep_velocity_mm_s"] > 2.0 * 0.58  # more than twice the vN = 0.05 creep


@pytest.mark.parametrize(("method", "name"), [("idas", "IDAS"), ("rodas", "RODAS")])
def test_failed_integration_names_the_phase(method, name):
    if method == "rodas" and find_compiler() is None:
        pytest.skip("no C compiler")
    options = IntegratorOptions(max_num_steps=5, method=method)
    with pytest.raises(SimulationError, match="phase 'roll back'"):
        simulate(hill_scenario(), tire=paper_tire(), car=paper_quarter_car(), options=options)
    result = simulate(
        hill_scenario(), tire=paper_tire(), car=paper_quarter_car(), options=options, throw=False
    )
    assert not result.success
    assert f"{name} failed" in result.message
