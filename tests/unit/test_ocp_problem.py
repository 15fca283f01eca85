"""Braking OCP pieces without IPOPT: problem data, start state, scaling, mesh, states."""

from __future__ import annotations

import math
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from ocp.core.options import SolverOptions, TranscriptionOptions
from ocp.core.slip import slip_rate, slip_variable, wheel_speed
from ocp.core.structured import Layout
from ocp.core.transcription import collocation_times, mesh
from ocp.problems.braking.problem import (
    BrakingProblem,
    CannotStopError,
    free_rolling_residual,
    free_rolling_state,
    lower_bound,
    parameter_vector,
    ramped_stop_time,
    stop_bound,
)
from ocp.problems.braking.scaling import physical_state, scaled_rhs, scales_function
from ocp.problems.braking.transcription import interval_function
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.model.functions import car_vector, tire_vector


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("v0", 0.0),
        ("v0", math.nan),
        ("slope_deg", 95.0),
        ("v0", 1e6),
        ("v0", 0.05),
        ("TBmax", -1.0),
        ("rate", 0.0),
        ("slip_margin", 1.0),
        ("onset_window", -0.1),
        ("v0", True),
    ],
)
def test_bad_problem_values_name_field_value_and_rule(field, value):
    with pytest.raises(ParameterError) as err:
        BrakingProblem(**{field: value})
    assert err.value.field == field
    assert err.value.value is value or err.value.value == value
    assert err.value.rule


@pytest.mark.parametrize(
    ("cls", "field", "value"),
    [
        (TranscriptionOptions, "nodes", 3),
        (TranscriptionOptions, "degree", 6),
        (TranscriptionOptions, "guess", "locked_wheel"),
        (TranscriptionOptions, "grading", -1.0),
        (SolverOptions, "derivative_test", "yes"),
        (SolverOptions, "tol", 0.0),
        (SolverOptions, "ipopt", (("tol",),)),
    ],
)
def test_bad_options_are_refused(cls, field, value):
    with pytest.raises(ParameterError) as err:
        cls(**{field: value})
    assert err.value.field == field


def test_unknown_option_is_an_error():
    with pytest.raises(TypeError):
        TranscriptionOptions(nodez=10)


def test_lower_bound_is_the_point_mass_formula(tire, car):
    for slope in (-10.0, 0.0, 10.0):
        problem = BrakingProblem(v0=20.0, slope_deg=slope)
        a = tire.FxM / car.m + car.g * math.sin(math.radians(slope))
        assert lower_bound(problem, tire, car) == pytest.approx(400.0 / (2 * a), rel=1e-14)


# The paper's tire and car: FxM = 3200 N, FxS = 3100 N (load-independent),
# m = 400 kg, Theta = 1.2 kg m^2, r = 0.3 m, g = 9.81 m/s^2.
M_EFF = 400.0 + 1.2 / 0.3**2  # m + Theta/r^2 = 413.333 kg
MG_SIN20 = 400.0 * 9.81 * math.sin(math.radians(20.0))  # 1342.09 N


@pytest.mark.parametrize(
    ("slope", "TBmax", "a_grip", "a_brake", "limit"),
    [
        # flat, strong brake: grip 3200/400 = 8; brake (3000/0.3)/413.333 = 24.19
        (0.0, 3000.0, 8.0, 10000.0 / M_EFF, "grip"),
        # flat, weak brake: (300/0.3)/413.333 = 2.419 < 8
        (0.0, 300.0, 8.0, 1000.0 / M_EFF, "brake"),
        # +-20 deg: m g sin(20 deg) = 1342.09 N helps uphill, works against the brake downhill
        (-20.0, 1000.0, 8.0 - MG_SIN20 / 400, (1000.0 / 0.3 - MG_SIN20) / M_EFF, "grip"),
        (20.0, 300.0, 8.0 + MG_SIN20 / 400, (300.0 / 0.3 + MG_SIN20) / M_EFF, "brake"),
    ],
)
def test_stop_bound_by_value(tire, car, slope, TBmax, a_grip, a_brake, limit):
    b = stop_bound(BrakingProblem(v0=20.0, slope_deg=slope, TBmax=TBmax), tire, car)
    assert b.limit == limit
    assert b.a_grip == pytest.approx(a_grip, rel=1e-6)
    assert b.a_brake == pytest.approx(a_brake, rel=1e-6)
    assert b.a_slide == pytest.approx(a_grip - 100.0 / 400.0, rel=1e-6)  # FxS = FxM - 100 N
    assert b.distance_m == pytest.approx(400.0 / (2 * min(a_grip, a_brake)), rel=1e-6)
    assert b.stop_time_s == pytest.approx(20.0 / min(a_grip, a_brake), rel=1e-6)


