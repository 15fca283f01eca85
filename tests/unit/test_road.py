"""Roads: heights, smoothness at the joints, profiles and the SPEC language."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from tmeasy_sym.errors import ParameterError, ParameterFileError
from tmeasy_sym.road.profile import Profile
from tmeasy_sym.road.spec import parse_road
from tmeasy_sym.road.surfaces import Bump, Plane, Ramp, Sine, Step, smoothstep


def _derivatives(road, y: float = 0.0):
    """h, h', h'' along x as a numeric function."""
    x = ca.SX.sym("x")
    h = road.height(x, y)
    dh = ca.jacobian(h, x)
    return ca.Function("d", [x], [h, dh, ca.jacobian(dh, x)])


def _assert_c2_at(road, x0: float, left: tuple, right: tuple, length: float = 1.0):
    """h, h', h'' just left and right of x0 equal ``left``, ``right``.

    ``length`` is the feature's length scale L: the derivatives are compared
    in units of 1/L and 1/L^2, at 1e-9*L from the joint.
    """
    F = _derivatives(road)
    delta = 1e-9 * length
    scale = np.array([1.0, 1.0 / length, 1.0 / length**2])
    for x, want in ((x0 - delta, left), (x0 + delta, right)):
        got = np.array([float(v) for v in F(x)])
        np.testing.assert_allclose(got / scale, np.array(want) / scale, atol=1e-7)


def test_smoothstep_ends():
    t = ca.SX.sym("t")
    s = smoothstep(t)
    F = ca.Function("s", [t], [s, ca.jacobian(s, t), ca.hessian(s, t)[0]])
    for t0, value in ((0.0, 0.0), (1.0, 1.0)):
        assert [float(v) for v in F(t0)] == pytest.approx([value, 0.0, 0.0], abs=1e-12)
    assert float(F(0.5)[1]) == pytest.approx(15 / 8)


def test_step_is_a_c2_ramp():
    step = Step(height_m=0.05, position=2.0)
    _assert_c2_at(step, 2.0 - 5e-4, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 1e-3)
    _assert_c2_at(step, 2.0 + 5e-4, (0.05, 0.0, 0.0), (0.05, 0.0, 0.0), 1e-3)
    F = _derivatives(step)
    assert float(F(2.0)[0]) == pytest.approx(0.025)
    assert float(F(2.0)[1]) == pytest.approx(15 / 8 * 0.05 / 1e-3)  # the steepest slope


def test_ramp_and_bump_shapes():
    ramp = Ramp(height_m=0.1, length=0.5, start=1.0)
    _assert_c2_at(ramp, 1.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.5)
    _assert_c2_at(ramp, 1.5, (0.1, 0.0, 0.0), (0.1, 0.0, 0.0), 0.5)
    bump = Bump(height_m=0.05, length=0.5, position=10.0)
    for edge in (9.75, 10.25):
        _assert_c2_at(bump, edge, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.5)
    assert float(bump.height(10.0, 3.0)) == pytest.approx(0.05)
    assert float(bump.height(10.125, 0.0)) == pytest.approx(0.05 * 0.25)  # ((1+cos(pi/2))/2)^2
    assert bump.feature_range() == (9.75, 10.25)


def test_plane_and_sine():
    plane = Plane(slope_deg=15.0, cross_slope_deg=-5.0, z0=1.0)
    assert plane.height(2.0, 3.0) == pytest.approx(
        1.0 + 2.0 * math.tan(math.radians(15)) - 3.0 * math.tan(math.radians(5))
    )
    n = plane.base_normal()
    assert np.linalg.norm(n) == pytest.approx(1.0) and n[2] > 0
    wave = Sine(amplitude=0.02, wavelength=1.5, heading_deg=90.0)
    assert float(wave.height(0.3, 0.375)) == pytest.approx(0.02)  # crest at y = wavelength/4
    assert float(wave.height(0.7, 0.0)) == pytest.approx(0.0, abs=1e-15)


