"""The compiled fixed-step driver on the paper's hill maneuver (1 kHz).

"Close to IDAS" means, for each second-order scheme at h = 1 ms (the
compiled default, the linearly implicit trapezoidal rule; ROS2; the
trapezoidal rule with two Newton iterations), bounds set by the step size
(what we measure for the default is in the comments; the others are alike):

- stop time within h = 1 ms: one step; the brake onset is a grid point and
  the stop is the interpolated zero of v (measured 5 us);
- stop position, x at 10 s and 90 s, and x anywhere, within 1 mm: 1/5 of
  v*h at the 5 m/s top speed, so an event one step late fails it (5e-5 m);
- oscillation frequency within 1e-4 relative: 3x the trapezoidal phase
  error (omega*h)^2/12 = 3.3e-5 of the 3.2 Hz hold oscillation (3.2e-5);
- hold force at 10 s and 90 s within 1e-4 relative, creep velocity within
  1e-3: the held car is quasi-steady, and an equilibrium is a fixed point of
  the scheme whatever h (2e-6, 1e-13 and 3e-7);
- velocity at 100 s within 1e-4 m/s.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from tmeasy_sym.codegen.fixed_step import StepOptions, rhs_jacobian_function, simulate_fixed_step
from tmeasy_sym.codegen.generate import build, find_compiler, generate, read_driver_csv, run_driver
from tmeasy_sym.model.functions import car_vector, tire_vector
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.sim.hill import BRAKE_START, hill_scenario, hill_summary, zero_crossings
from tmeasy_sym.sim.scenario import IntegratorOptions
from tmeasy_sym.sim.simulation import simulate

H = 1e-3
STATES = ("x [m]", "v [m/s]", "Omega [rad/s]", "xe [m]")
needs_compiler = pytest.mark.skipif(
    find_compiler() is None, reason="no C compiler found ($CC, cc, gcc or clang on PATH)"
)


@pytest.fixture(scope="module")
def models():
    return paper_tire(), paper_quarter_car(), hill_scenario(output_step=H)


@pytest.fixture(scope="module")
def driver(models, tmp_path_factory):
    tire, car, scenario = models
    directory = tmp_path_factory.mktemp("hill")
    built = build(generate(directory, tire=tire, car=car, scenario=scenario))
    summary = run_driver(built["driver"], csv=directory / "hill.csv")
    result, table = read_driver_csv(directory / "hill.csv", scenario, tire=tire, car=car, step=H)
    return built, summary, result, table


@pytest.fixture(scope="module")
def fixed(models):
    """simulate_fixed_step by (scheme, Newton iterations), each run once."""
    tire, car, scenario = models
    cache = {}

    def run(scheme: str, newton: int = 2):
        if (scheme, newton) not in cache:
            options = StepOptions(scheme=scheme, newton_iterations=newton)
            cache[scheme, newton] = simulate_fixed_step(
                scenario, tire=tire, car=car, options=options
            )
        return cache[scheme, newton]

    return run


@pytest.fixture(scope="module")
def vm(fixed):
    return fixed(StepOptions().scheme)


@pytest.fixture(scope="module")
def idas(models):
    tire, car, scenario = models
    return simulate(scenario, tire=tire, car=car, options=IntegratorOptions(method="idas"))


def figures(result, car) -> dict[str, float]:
    """hill_summary plus the interpolated stop (time and position)."""
    summary = hill_summary(result, car)
    t, v = result.t, result.outputs["v [m/s]"]
    after = t > BRAKE_START + 0.1
    summary["stop_time_s"] = float(zero_crossings(t[after], v[after])[0])
    summary["stop_position_m"] = result.at("x [m]", summary["stop_time_s"])
    return summary


def relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


@needs_compiler
def test_driver_reproduces_the_virtual_machine(driver, vm):
    _, summary, result, table = driver
    assert summary["steps"] == 100_000 and summary["simulated_s"] == pytest.approx(100.0)
    np.testing.assert_array_equal(result.t, vm.t)
    for name in STATES:
        assert relative(result.outputs[name], vm.outputs[name]) <= 1e-12, name
    assert relative(table[:, 5], vm.outputs["Fx [N]"]) <= 1e-12
    assert relative(table[:, 6], vm.outputs["TB [N m]"]) <= 1e-12
    final = [summary[k] for k in ("x_m", "v_m_s", "Omega_rad_s", "xe_m")]
    np.testing.assert_array_equal(final, table[-1, 1:5])


@pytest.fixture(params=["compiled default", "ros2", "trapezoidal", "explicit_rk4"])
def scheme_result(request, driver, fixed):
    """The compiled driver (default scheme), or another scheme in the VM."""
    if request.param == "compiled default":
        return driver[2]
    return fixed(request.param)


@needs_compiler
def test_fixed_step_follows_idas(scheme_result, idas, models):
    _, car, _ = models
    ours, ref = figures(scheme_result, car), figures(idas, car)
    assert ours["stop_time_s"] == pytest.approx(ref["stop_time_s"], abs=H)
    assert ref["stop_time_s"] == pytest.approx(6.0, abs=0.01)  # the paper's stop
    for key in ("stop_position_m", "position_m_at_10s", "position_m_at_90s"):
        assert ours[key] == pytest.approx(ref[key], abs=1e-3), key
    assert ours["oscillation_frequency_hz"] == pytest.approx(
        ref["oscillation_frequency_hz"], rel=1e-4
    )
    for key in ("hold_force_N_at_10s", "hold_force_N_at_90s"):
        assert ours[key] == pytest.approx(ref[key], rel=1e-4), key
    assert ours["creep_velocity_mm_s"] == pytest.approx(ref["creep_velocity_mm_s"], rel=1e-3)
    assert ours["velocity_m_s_at_100s"] == pytest.approx(ref["velocity_m_s_at_100s"], abs=1e-4)
    x = scheme_result.outputs["x [m]"]
    assert np.max(np.abs(x - idas.outputs["x [m]"])) <= 1e-3


def test_two_newton_iterations_are_converged_enough(fixed):
    """The trapezoidal rule's fixed iteration count costs far less than the
    step size: two iterations differ from four by 1e-6 m at most (measured
    3e-8 m), against a discretization error of 5e-5 m."""
    two, more = fixed("trapezoidal", 2), fixed("trapezoidal", 4)
    bounds = (1e-6, 1e-6, 1e-4, 1e-7)  # measured 3e-8 m, 2e-8 m/s, 2e-6 rad/s, 6e-9 m
    for name, bound in zip(STATES, bounds, strict=True):
        assert np.max(np.abs(two.outputs[name] - more.outputs[name])) <= bound, name


def test_implicit_euler_would_miss_the_stop(models, idas, fixed):
    """Why second order: first-order implicit Euler at 1 ms puts the stop
    several mm off (measured 7.7 mm), beyond the 1 mm bound."""
    _, car, _ = models
    euler = fixed("implicit_euler")
    error = abs(figures(euler, car)["stop_position_m"] - figures(idas, car)["stop_position_m"])
    assert 3e-3 < error < 2e-2


def test_heun_is_off_by_more_than_the_position_bound(models, idas, fixed):
    """The explicit trapezoidal rule (Heun) is stable at 1 ms (|h*lambda| =
    0.42 < 2) and second order, but its error constant is larger: max
    |x - x_IDAS| is 2.0e-4 m, beyond the 1e-4 m the other schemes keep."""
    error = np.max(np.abs(fixed("heun").outputs["x [m]"] - idas.outputs["x [m]"]))
    assert 1e-4 < error < 1e-3


def test_the_stiffest_mode_is_the_brake(vm, models):
    """|h*lambda| <= dN/Theta*h = 0.42 along the whole maneuver; the fastest
    oscillation is the wheel-tire torsional mode r*sqrt(cx/Theta)."""
    tire, car, scenario = models
    X = np.vstack([vm.outputs[name][:-1:10] for name in STATES])
    U = np.vstack([vm.outputs["TD [N m]"][1::10], vm.outputs["TBmax [N m]"][1::10]])
    F = rhs_jacobian_function(tire).map(X.shape[1])
    jac = np.array(F(X, U[0], U[1], scenario.alpha, tire_vector(tire), car_vector(car))[1])
    eig = np.linalg.eigvals(jac.reshape(4, -1, 4).transpose(1, 0, 2))
    assert np.max(np.abs(eig)) == pytest.approx(car.dN / car.Theta, rel=1e-6)
    torsional = car.r * math.sqrt(tire.cx / car.Theta)  # 116 rad/s
    assert np.max(np.abs(eig.imag)) == pytest.approx(torsional, rel=0.2)


@needs_compiler
def test_parameters_are_inputs_of_the_driver(driver, models):
    """-s replaces a default at run time; the result is the model with that value."""
    tire, car, scenario = models
    summary = run_driver(driver[0]["driver"], sets={"cx": 150_000.0, "m": 350.0})
    other = simulate_fixed_step(
        scenario, tire=replace(tire, cx=150_000.0), car=replace(car, m=350.0)
    )
    final = np.array([summary[k] for k in ("x_m", "v_m_s", "Omega_rad_s", "xe_m")])
    expected = np.array([other.outputs[name][-1] for name in STATES])
    np.testing.assert_allclose(final, expected, rtol=1e-12)
    assert abs(final[0] - driver[1]["x_m"]) > 0.01  # the change mattered