@pytest.mark.parametrize(
    ("problem", "field", "limit"),
    [
        # TBmax/r = 1000 N <= m g sin(20 deg) = 1342 N
        (BrakingProblem(v0=5.0, slope_deg=-20.0, TBmax=300.0), "TBmax", "brake capacity"),
        # a_brake = (100/0.3)/413.333 = 0.806 m/s^2: 100/0.806 = 124 s > 60 s
        (BrakingProblem(v0=100.0, TBmax=100.0), "v0", "brake capacity"),
        # ramp only: k = 1/(0.3*413.333) = 8.06e-3 m/s^3, t = sqrt(2*20/k) = 70.4 s > 60 s
        (BrakingProblem(v0=20.0, rate=1.0), "rate", "rate"),
    ],
)
def test_stop_bound_refusals_name_the_limit(tire, car, problem, field, limit):
    with pytest.raises(CannotStopError) as err:
        stop_bound(problem, tire, car)
    assert err.value.field == field and err.value.limit == limit
    assert str(err.value).startswith(f"cannot stop: {limit}:")


def test_ramped_stop_time_by_value(car):
    k = 20_000.0 / (0.3 * M_EFF)  # deceleration ramp [m/s^3] of a 20 kN m/s torque ramp
    # without a rate: v0/a
    assert ramped_stop_time(BrakingProblem(v0=20.0), car, 8.0) == pytest.approx(2.5)
    # flat, the ramp reaches a = 8 at t* = 8/k; then v0 = a*(t - t*) + a*t*/2, so
    # t = v0/a + a/(2k) = 2.5 + 8/(2*161.29) = 2.5248 s
    flat = BrakingProblem(v0=20.0, rate=20_000.0)
    assert ramped_stop_time(flat, car, 8.0) == pytest.approx(2.5 + 8.0 / (2 * k), rel=1e-12)
    # a stop within the ramp: v0 = k t^2/2
    short = BrakingProblem(v0=0.1, rate=20_000.0)
    assert ramped_stop_time(short, car, 8.0) == pytest.approx(math.sqrt(0.2 / k), rel=1e-12)


def test_ramped_stop_time_on_a_slope_integrates_the_ramp(car):
    # uphill, a(t) = min(a_max, k t + c), c = m g sin(alpha)/m_eff: integrate v' = -a
    # numerically (trapezoid on 1 us steps) until v = 0
    problem = BrakingProblem(v0=5.0, slope_deg=20.0, rate=2_000.0)
    k, c, a_max = 2_000.0 / (0.3 * M_EFF), MG_SIN20 / M_EFF, 9.0
    t = np.arange(0.0, 2.0, 1e-6)
    a = np.minimum(a_max, k * t + c)
    v = 5.0 - np.concatenate([[0.0], np.cumsum(0.5 * (a[1:] + a[:-1]) * 1e-6)])
    expected = t[np.argmax(v <= 0.0)]
    assert ramped_stop_time(problem, car, a_max) == pytest.approx(expected, abs=2e-6)


def test_a_slope_the_tire_cannot_hold_is_refused(tire, car):
    steep = replace(car, m=2000.0)  # FxM/m = 1.6 m/s^2 < g*sin(10 deg) = 1.7 m/s^2
    with pytest.raises(ParameterError, match="cannot stop") as err:
        lower_bound(BrakingProblem(v0=10.0, slope_deg=-10.0), tire, steep)
    assert err.value.field == "slope_deg"


def test_free_rolling_on_a_flat_road_is_exact(tire, car):
    x0 = free_rolling_state(BrakingProblem(v0=20.0), tire, car)
    np.testing.assert_allclose(x0, [0.0, 20.0, 20.0 / car.r, 0.0], atol=1e-12)


@pytest.mark.parametrize("slope", [-10.0, 10.0])
def test_free_rolling_on_a_slope_balances_the_wheel_inertia(tire, car, slope):
    problem = BrakingProblem(v0=20.0, slope_deg=slope)
    x0 = free_rolling_state(problem, tire, car)
    res = free_rolling_residual(tire)(x0, problem.alpha, tire_vector(tire), car_vector(car))
    assert np.max(np.abs(np.array(res))) < 1e-8  # terms of the residual are ~1e2 [1/s]
    # The car accelerates with a = -m g sin(alpha)/(m + Theta/r^2); the tire
    # force spins the wheel up with it: Fx = -Theta a / r^2 = cx*xe (steady).
    a = -car.m * car.g * math.sin(problem.alpha) / (car.m + car.Theta / car.r**2)
    assert tire.cx * x0[3] == pytest.approx(-car.Theta * a / car.r**2, rel=1e-3)
    assert x0[2] * car.r / 20.0 - 1 == pytest.approx(0.0, abs=5e-4)  # creep slip only