def test_sum_of_roads():
    road = Plane(slope_deg=15.0) + Bump(height_m=0.02, length=1.0, position=25.0)
    x = 25.0
    assert float(road.height(x, 0.0)) == pytest.approx(x * math.tan(math.radians(15)) + 0.02)
    assert road.base_slope_deg == 15.0
    assert road.base_height(x, 0.0) == pytest.approx(x * math.tan(math.radians(15)))
    assert road.feature_range() == (24.5, 25.5)
    two = Plane(slope_deg=10.0) + Plane(slope_deg=5.0)
    t = math.tan(math.radians(10)) + math.tan(math.radians(5))
    assert two.base_slope_deg == pytest.approx(math.degrees(math.atan(t)))


def test_profile_interpolates_and_fades(tmp_path):
    x = np.linspace(0.0, 5.0, 26)
    z = 0.01 * np.sin(2.0 * x)
    path = tmp_path / "profile.csv"
    rows = "".join(f"{a}, {b}\n" for a, b in zip(x, z, strict=True))
    path.write_text("x [m], z [m]\n# measured\n" + rows)
    road = parse_road(f"points:{path}")
    assert isinstance(road, Profile) and road.name == "profile.csv"
    F = _derivatives(road)
    inner = x[(x > 0.2 + 1e-9) & (x < 4.8 - 1e-9)]
    np.testing.assert_allclose([float(F(a)[0]) for a in inner], z[np.isin(x, inner)], atol=1e-12)
    for end, value in ((0.0, z[0]), (5.0, z[-1])):
        _assert_c2_at(road, end, (value, 0.0, 0.0), (value, 0.0, 0.0), 0.2)
    assert float(F(-3.0)[0]) == z[0] and float(F(9.0)[0]) == pytest.approx(z[-1])


@pytest.mark.parametrize(
    "spec, kind",
    [("flat", Plane), ("slope:15", Plane), ("slope:5,-2", Plane), ("ramp:0.1,0.5@1", Ramp),
     ("step:0.05@2.0", Step), ("step:0.05,0.002@2.0", Step), ("bump:0.05,0.5@10", Bump),
     ("sine:0.02,1.5", Sine), ("sine:0.01,2,90,45", Sine)],
)  # fmt: skip
def test_spec_terms(spec, kind):
    assert isinstance(parse_road(spec), kind)


def test_spec_values():
    road = parse_road(" slope:15 + step:0.05,0.002@2.0 ")
    plane, step = road.parts
    assert plane.slope_deg == 15.0
    assert (step.height_m, step.width, step.position) == (0.05, 0.002, 2.0)


@pytest.mark.parametrize(
    "spec, words",
    [
        ("foo", "unknown road 'foo'; known: flat, slope"),
        ("step:0.05", "needs '@POSITION'; form: step:HEIGHT[,WIDTH]@X"),
        ("slope:3@4", "takes no '@POSITION'"),
        ("step:a@2", "'a' is not a number"),
        ("bump:0.1@2", "takes 2 values; form: bump:HEIGHT,LENGTH@X"),
        ("flat:3", "'flat' takes no values"),
        ("slope:95", "slope_deg = 95.0: must satisfy |value| < 90"),
        ("step:0@1", "height_m = 0.0: must be nonzero"),
        ("sine:0.1,-1", "wavelength = -1.0: must be > 0"),
        ("slope:1+", "has an empty term"),
        ("", "must be a non-empty road spec"),
        ("step:0.05@nan", "'nan' is not finite"),
    ],
)
def test_bad_specs_name_the_rule(spec, words):
    with pytest.raises(ParameterError) as err:
        parse_road(spec)
    assert words in str(err.value)


def test_bad_profiles(tmp_path):
    with pytest.raises(ParameterFileError, match="road profile file not found"):
        parse_road(f"points:{tmp_path / 'missing.csv'}")
    bad = tmp_path / "bad.csv"
    bad.write_text("0, 0\n1, 0\n1, 0.1\n2, 0\n3, 0\n")
    with pytest.raises(ParameterError, match=r"x\[2\] = 1.0: stations must increase strictly"):
        parse_road(f"points:{bad}")
    bad.write_text("0, 0\n1, 0, 3\n")
    with pytest.raises(ParameterError, match=r"bad\.csv line 2"):
        parse_road(f"points:{bad}")
    with pytest.raises(ParameterError, match="at least 4 points"):
        Profile(x=(0.0, 1.0, 2.0), z=(0.0, 0.0, 0.0))
