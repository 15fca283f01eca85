"""The two-track vehicle's equations: stand-still, Jacobians, load transfer, mirror symmetry."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from tests.conftest import central_difference_jacobian, jacobian_function
from tmeasy_sym.model.functions import tire_vector
from tmeasy_sym.model.vehicle import CONTROLS, STATES, state_size
from tmeasy_sym.model.vehicle_functions import two_track_function, two_track_layout
from tmeasy_sym.model.vehicle_loads import gravity_in_body, wheel_loads
from tmeasy_sym.params.vehicles import load_vehicle, vehicle_vector

ROAD_FLAT = [0.0, 0.0, 1.0, 1.0]


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle("hmmwv")


def _evaluate(F, x, z, u, road, tire, vehicle):
    out = F(x, z, u, road, tire_vector(tire), vehicle_vector(vehicle))
    return {n: np.array(o).ravel() for n, o in zip(F.name_out(), out, strict=True)}


@pytest.mark.parametrize("form, brake", [("dae", "capacity"), ("filtered", "capacity"),
                                         ("dae", "torque")])  # fmt: skip
def test_no_nan_at_standstill_of_all_four_wheels(hmmwv, vehicle, form, brake):
    """At rest (every velocity and spin 0) outputs and Jacobians are finite."""
    F = two_track_function(hmmwv, load_transfer=form, brake=brake)
    J = jacobian_function(F, list(F.name_in()), ["x", "z", "u"] if form == "dae" else ["x", "u"])
    x = np.zeros(state_size(form))
    z = np.zeros(F.size1_in("z"))
    u = np.r_[0.0, np.zeros(4), np.full(4, 4000.0)]
    for road in (ROAD_FLAT, [math.radians(15), math.radians(15), 0.8, 0.2]):
        args = dict(x=x, z=z, u=u, road=road, p_tire=tire_vector(hmmwv))
        res = J(**args, p_vehicle=vehicle_vector(vehicle))
        assert np.all(np.isfinite(np.array(res["y"]))) and np.all(np.isfinite(np.array(res["J"])))


def test_jacobians_against_finite_differences_at_standstill(hmmwv, vehicle):
    """CasADi's Jacobians of every output against central differences, near rest
    (spins within eps_v/rD, small deflections and velocities, brakes holding)."""
    F = two_track_function(hmmwv)
    J = jacobian_function(F, list(F.name_in()), ["x", "z", "u"])
    rng = np.random.default_rng(7)
    fixed = dict(road=[0.05, 0.2, 0.9, 0.6], p_tire=tire_vector(hmmwv))
    fixed["p_vehicle"] = vehicle_vector(vehicle)
    for _ in range(3):
        x = np.zeros(len(STATES))
        x[2] = rng.uniform(-0.3, 0.3)  # yaw
        x[3:6] = rng.uniform(-1e-3, 1e-3, 3)  # vx, vy, r
        x[6:10] = rng.uniform(-1e-3, 1e-3, 4)  # Omega: rD*|Omega| < eps_v
        x[10:18] = rng.uniform(-2e-3, 2e-3, 8)  # deflections
        x[18:22] = rng.uniform(-2e-3, 2e-3, 4)  # torsional deflections psie
        z = rng.uniform(-0.5, 0.5, 2)
        u = np.r_[rng.uniform(-0.2, 0.2), rng.uniform(-50, 50, 4), np.full(4, 4000.0)]
        point = np.concatenate([x, z, u])
        n, m = len(x), len(z)

        def f(w, fixed=fixed, n=n, m=m):
            res = J(x=w[:n], z=w[n : n + m], u=w[n + m :], **fixed)
            return np.array(res["y"]).ravel()

        steps = np.maximum(1e-4 * np.abs(point), 1e-7)
        numeric = central_difference_jacobian(f, point, steps)
        exact = np.array(J(x=x, z=z, u=u, **fixed)["J"])
        # entrywise, relative to the entry or (for tiny entries) to 1e-3 of its row's largest
        scale = np.maximum(np.abs(exact), np.abs(exact).max(axis=1, keepdims=True) * 1e-3)
        assert np.max(np.abs(numeric - exact) / np.maximum(scale, 1e-12)) < 1e-5


def test_wheel_loads_balance_the_vehicle(vehicle):
    """Sum of the loads, and the pitch and roll moments about the centre of gravity
    (hand balance: sum x_i*Fz_i = -h*m*(ax - gx), sum y_i*Fz_i = -h*m*(ay - gy))."""
    v = {n: getattr(vehicle, n) for n in vehicle.model_names()}
    gx, gy, gN = gravity_in_body(9.81, 0.1, -0.2, 0.7)
    ax, ay = -6.0, 3.0
    Fz = np.array(wheel_loads(v, ax, ay, gx, gy, gN))
    xs = np.array([vehicle.a, vehicle.a, -vehicle.b, -vehicle.b])
    ys = 0.5 * np.array([vehicle.track_front, -vehicle.track_front, vehicle.track_rear,
                         -vehicle.track_rear])  # fmt: skip
    m, h = vehicle.m, vehicle.h
    assert Fz.sum() == pytest.approx(m * 9.81 * math.cos(0.1) * math.cos(-0.2), rel=1e-12)
    assert xs @ Fz == pytest.approx(-h * m * (ax - gx), rel=1e-12)
    assert ys @ Fz == pytest.approx(-h * m * (ay - gy), rel=1e-12)
    # flat road at rest: the axle loads of the lever rule m*g*b/l and m*g*a/l
    static = vehicle.static_loads()
    assert 2 * static[0] == pytest.approx(vehicle.m * vehicle.g * vehicle.b / vehicle.wheelbase)
    assert 2 * static[2] == pytest.approx(vehicle.m * vehicle.g * vehicle.a / vehicle.wheelbase)


def _mirror_state(x):
    """Y, psi, vy, r change sign; left and right wheels swap; ye and psie change sign."""
    x = np.array(x, dtype=float)
    swap = [1, 0, 3, 2]
    out = x.copy()
    out[[1, 2, 4, 5]] *= -1
    for k in (6, 10, 14, 18):
        out[k : k + 4] = x[k : k + 4][swap]
    out[14:22] *= -1
    return out


def test_mirror_symmetry_of_the_equations(hmmwv, vehicle):
    """The mirrored state, steering and mu-split give the mirrored derivatives."""
    F = two_track_function(hmmwv)
    rng = np.random.default_rng(3)
    x = np.r_[rng.uniform(-5, 5, 3), 12.0, rng.uniform(-0.5, 0.5, 2), rng.uniform(20, 30, 4),
              rng.uniform(-0.01, 0.01, 8), rng.uniform(-0.02, 0.02, 4)]  # fmt: skip
    z = np.array([-2.0, 1.5])
    u = np.r_[0.05, rng.uniform(0, 500, 4), rng.uniform(0, 3000, 4)]
    um = u.copy()
    um[0] = -u[0]
    for k in (1, 5):
        um[k : k + 4] = u[k : k + 4][[1, 0, 3, 2]]
    a = _evaluate(F, x, z, u, [0.1, 0.2, 0.8, 0.3], hmmwv, vehicle)
    b = _evaluate(F, _mirror_state(x), z * [1, -1], um, [0.1, -0.2, 0.3, 0.8], hmmwv, vehicle)
    np.testing.assert_allclose(_mirror_state(a["ode"]), b["ode"], rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(a["alg"] * [1, -1], b["alg"], rtol=1e-10, atol=1e-9)


def test_inputs_and_outputs_are_named(hmmwv):
    F = two_track_function(hmmwv)
    assert F.name() == "two_track"
    assert F.name_in() == ["x", "z", "u", "road", "p_tire", "p_vehicle"]
    assert F.size1_in("u") == len(CONTROLS) and F.size1_in("x") == len(STATES)
    assert isinstance(two_track_function(hmmwv, "MX"), ca.Function)


def test_two_track_layout_concatenates_road_tire_and_vehicle(hmmwv, vehicle):
    layout = two_track_layout(hmmwv)
    assert layout.group_names == ("road", "tire", "vehicle")
    p = layout.pack({"alpha": 0.1, "beta": 0.0, "mu_left": 1.0, "mu_right": 0.5},
                    tire=hmmwv, vehicle=vehicle)  # fmt: skip
    np.testing.assert_array_equal(layout.part(p, "tire"), tire_vector(hmmwv))
    np.testing.assert_array_equal(layout.part(p, "vehicle"), vehicle_vector(vehicle))


def test_bad_options_are_refused_by_name(hmmwv):
    from tmeasy_sym.errors import ParameterError
    from tmeasy_sym.sim.vehicle_simulation import VehiclePhase, VehicleScenario

    with pytest.raises(ParameterError, match="brake"):
        two_track_function(hmmwv, brake="disc")
    with pytest.raises(ParameterError, match="load_transfer"):
        two_track_function(hmmwv, load_transfer="static")
    phase = VehiclePhase(label="p", duration=1.0)
    with pytest.raises(ParameterError, match="k_x"):
        VehicleScenario(name="s", phases=(phase,), x0=(0.0,) * len(STATES), control={"k_x": 1.0})
    with pytest.raises(ParameterError, match="x0"):
        VehicleScenario(name="s", phases=(phase,), x0=(0.0,) * 4)
    with pytest.raises(ParameterError, match="duration"):
        VehiclePhase(label="p", duration=0.0)
