"""Hand computations for the Chrono 8 transcription (tests/chrono8_reference.py).

Values by hand from the formulas quoted in the docstrings there.
"""

from __future__ import annotations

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
