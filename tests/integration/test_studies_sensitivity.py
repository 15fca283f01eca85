"""Hill sensitivities (IDAS forward sensitivities, events by the implicit function theorem)
against central finite differences of re-simulations, and their consistency with the
simulation's own summary and the closed forms."""

from __future__ import annotations

import dataclasses
import math

import pytest

from studies.analytic import hold_prediction
from studies.batch import hill_batch
from studies.finite_differences import central_differences, hill_values
from studies.hill_sensitivity import hill_sensitivities
from studies.options import SensitivityOptions
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.sim.hill import hill_scenario, hill_summary
from tmeasy_sym.sim.simulation import simulate

#: Finite differences at reltol 1e-12: their noise (about 1e-10 m on x ~ 33 m) over the
#: step must stay below 1e-4 of the derivative, while the O(h^2) step error stays small.
FD_OPTIONS = SensitivityOptions(reltol=1e-12, abstol=1e-14)
OUTPUTS = ("stop_time_s", "stop_position_m", "oscillation_frequency_hz", "creep_velocity_mm_s")


@pytest.fixture(scope="module")
def paper():
    return paper_tire(), paper_quarter_car()


@pytest.fixture(scope="module")
def sensitivities(paper):
    tire, car = paper
    return hill_sensitivities(tire=tire, car=car, parameters=("vN", "cx", "m"), linearized=False)


def _fd(paper, names, step):
    return central_differences(
        lambda t, c: hill_values(t, c, options=FD_OPTIONS), *paper, names, step=step
    )


def test_forward_sensitivities_match_central_differences(paper, sensitivities):
    fd = _fd(paper, ("vN", "cx", "m"), 2e-3)
    for name in ("vN", "cx", "m"):
        for key in OUTPUTS:
            if key == "creep_velocity_mm_s" and name == "cx":
                continue  # see the next test
            assert sensitivities.derivative(key, name) == pytest.approx(fd[key][name], rel=1e-4)
    assert sensitivities.derivative("creep_distance_mm", "vN") == pytest.approx(
        fd["creep_distance_mm"]["vN"], rel=1e-4
    )
    assert sensitivities.derivative("hold_force_N_at_90s", "m") == pytest.approx(
        fd["hold_force_N_at_90s"]["m"], rel=1e-4
    )


def test_creep_dependence_on_cx_with_a_smaller_step(paper, sensitivities):
    # The creep depends on cx only through the fading oscillation at 10 s
    # (elasticity 0.003), so the O(h^2) error is large relative to the slope.
    fd = _fd(paper, ("cx",), 2.5e-4)
    assert sensitivities.derivative("creep_velocity_mm_s", "cx") == pytest.approx(
        fd["creep_velocity_mm_s"]["cx"], rel=1e-4
    )


def test_steady_hold_force_does_not_depend_on_vN_or_cx(sensitivities):
    # At 90 s the car creeps steadily: Fx = m*g*sin(alpha) exactly, for any vN, cx.
    out = sensitivities.outputs["hold_force_N_at_90s"]
    assert abs(out.elasticities["vN"]) < 1e-9 and abs(out.elasticities["cx"]) < 1e-9
    assert out.elasticities["m"] == pytest.approx(1.0, rel=1e-9)


def test_events_agree_with_the_simulation_summary(paper, sensitivities):
    tire, car = paper
    summary = hill_summary(simulate(hill_scenario(), tire=tire, car=car), car)
    events = sensitivities.stats["events"]
    # The grid stop is the first 5 ms point after the exact v = 0 crossing.
    assert 0 <= summary["stop_time_s"] - events["stop"] < 0.005
    assert sensitivities.value("stop_position_m") == pytest.approx(
        summary["stop_position_m"], abs=1e-4
    )
    assert sensitivities.value("oscillation_frequency_hz") == pytest.approx(
        summary["oscillation_frequency_hz"], rel=1e-3
    )
    assert sensitivities.value("creep_velocity_mm_s") == pytest.approx(
        summary["creep_velocity_mm_s"], rel=1e-5
    )
    assert sensitivities.stats["newton_iterations"] <= 4