def test_slip_variable_maps_back_and_forth_and_its_rate_is_the_chain_rule():
    v, Omega = ca.SX.sym("v"), ca.SX.sym("Omega")
    dv, dOmega = ca.SX.sym("dv"), ca.SX.sym("dOmega")
    r, vN, hx = 0.3, 0.05, 1.2
    sigma = slip_variable(v, Omega, r, vN, hx)
    chain = ca.jacobian(sigma, ca.vertcat(v, Omega)) @ ca.vertcat(dv, dOmega)
    f = ca.Function(
        "f",
        [v, Omega, dv, dOmega],
        [
            chain - slip_rate(v, Omega, dv, dOmega, r, vN, hx),
            wheel_speed(v, sigma, r, vN, hx) - Omega,
        ],
    )
    rng = np.random.default_rng(1)
    for _ in range(20):
        a, b = f(rng.uniform(0, 30), rng.uniform(0, 100), rng.normal(0, 10), rng.normal(0, 500))
        assert abs(float(a)) < 1e-9 and abs(float(b)) < 1e-9


def test_sigma_is_the_model_slip_where_r_omega_exceeds_eps_v(tire, car):
    v, Omega = 12.0, 36.0
    sigma = slip_variable(v, Omega, car.r, tire.vN)
    sxN = -(v - car.r * Omega) / (car.r * Omega + tire.vN)
    assert sigma == pytest.approx(sxN, rel=1e-15)


def test_scaled_rhs_is_the_model_in_scaled_units(tire, car):
    from ocp.problems.braking.model import torque_function

    problem = BrakingProblem(v0=20.0, slope_deg=5.0)
    P = parameter_vector(problem, tire, car)
    sc = {k: float(v) for k, v in scales_function(tire)(P=P).items()}
    z = np.array([0.3, 0.7, -0.8, -0.9])
    u = -0.45
    X = np.array(physical_state(ca.DM(z), sc)).ravel()
    ode = np.array(
        torque_function(tire)(
            X, 0.0, u * sc["TB"], problem.alpha, tire_vector(tire), car_vector(car)
        )[0]
    ).ravel()
    dz = np.array(scaled_rhs(tire, False)(z, u, P)).ravel()
    names = ("x", "v", "sigma", "xe")
    for i in (0, 1, 3):
        assert dz[i] == pytest.approx(sc["time"] * ode[i] / sc[names[i]], rel=1e-12)
    dsigma = slip_rate(X[1], X[2], ode[1], ode[2], car.r, tire.vN)
    assert dz[2] == pytest.approx(sc["time"] * dsigma / sc["sigma"], rel=1e-12)


def test_radau_residuals_vanish_for_an_exact_quadratic():
    # z' = c on an interval: the collocation states of z = zs + c*t solve it exactly.
    C, _, _ = ca.collocation_coeff(ca.collocation_points(3, "radau"))
    tau = np.array(ca.collocation_points(3, "radau"))
    zs, c, dtau = 0.4, -1.3, 0.05
    Z = zs + c * dtau * tau
    slopes = np.hstack([[zs], Z]) @ np.array(C)
    np.testing.assert_allclose(slopes / dtau, c, rtol=1e-12)


def test_interval_function_is_zero_on_the_scaled_rhs_for_a_tiny_step(tire, car):
    F = interval_function(tire, False, 3)
    P = parameter_vector(BrakingProblem(v0=20.0), tire, car)
    zs = np.array([0.2, 0.8, -0.9, -0.95])
    dz = np.array(scaled_rhs(tire, False)(zs, -0.5, P)).ravel()
    dtau, tf_s = 1e-7, 1.0
    tau = np.array(ca.collocation_points(3, "radau"))
    Z = zs[:, None] + dz[:, None] * dtau * tau[None, :]
    res = np.array(F(zs, Z, -0.5, tf_s, dtau, P))
    assert np.max(np.abs(res)) < 1e-4 * np.max(np.abs(dz))


def test_mesh_is_monotone_normalized_and_graded():
    tau = mesh(50, (10.0, 3.0))
    assert tau[0] == 0.0 and tau[-1] == pytest.approx(1.0, abs=1e-15)
    h = np.diff(tau)
    assert np.all(h > 0)
    assert h[0] < h[25] / 8  # about 1 + 10 times finer at the onset
    assert h[-1] < h[25] / 3
    np.testing.assert_allclose(np.diff(mesh(10, (0.0, 0.0))), 0.1, rtol=1e-12)


def test_layout_split_and_join_are_inverse():
    layout = Layout(nodes=5, degree=3, states=4)
    w = np.arange(layout.size, dtype=float)
    _, start, Z, U = (np.array(a) for a in layout.split(ca.DM(w)))
    T = np.array(layout.interval_times(ca.DM(w))).ravel()
    np.testing.assert_array_equal(layout.join(T, start, Z, U), w)
    assert collocation_times(mesh(5, (0.0, 0.0)), 3)[-1] == pytest.approx(1.0)
