"""The exact form (eps_v = eps_s = 0): finite values and Jacobians where the slip
direction is undefined, for a lateral, load-dependent tire."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from tests.conftest import hmmwv_like_tire, jacobian_function
from tmeasy_sym.model.functions import (
    car_vector,
    quarter_car_function,
    steady_force_function,
    tire_function,
    tire_vector,
)
from tmeasy_sym.model.smooth import direction_weights, smooth_norm
from tmeasy_sym.params.sets import paper_quarter_car

TIRE_ARGS = ["vx", "vy", "Omega", "Fz", "xe", "ye", "rD", "p"]


@pytest.fixture(params=["cubic", "parabolic"])
def exact(request):
    return hmmwv_like_tire(eps_v=0.0, eps_s=0.0, shape=request.param)


def _tire_point(tire, vx, Omega):
    return {
        "vx": vx,
        "vy": 0.0,
        "Omega": Omega,
        "Fz": tire.FzN,
        "xe": 0.0,
        "ye": 0.0,
        "rD": 0.45,
        "p": tire_vector(tire),
    }


@pytest.mark.parametrize(
    ("vx", "Omega"), [(10.0, 10.0 / 0.45), (0.0, 0.0)], ids=["free rolling", "stand-still"]
)
def test_tire_values_and_jacobian_are_finite(exact, vx, Omega):
    point = _tire_point(exact, vx, Omega)
    J = jacobian_function(tire_function(exact), TIRE_ARGS, TIRE_ARGS)
    out = J(**point)
    y, jac = np.array(out["y"]), np.array(out["J"])
    assert np.all(np.isfinite(y)) and np.all(np.isfinite(jac))
    # zero slip and zero deflection: no force (eq. 6)
    F = tire_function(exact)(**point)
    assert float(F["Fx"]) == 0.0 and float(F["Fy"]) == 0.0


def test_the_force_has_the_pure_slope_in_each_axis_at_zero_slip(exact):
    # dFx/dsxN at (0, 0) is q*f(0) with f(0) = dF0 of the direction's characteristic;
    # along sxN alone the direction is x for any sxN != 0, so the one-sided slope is
    # hx*dFx0 (hx*dFx0 is the combined slope in x: section 4, comb(dFx0*hx, .) at cos = 1).
    F = steady_force_function(exact)
    sx, sy = ca.MX.sym("sx"), ca.MX.sym("sy")
    Fx, Fy = F(sx, sy, exact.FzN, tire_vector(exact))
    slope = ca.Function("d", [sx, sy], [ca.jacobian(ca.vertcat(Fx, Fy), ca.vertcat(sx, sy))])
    at_origin = np.array(slope(0.0, 0.0))
    assert np.all(np.isfinite(at_origin))
    dFx0, FxM, sxM = exact.dFx0, exact.FxM, exact.sxM
    dFy0, FyM, syM = exact.dFy0, exact.FyM, exact.syM
    rx, ry = FxM / dFx0, FyM / dFy0
    hx = sxM / (sxM + syM) + rx / (rx + ry)
    tiny = 1e-9
    assert np.array(slope(tiny, 0.0))[0, 0] == pytest.approx(hx * dFx0, rel=1e-6)


def test_quarter_car_is_finite_at_stand_still_and_free_rolling():
    tire, car = hmmwv_like_tire(eps_v=0.0, eps_s=0.0), paper_quarter_car()
    F = quarter_car_function(tire)
    state = ca.MX.sym("state", 4)
    out = F(state, 0.0, 500.0, 0.1, tire_vector(tire), car_vector(car))
    J = ca.Function("J", [state], [out[0], ca.jacobian(out[0], state)])
    for x in ([0.0, 0.0, 0.0, 0.0], [0.0, 10.0, 10.0 / car.r, 0.0]):
        ode, jac = (np.array(v) for v in J(x))
        assert np.all(np.isfinite(ode)) and np.all(np.isfinite(jac))


def test_direction_weights_and_norm_at_the_origin():
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    c2, s2 = direction_weights(x, y, 0.0)
    r = smooth_norm(x, y, 0.0)
    f = ca.Function("f", [x, y], [c2, s2, r, ca.jacobian(ca.vertcat(c2, s2, r), ca.vertcat(x, y))])
    c, s, n, jac = (np.array(v) for v in f(0.0, 0.0))
    assert (c.item(), s.item(), n.item()) == (0.5, 0.5, 0.0)  # the 45-degree blend
    assert np.all(np.isfinite(jac))
    c, s, n, _ = (np.array(v) for v in f(3.0, 4.0))  # exact away from the origin
    assert c.item() == pytest.approx(9 / 25, rel=1e-15) and s.item() == pytest.approx(16 / 25)
    assert n.item() == 5.0
