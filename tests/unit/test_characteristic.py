"""Properties of the steady-state characteristic (docs/model/characteristic.md)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from tmeasy_sym.errors import ParameterError
from tmeasy_sym.model.characteristic import force, global_derivative

#: (dF0, FM, sM, FS, sS): the paper's tire, Chrono's HMMWV at FzN, a steep one,
#: and one whose parabolas join beyond sS (the parabolic shape falls back to cubic).
SETS = [
    (100_000.0, 3200.0, 0.1, 3100.0, 0.4),
    (151447.29, 7575.3614, 0.12, 4657.9208, 0.9),
    (50931.693, 6615.0404, 0.38786, 6091.5092, 0.82534),
    (400_000.0, 3000.0, 0.05, 1000.0, 0.08),
]


def functions(params, shape):
    s = ca.SX.sym("s")
    F = force(s, *params, shape=shape)
    return (
        ca.Function("F", [s], [F]),
        ca.Function("dF", [s], [ca.jacobian(F, s)]),
        ca.Function("f", [s], [global_derivative(s, *params, shape=shape)]),
    )


@pytest.mark.parametrize("params", SETS)
def test_characteristic_points(params, shape):
    dF0, FM, sM, FS, sS = params
    F, dF, f = functions(params, shape)
    assert float(F(0.0)) == 0.0
    assert float(dF(0.0)) == pytest.approx(dF0, rel=1e-14)
    assert float(f(0.0)) == pytest.approx(dF0, rel=1e-14)
    assert float(F(sM)) == pytest.approx(FM, rel=1e-13)
    assert abs(float(dF(sM))) < 1e-9 * dF0
    assert float(F(sS)) == pytest.approx(FS, rel=1e-13)
    assert float(F(3 * sS)) == pytest.approx(FS, rel=1e-13)
    assert float(dF(2 * sS)) == 0.0


@pytest.mark.parametrize("params", SETS)
def test_characteristic_is_c1_and_odd(params, shape):
    dF0, FM, sM, FS, sS = params
    F, dF, _ = functions(params, shape)
    a = FM * FM / (dF0 * sM**3)
    joints = [sM, sS, sM + (FM - FS) / (a * (sS - sM))]
    h = 1e-7 * sS
    for s in joints:
        left, right = float(F(s - h)), float(F(s + h))
        assert abs(left - right) < 1e-5 * FM  # continuous
        assert float(dF(s - h)) == pytest.approx(float(dF(s + h)), abs=1e-4 * dF0)
    s = np.linspace(-2 * sS, 2 * sS, 401)
    values = np.array(F.map(s.size)(s)).ravel()
    np.testing.assert_allclose(values, -values[::-1], rtol=0, atol=1e-12 * FM)


@pytest.mark.parametrize("params", SETS)
def test_global_derivative_is_non_increasing(params, shape):
    _, _, f = functions(params, shape)
    s = np.linspace(0.0, 3 * params[4], 3001)
    values = np.array(f.map(s.size)(s)).ravel()
    assert np.all(np.isfinite(values))
    assert np.all(np.diff(values) <= 1e-9 * params[0])


def test_cubic_middle_segment_matches_hand_computed_value():
    # tau = 0.5 between sM = 0.1 and sS = 0.4: F = FM - (FM - FS)*0.25*2
    F, _, _ = functions(SETS[0], "cubic")
    assert float(F(0.25)) == pytest.approx(3200.0 - 100.0 * 0.5, rel=1e-15)


def test_parabolic_segments_match_hand_computed_value():
    dF0, FM, sM, FS, sS = SETS[0]
    a = FM**2 / (dF0 * sM**3)  # 102400 N
    s_star = sM + (FM - FS) / (a * (sS - sM))
    F, _, _ = functions(SETS[0], "parabolic")
    s = 0.5 * (sM + s_star)
    assert float(F(s)) == pytest.approx(FM - a * (s - sM) ** 2, rel=1e-14)
    b = a * (s_star - sM) / (sS - s_star)
    s = 0.5 * (s_star + sS)
    assert float(F(s)) == pytest.approx(FS + b * (sS - s) ** 2, rel=1e-14)


def test_parabolic_falls_back_to_cubic_where_the_join_lies_beyond_sS():
    params = SETS[3]
    dF0, FM, sM, FS, sS = params
    assert sM + (FM - FS) / (FM**2 / (dF0 * sM**3) * (sS - sM)) > sS
    Fp, _, _ = functions(params, "parabolic")
    Fc, _, _ = functions(params, "cubic")
    for s in np.linspace(sM, sS, 7):
        assert float(Fp(s)) == float(Fc(s))


def test_unknown_shape_is_refused():
    with pytest.raises(ParameterError, match="shape = 'spline': must be one of cubic, parabolic"):
        global_derivative(0.1, *SETS[0], shape="spline")
