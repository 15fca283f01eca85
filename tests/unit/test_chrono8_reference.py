"""Hand computations for the Chrono 8 transcription (tests/chrono8_reference.py).

Values by hand from the formulas quoted in the docstrings there.
"""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import pytest

from tests import chrono8_reference as ref


def test_trail_by_hand():
    trail = (0.17, 0.2, 0.6)  # nL0, sy0, syE: w = 1/3
    assert ref.normalized_trail(0.0, *trail) == pytest.approx(0.17)
    # sy = 0.1: u = 1/2, (2/3)*0.17*(1/2) + (1/3)*0.17*(1 - 2*(1/4)) = 0.085
    assert ref.normalized_trail(0.1, *trail) == pytest.approx(0.085, rel=1e-14)
    assert ref.normalized_trail(-0.1, *trail) == pytest.approx(0.085, rel=1e-14)  # even
    # sy = 0.4: u = (0.6 - 0.4)/0.4 = 1/2, -0.17*(2/3)*(0.2/0.2)*(1/4) = -0.0283333
    assert ref.normalized_trail(0.4, *trail) == pytest.approx(-0.17 / 6, rel=1e-14)
    for sy in (0.2, 0.6, 0.9):  # zero at sy0, at syE and beyond
        assert ref.normalized_trail(sy, *trail) == pytest.approx(0.0, abs=1e-15)
    # syE below sy0 is raised to sy0: one piece, w = 1, the cubic 1 - (3 - 2u)u^2
    assert ref.normalized_trail(0.1, 0.17, 0.2, 0.1) == pytest.approx(0.17 * 0.5, rel=1e-14)
    # Mz = -L*(n/L)*Fy, L = 2*sqrt(r0*depth) = 2*sqrt(0.45*0.02) = 0.18973666
    Mz = ref.aligning_torque(1000.0, 0.1, 0.02, 0.45, trail)
    assert Mz == pytest.approx(-2 * (0.45 * 0.02) ** 0.5 * 0.085 * 1000.0, rel=1e-14)


def test_radius_weight_by_hand():
    # (0.375, 0.75): Fcrit = FzN*(0.75 - 0.75 + 1)/(2*0.375) = 4/3 FzN, weight 0.5 above
    FzN = 8000.0
    assert ref.radius_weight(0.5 * FzN, FzN, 0.375, 0.75) == pytest.approx(0.1875)
    assert ref.radius_weight(FzN, FzN, 0.375, 0.75) == pytest.approx(0.375)
    assert ref.radius_weight(4 / 3 * FzN, FzN, 0.375, 0.75) == pytest.approx(0.5)
    assert ref.radius_weight(3 * FzN, FzN, 0.375, 0.75) == pytest.approx(0.5)
    assert ref.radius_weight(3 * FzN, FzN, 0.4, 0.4) == 0.4
    # R_eff = lambda*r0 + (1 - lambda)*(r0 - depth) = 0.45 - 0.625*0.02 at FzN
    assert ref.rolling_radius(FzN, 0.02, 0.45, FzN, 0.375, 0.75) == pytest.approx(0.4375)


def test_combined_characteristic_by_hand():
    dF0, sM, FM, sS, FS = 1e5, 0.1, 3200.0, 0.4, 3100.0
    assert ref.tmxy_combined(sM, dF0, sM, FM, sS, FS)[0] == pytest.approx(FM, rel=1e-15)
    assert ref.tmxy_combined(sS, dF0, sM, FM, sS, FS)[0] == pytest.approx(FS, rel=1e-12)
    assert ref.tmxy_combined(1.0, dF0, sM, FM, sS, FS) == (FS, FS)
    assert ref.tmxy_combined(0.0, dF0, sM, FM, sS, FS)[1] == dF0  # the limit F/s
    # the repair: dF0 = 1e4 < 2*FM/sM = 64000 is raised to 64000
    assert ref.tmxy_combined(0.0, 1e4, sM, FM, sS, FS)[1] == pytest.approx(64000.0)


def test_sine_step_by_hand():
    assert ref.sine_step(0.0, 0.125, 0.0, 0.5, 1.0) == 0.0
    assert ref.sine_step(0.3125, 0.125, 0.0, 0.5, 1.0) == pytest.approx(0.5)  # midpoint
    assert ref.sine_step(2.0, 0.125, 0.0, 0.5, 1.0) == 1.0


def test_spring_by_hand():
    # cz1 = 400 kN/m, cz2 = 460 kN/m, pn = 8 kN: a1 = sqrt(2*400^2 - 460^2) = 333.766 kN/m,
    # a2 = (460^2 - 400^2)/(4*8) = 1612.5 kN/m^2; Chrono: Fn = 1000*(a1 + 2*a2*d)*d
    tire = SimpleNamespace(cz1=400e3, cz2=460e3, FzN=8000.0)
    a1, a2 = ref.spring_coefficients(tire)
    assert (a1, a2) == pytest.approx((math.sqrt(2 * 400**2 - 460**2), 1612.5), rel=1e-14)
    d = 0.02
    expected = 1000 * (a1 + 2 * 1612.5 * d) * d
    assert ref.spring_force(tire, d) == pytest.approx(expected, rel=1e-14)
    assert ref.vertical_stiffness(tire, d) == pytest.approx(1000 * (a1 + 64.5), rel=1e-14)
    assert ref.depth_at(tire, expected) == pytest.approx(d, rel=1e-13)


def test_low_speed_force_by_hand():
    assert ref.low_speed_force(5000.0, 0.3, 4000.0) == 4000.0  # clamped below 1 m/s
    assert ref.low_speed_force(-5000.0, -0.9, 4000.0) == -4000.0
    assert ref.low_speed_force(5000.0, 1.6, 4000.0) == 5000.0  # free above 1.5 m/s
    assert ref.low_speed_force(3000.0, 0.2, 4000.0) == 3000.0  # inside the limits
    # midway (|vs| = 1.25): the sine step is 1/2, the mean of 4000 and 5000
    assert ref.low_speed_force(5000.0, 1.25, 4000.0) == pytest.approx(4500.0, rel=1e-14)
    tire = SimpleNamespace(mu=0.4, mu0=0.8, FxM=7.0, FxM_2=12.0, FyM=6.0, FyM_2=11.0)
    assert ref.struct_limits(tire) == pytest.approx((6.0, 5.5), rel=1e-15)


def test_steady_state_is_settled():
    """steady_applied's deflections and bore torque are at rest: zero rates."""
    from tmeasy_sym.params.tires import load_tire

    tire = dataclasses.replace(load_tire("hmmwv"), vN=0.01)
    r = ref.steady_applied(tire, 0.05, -0.04, 1.3 * tire.FzN, math.radians(3), 2.0)
    assert abs(r.dxe) < 1e-15 and abs(r.dye) < 1e-15 and abs(r.dMb) < 1e-9
    # Mz = trail part + bore torque; the bore torque of a forward-rolling wheel at
    # positive camber turns against it (sb < 0, Mb < 0)
    assert r.sb < 0 and r.Mb < 0
