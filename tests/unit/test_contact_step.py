"""The four-point contact on a step, and Jacobians against finite differences."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from tmeasy_sym.params.sets.rill_hirschberg_2009_vertical import tire as vertical_tire
from tmeasy_sym.road.contact import CONTACT_INPUTS, ContactOptions, contact_function
from tmeasy_sym.road.contact_sweep import contact_sweep, tilt_range
from tmeasy_sym.road.profile import Profile
from tmeasy_sym.road.surfaces import Bump, Plane, Sine, Step

H, XS, W = 0.05, 2.0, 1e-3
STEP = Step(height_m=H, position=XS, width=W)
R0, B, DX, DY, LAMBDA = 0.32, 0.2, 0.058, 0.06, 2.0 / 3.0
CHECKED = ("en", "P", "Q", "camber", "dz", "dz_rate", "vx", "vy", "rD")


@pytest.fixture(scope="module")
def sweep():
    return contact_sweep(Plane() + STEP, vertical_tire(), start=1.8, end=2.2, points=4001)


def test_step_is_smoothed_over_the_point_spacing(sweep):
    dx = sweep["dx [m]"]
    lo, hi = tilt_range(sweep)
    spacing = 0.4 / 4000
    # The normal tilts while Q1 is on top and Q2 is not: |x - XS| < dx + W/2.
    assert hi - lo == pytest.approx(2 * dx, abs=W + 2 * spacing)
    assert 0.5 * (lo + hi) == pytest.approx(XS, abs=spacing)
    angle = sweep["track normal angle [deg]"]
    assert np.max(angle) == pytest.approx(np.degrees(np.arctan(H / (2 * dx))), abs=1e-9)
    assert np.max(sweep["road angle [deg]"]) > 85  # the raw road is (almost) a wall
    # The track plane climbs in stairs as the points cross: Q1; Q3 and Q4; Q2.
    x, plane = sweep["x [m]"], sweep["track plane z [m]"]
    for x_at, level in ((XS - dx / 2, H / 4), (XS + dx / 2, 3 * H / 4), (XS + 2 * dx, H)):
        assert np.interp(x_at, x, plane) == pytest.approx(level, abs=1e-12)
    outside = (x < lo - W) | (x > hi + W)
    np.testing.assert_allclose(sweep["dz [m]"][outside], sweep["raw dz [m]"][outside], atol=1e-12)


def test_contact_point_moves_onto_the_edge(sweep):
    """With the tilted plane, Q lies ahead of the wheel centre (towards the step)."""
    x, Qx = sweep["x [m]"], sweep["Q x [m]"]
    lo, hi = tilt_range(sweep)
    inside = (x > lo + W) & (x < hi - W)
    assert np.all(Qx[inside] - x[inside] > 0.05)


def _points(eyR, dx, dy):
    """x of Q1..Q4 relative to the wheel centre on a flat base (first guess)."""
    up = np.array([0.0, 0.0, 1.0])
    ex = np.cross(eyR, up)
    ex /= np.linalg.norm(ex)
    ey, er = np.cross(up, ex), np.cross(ex, eyR)
    P0 = -R0 * er
    return [
        (P0 + s * d * e)[0] for s, d, e in ((1, dx, ex), (-1, dx, ex), (1, dy, ey), (-1, dy, ey))
    ]


def _pose(rng, *, yaw_deg=5.0, camber_deg=3.0):
    yaw, gamma = np.radians(rng.uniform(-yaw_deg, yaw_deg, size=2) * [1, camber_deg / yaw_deg])
    eyR = np.array([-np.sin(yaw) * np.cos(gamma), np.cos(yaw) * np.cos(gamma), np.sin(gamma)])
    M = np.array([0.0, rng.uniform(-0.5, 0.5), R0 - rng.uniform(0.005, 0.03)])
    return M, eyR, rng.normal(size=3) * 3.0, rng.normal(size=3) * 0.5


def _jacobian_pair(road):
    F = contact_function(road, ContactOptions())
    args = [ca.SX.sym(n, F.size1_in(i)) for i, n in enumerate(CONTACT_INPUTS)]
    z = ca.vertcat(*args[:4])
    out = F(*args)
    outs = ca.vertcat(*(out[F.name_out().index(n)] for n in CHECKED))
    rest = args[4:]
    value = ca.Function("value", [z, *rest], [outs])
    return value, ca.Function("jacobian_of_value", [z, *rest], [ca.jacobian(outs, z)])


def _check_jacobian(road, z0, step):
    value, jac = _jacobian_pair(road)
    rest = (R0, B, DX, DY, LAMBDA)
    J = np.array(jac(z0, *rest))
    assert np.all(np.isfinite(J)) and np.all(np.isfinite(np.array(value(z0, *rest))))
    fd = np.zeros_like(J)
    for k in range(z0.size):
        dz = np.zeros_like(z0)
        dz[k] = step
        fd[:, k] = (np.array(value(z0 + dz, *rest)) - np.array(value(z0 - dz, *rest))).ravel()
    fd /= 2 * step
    scale = np.maximum(np.abs(J).max(axis=1, keepdims=True), 1.0)
    np.testing.assert_allclose(J / scale, fd / scale, rtol=0, atol=2e-6)


SMOOTH_ROADS = {
    "slope+sine": Plane(slope_deg=10.0) + Sine(amplitude=0.02, wavelength=1.3, heading_deg=30),
    "bump": Plane(cross_slope_deg=4.0) + Bump(height_m=0.04, length=0.4, position=0.05),
    "profile": Profile(x=tuple(np.linspace(-2, 2, 41)),
                       z=tuple(0.01 * np.cos(np.linspace(-2, 2, 41) * 3.0))),
}  # fmt: skip


@pytest.mark.parametrize("name", list(SMOOTH_ROADS))
def test_jacobian_on_smooth_roads(name):
    rng = np.random.default_rng(5)
    road = SMOOTH_ROADS[name]
    for _ in range(6):
        M, eyR, vM, omega = _pose(rng)
        M[0] = rng.uniform(-0.3, 0.3)
        M[2] += float(road.height(M[0], M[1]))
        _check_jacobian(road, np.concatenate([M, eyR, vM, omega]), 1e-6)


@pytest.mark.parametrize("which", [0, 1, 2, 3])
def test_jacobian_over_the_step_edge(which):
    """Q1 (front), Q2 (rear), Q3, Q4 (sides) on the ramp of the step."""
    rng = np.random.default_rng(17 + which)
    for _ in range(4):
        M, eyR, vM, omega = _pose(rng)
        offset = _points(eyR, DX, DY)[which]
        M[0] = XS + rng.uniform(-0.4, 0.4) * W - offset
        M[2] += H * (which != 0)
        _check_jacobian(STEP, np.concatenate([M, eyR, vM, omega]), 1e-8)


@pytest.mark.parametrize("edge", [-W / 2, 0.0, W / 2])
def test_finite_at_the_ramp_joints(edge):
    _, jac = _jacobian_pair(STEP)
    eyR = np.array([0.0, 1.0, 0.0])
    for which in range(4):
        M = np.array([0.0, 0.0, R0 - 0.02])
        M[0] = XS + edge - _points(eyR, DX, DY)[which]
        z0 = np.concatenate([M, eyR, [10.0, 0, 0.5], [0, 0.1, 0]])
        assert np.all(np.isfinite(np.array(jac(z0, R0, B, DX, DY, LAMBDA))))


def test_wheel_in_the_air_is_finite():
    value, jac = _jacobian_pair(STEP)
    z0 = np.concatenate([[1.0, 0.0, R0 + 0.1], [0.0, 1.0, 0.0], [5.0, 0, -1.0], [0.0, 0.0, 0.0]])
    out = np.array(value(z0, R0, B, DX, DY, LAMBDA)).ravel()
    assert np.all(np.isfinite(np.array(jac(z0, R0, B, DX, DY, LAMBDA))))
    dz_index = sum(3 if n in ("en", "P", "Q") else 1 for n in CHECKED[: CHECKED.index("dz")])
    assert out[dz_index] == 0.0 and out[dz_index + 1] == 0.0  # no deflection, no rate
