"""Contact geometry on a plane against its closed form, at random wheel poses."""

from __future__ import annotations

import numpy as np
import pytest

from tmeasy_sym.road.contact import ContactOptions, contact_function
from tmeasy_sym.road.surfaces import Plane

R0, WIDTH, DX, DY, LAMBDA = 0.32, 0.2, 0.058, 0.06, 2.0 / 3.0


def _unit(v):
    return v / np.linalg.norm(v)


def closed_form(plane: Plane, M, eyR, vM, omega):
    """Independent numpy geometry of a wheel on a plane (full contact)."""
    a, b = plane.base_gradient()
    n = _unit(np.array([-a, -b, 1.0]))
    sin_g = eyR @ n
    cos_g = np.sqrt(1.0 - sin_g**2)
    ex = _unit(np.cross(eyR, n))
    ey, er = np.cross(n, ex), np.cross(ex, eyR)
    H = n @ (M - np.array([0.0, 0.0, plane.z0]))
    d0 = R0 * cos_g - H
    s_centroid = -sin_g * WIDTH**2 / (12.0 * d0)  # trapezoid centroid along the axis
    T = M - R0 * er + s_centroid * eyR
    Q = T - (n @ (T - np.array([0.0, 0.0, plane.z0]))) * n
    vQ = vM + np.cross(omega, Q - M)
    dsin = np.cross(omega, eyR) @ n
    return {
        "en": n, "ex": ex, "ey": ey, "camber": np.arcsin(sin_g), "P": M - H / cos_g * er,
        "Q": Q, "dz": d0, "d0": d0, "dz_rate": -n @ vM - R0 * sin_g / cos_g * dsin,
        "vx": vQ @ ex, "vy": vQ @ ey, "rS": R0 - d0, "rD": R0 - (1 - LAMBDA) * d0,
        "length": 2 * np.sqrt(R0 * 0.5 * d0),
    }  # fmt: skip


def random_pose(rng, plane: Plane, camber_max_deg: float):
    """Wheel centre, axis and velocities with the whole tread 2 to 40 mm deep."""
    a, b = plane.base_gradient()
    n = _unit(np.array([-a, -b, 1.0]))
    heading = rng.uniform(0, 2 * np.pi)
    axis = np.array([-np.sin(heading), np.cos(heading), 0.0])
    axis = _unit(axis - (axis @ n) * n)  # upright on the plane
    gamma = np.radians(rng.uniform(-camber_max_deg, camber_max_deg))
    eyR = np.cos(gamma) * axis + np.sin(gamma) * n
    edge = 0.5 * WIDTH * abs(np.sin(gamma))
    d0 = edge + rng.uniform(0.002, 0.04)
    x, y = rng.uniform(-50, 50, size=2)
    foot = np.array([x, y, plane.z0 + a * x + b * y])
    M = foot + (R0 * np.cos(gamma) - d0) * n + rng.uniform(-0.05, 0.05) * np.cross(n, axis)
    return M, eyR, rng.normal(size=3) * 5.0, rng.normal(size=3)


PLANES = [
    Plane(),
    Plane(slope_deg=15.0),
    Plane(slope_deg=-8.0, cross_slope_deg=12.0, z0=1.5),
    Plane(slope_deg=25.0, cross_slope_deg=-20.0, z0=-3.0),
]


def _evaluate(plane, M, eyR, vM, omega):
    F = contact_function(plane, ContactOptions())
    values = F(M, eyR, vM, omega, R0, WIDTH, DX, DY, LAMBDA)
    return {k: np.array(v).ravel() for k, v in zip(F.name_out(), values, strict=True)}


@pytest.mark.parametrize("plane", PLANES, ids=lambda p: f"{p.slope_deg},{p.cross_slope_deg}")
@pytest.mark.parametrize("camber_max", [0.0, 10.0])
def test_plane_matches_closed_form(plane, camber_max):
    rng = np.random.default_rng(7)
    keys = ("en", "ex", "ey", "camber", "P", "Q", "dz", "d0", "vx", "vy", "rS", "rD", "length")
    for _ in range(25):
        M, eyR, vM, omega = random_pose(rng, plane, camber_max)
        got, want = _evaluate(plane, M, eyR, vM, omega), closed_form(plane, M, eyR, vM, omega)
        for key in keys:
            np.testing.assert_allclose(got[key], want[key], rtol=0, atol=1e-12, err_msg=key)
        # The rate is a derivative (forward AD against the closed form's chain rule).
        np.testing.assert_allclose(got["dz_rate"], want["dz_rate"], rtol=1e-12, atol=1e-12)


def test_upright_deflection_is_r0_minus_height_along_normal():
    """gamma = 0: dz = r0 - (height of M above the plane along en), P = Q."""
    rng = np.random.default_rng(3)
    plane = PLANES[2]
    for _ in range(25):
        M, eyR, vM, omega = random_pose(rng, plane, 0.0)
        got = _evaluate(plane, M, eyR, vM, omega)
        n = plane.base_normal()
        height = n @ (M - np.array([0.0, 0.0, plane.z0]))
        assert abs(got["camber"][0]) < 1e-12
        np.testing.assert_allclose(got["dz"], R0 - height, rtol=0, atol=1e-12)
        np.testing.assert_allclose(got["Q"], got["P"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(got["Q"], M - (R0 - got["dz"][0]) * n, rtol=0, atol=1e-12)


def test_rolling_wheel_contact_velocity():
    """Carrier at rest in rotation: the contact point moves with the centre."""
    plane = PLANES[1]
    n = plane.base_normal()
    t = np.array([n[2], 0.0, -n[0]])
    M = np.array([3.0, 0.0, float(plane.height(3.0, 0.0))]) + 0.3 * n
    got = _evaluate(plane, M, np.array([0.0, 1.0, 0.0]), 7.0 * t, np.zeros(3))
    np.testing.assert_allclose(got["ex"], t, atol=1e-15)
    np.testing.assert_allclose([got["vx"][0], got["vy"][0]], [7.0, 0.0], atol=1e-13)
    assert got["dz_rate"][0] == pytest.approx(0.0, abs=1e-13)