@pytest.mark.parametrize("vN", [0.002, 0.05, 0.5])
def test_simulated_creep_matches_the_creep_balance(vN):
    tire, car = dataclasses.replace(paper_tire(), vN=vN), paper_quarter_car()
    result = simulate(hill_scenario(), tire=tire, car=car)
    summary = hill_summary(result, car)
    closed = hold_prediction(tire, car, alpha_deg=15.0)
    predicted = closed.creep_velocity_mm_s
    # The mean over 10 - 90 s differs from the steady creep by what is left of the hold
    # oscillation at 10 s: a mode of (spring) displacement (Fx - W)/cx and velocity
    # v - v_creep, amplitude sqrt(d^2 + (dv/omega)^2), which moves x by at most twice
    # that over the 80 s.
    d = (summary["hold_force_N_at_10s"] - summary["downhill_force_N"]) / tire.cx
    dv = result.at("v [m/s]", 10.0) + predicted * 1e-3
    omega = 2 * math.pi * closed.frequency_hz
    bound = 2 * math.hypot(d, dv / omega) / 80.0 * 1e3 + 1e-6
    assert abs(summary["creep_velocity_mm_s"] - predicted) <= bound
    assert abs(summary["creep_velocity_mm_s"] - predicted) <= 5e-3 * predicted


def test_batch_through_map_equals_single_runs(paper):
    tire, car = paper
    points = [(dataclasses.replace(tire, vN=v), car) for v in (0.01, 0.2)]
    batch = hill_batch(points, parameters=("vN",), chunk=2, progress=False)
    for point, (t, c) in zip(batch, points, strict=True):
        single = hill_sensitivities(tire=t, car=c, parameters=("vN",), linearized=False)
        for key, value in point.values.items():
            assert value == pytest.approx(single.value(key), rel=1e-7, abs=1e-12)
            assert point.derivatives[key][0] == pytest.approx(
                single.derivative(key, "vN"), rel=1e-5, abs=1e-12
            )


#: The anisotropic, load-dependent tire (hx != 1) on a car whose load, 0.66 FzN, lies
#: between the tire's two loads, so that the load law's interpolation enters.
ANISO_NAMES = ("vN", "dFx0_2", "FxS_2", "cx")


def test_anisotropic_tire_sensitivities_match_central_differences(aniso_tire):
    car = dataclasses.replace(paper_quarter_car(), m=600.0)
    load = car.m * car.g * math.cos(math.radians(15.0))
    assert 0.6 < load / aniso_tire.FzN < 0.7  # 3790 * 1.5 / 8563 = 0.664
    sens = hill_sensitivities(tire=aniso_tire, car=car, parameters=ANISO_NAMES, linearized=False)
    fd = central_differences(
        lambda t, c: hill_values(t, c, options=FD_OPTIONS), aniso_tire, car, ANISO_NAMES,
        step=2e-3,
    )  # fmt: skip
    # Compared as elasticities (p/y dy/dp): the central difference's step error is
    # O(h^2) = 4e-6 of the curvature (p/y)^2 d3y/dp3 (of order 1), so a difference
    # below 1e-5 in every pair; where the dependence is real (elasticity >= 0.1), also
    # the 1e-4 relative agreement of the paper tire's test.
    real = 0
    for key in (*OUTPUTS, "creep_distance_mm", "hold_force_N_at_90s"):
        y = sens.value(key)
        for name in ANISO_NAMES:
            p = getattr(aniso_tire, name)
            e_sens, e_fd = p / y * sens.derivative(key, name), p / y * fd[key][name]
            assert e_sens == pytest.approx(e_fd, abs=1e-5), (key, name)
            if abs(e_fd) >= 0.1:
                real += 1
                assert sens.derivative(key, name) == pytest.approx(fd[key][name], rel=1e-4)
    # at least: creep = vN s* (elasticity 1 in vN, velocity and distance) and the hold
    # frequency in cx (about 1/2: f ~ sqrt(cx/m) for a stiff patch)
    assert real >= 3
