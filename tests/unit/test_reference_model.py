"""The tire model against the independent reference (tests/reference.py).

Every expectation comes from the equations of the model contract, evaluated
in plain floats by ``tests.reference``, or from a hand computation typed in
with its source; the package is only the subject under test.  Each family is
run on the paper's isotropic tire and on an anisotropic, load-dependent one
(Chrono's HMMWV values, hx != 1).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from tests import reference as ref
from tmeasy_sym.model.characteristic import force, global_derivative
from tmeasy_sym.model.functions import steady_force_function, tire_function, tire_vector
from tmeasy_sym.model.load import force_like, slip_like
from tmeasy_sym.model.smooth import SMOOTH_ABS_MAX_ERROR

TIRES = ["paper", "aniso"]


@pytest.fixture
def either(request, tire, aniso_tire):
    return tire if request.param == "paper" else aniso_tire


# --- section 2: the characteristic ---------------------------------------------------


def test_characteristic_hand_values():
    # Paper tire (dF0, FM, sM, FS, sS) = (1e5, 3200, 0.1, 3100, 0.4), by hand:
    # s = 0.05: sigma = 0.5, dF0*sM/FM = 3.125, denominator 1 + 0.5*1.625 = 1.8125,
    #   F = 1e5*0.05/1.8125 = 2758.6206896551726 N;
    # s = 0.25 (cubic): tau = 0.5, F = 3200 - 100*0.25*2 = 3150 N.
    p = (100_000.0, 3200.0, 0.1, 3100.0, 0.4)
    assert float(force(0.05, *p)) == pytest.approx(2758.6206896551726, rel=1e-14)
    assert float(force(-0.05, *p)) == pytest.approx(-2758.6206896551726, rel=1e-14)
    assert float(force(0.25, *p)) == pytest.approx(3150.0, rel=1e-14)
    assert float(global_derivative(0.25, *p)) == pytest.approx(3150.0 / 0.25, rel=1e-14)
    assert float(force(0.7, *p)) == pytest.approx(3100.0, rel=1e-14)


@pytest.mark.parametrize("shape", ["cubic", "parabolic"])
@pytest.mark.parametrize("axis", ["x", "y"])
@pytest.mark.parametrize("q", [0.5, 1.0, 1.5, 2.0])
def test_characteristic_matches_the_reference(aniso_tire, shape, axis, q):
    char = ref.pure_characteristic(aniso_tire, axis, q * aniso_tire.FzN)
    for s in np.linspace(0.0, 1.5 * char[4], 37):
        expected = ref.characteristic(s, *char, shape=shape)
        assert float(force(s, *char, shape=shape)) == pytest.approx(expected, rel=1e-12)
        assert float(global_derivative(s, *char, shape=shape)) == pytest.approx(
            ref.global_derivative(s, *char, shape=shape), rel=1e-12
        )


# --- section 3: load dependence ------------------------------------------------------


def test_load_law_hand_values():
    # HMMWV FxM: Y1 = 7575.3614, Y2 = 12808.276 (Y2/2 = 6404.138), by hand:
    # q = 0.5: 0.5*(15150.7228 - 6404.138 - 1171.2234*0.5) = 4080.48655
    # q = 1.5: 1.5*(8746.5848 - 1756.8351) = 10484.62455
    # q = 3.0: 3.0*(8746.5848 - 3513.6702) = 15698.7438
    for q, expected in ((0.5, 4080.48655), (1.0, 7575.3614), (1.5, 10484.62455)):
        assert float(force_like(7575.3614, 12808.276, q)) == pytest.approx(expected, rel=1e-12)
    assert float(force_like(7575.3614, 12808.276, 3.0)) == pytest.approx(15698.7438, rel=1e-12)
    # sxM: 0.12 at FzN, 0.15 at 2*FzN -> 0.105 at q = 0.5, 0.18 at q = 3
    assert float(slip_like(0.12, 0.15, 0.5)) == pytest.approx(0.105, rel=1e-14)
    assert float(slip_like(0.12, 0.15, 3.0)) == pytest.approx(0.18, rel=1e-14)


@pytest.mark.parametrize("q", [0.5, 1.5, 3.0])
def test_forces_between_and_beyond_the_two_loads(aniso_tire, q):
    """A load law exact at FzN and 2*FzN but wrong in between fails here."""
    tire = aniso_tire
    Fz = q * tire.FzN
    F = steady_force_function(tire)
    p = tire_vector(tire)
    for sxN, syN in ((0.03, 0.0), (0.0, -0.08), (0.4, 0.2), (-1.2, 0.5)):
        Fx, Fy = (float(v) for v in F(sxN, syN, Fz, p))
        ex, ey = ref.steady_forces(tire, sxN, syN, Fz)
        scale = max(abs(ex), abs(ey))
        assert Fx == pytest.approx(ex, rel=1e-12, abs=1e-12 * scale)
        assert Fy == pytest.approx(ey, rel=1e-12, abs=1e-12 * scale)


# --- section 4: normalization and combined slip ---------------------------------------


def test_hmmwv_normalizing_factor_hand_value(aniso_tire):
    # At FzN: sxM/(sxM + syM) = 0.12/0.50786 = 0.2362856;
    # FxM/dFx0 = 0.05001979, FyM/dFy0 = 0.12988063 -> ratio 0.27804153; hx = 0.5143271
    hx, hy = ref.hx_hy(aniso_tire, aniso_tire.FzN)
    assert hx == pytest.approx(0.5143271, rel=1e-6)
    assert hx + hy == pytest.approx(2.0, rel=1e-15)


def test_chrono_repair_raises_dF0_to_two_FM_over_sM(tire):
    """repair="chrono": dF0 = max(dF0, 2*FM/sM); the paper tire with dFx0 = 50 kN
    gets 2*3200/0.1 = 64 kN, so F(0.02) = 64000*0.02/(1 + 0.2*(0.2 + 2 - 2)) = 1230.769 N."""
    weak = replace(tire, dFx0=50_000.0, repair="chrono")
    Fx, _ = (float(v) for v in steady_force_function(weak)(0.02, 0.0, weak.FzN, tire_vector(weak)))
    assert Fx == pytest.approx(64_000.0 * 0.02 / 1.04, rel=1e-12)


# Pure slip and the regularization bound: tests/unit/test_combined.py (on the reference).


# --- section 5: first-order dynamics ---------------------------------------------------

ROLLING = [
    # vx, vy, Omega, xe, ye
    (20.0, 0.0, 60.0, 0.002, 0.0),
    (20.0, 1.0, 70.0, -0.01, 0.004),
    (5.0, -0.5, 18.0, 0.0, -0.003),
    (-3.0, 0.2, -9.0, 0.001, 0.001),
    (0.4, 0.0, 2.0, -0.003, 0.0),
]


@pytest.mark.parametrize("either", TIRES, indirect=True)
@pytest.mark.parametrize("state", ROLLING)
def test_rolling_rates_match_eq_20_by_hand(either, state):
    """dxe/dt, Fx, sxN at rolling states (|rD*Omega| >= eps_v): eqs. 19-21
    with vTx = rD*|Omega|*hx + vN, so dropping hx fails for the aniso tire."""
    tire, rD, Fz = either, 0.45, 1.3 * either.FzN
    vx, vy, Omega, xe, ye = state
    out = tire_function(tire)(
        vx=vx, vy=vy, Omega=Omega, Fz=Fz, xe=xe, ye=ye, rD=rD, p=tire_vector(tire)
    )
    e = ref.tire_rates(tire, vx, vy, Omega, Fz, xe, ye, rD)
    for name in ("sxN", "syN", "dxe", "dye", "Fx", "Fy"):
        expected = getattr(e, name)
        assert float(out[name]) == pytest.approx(expected, rel=1e-11, abs=1e-13), name


def test_transport_velocity_uses_hx(aniso_tire):
    """sxN = -(vx - rD*Omega)/(rD*|Omega|*hx + vN) with hx = 0.5143271 typed in
    (hand value above, at FzN): with hx = 1 sxN would be about half as large."""
    tire = aniso_tire
    rD, Omega, vx = 0.45, 40.0, 17.0
    out = tire_function(tire)(
        vx=vx, vy=0.0, Omega=Omega, Fz=tire.FzN, xe=0.0, ye=0.0, rD=rD, p=tire_vector(tire)
    )
    expected = -(vx - rD * Omega) / (rD * Omega * 0.5143271 + tire.vN)
    assert float(out["sxN"]) == pytest.approx(expected, rel=1e-6)


@pytest.mark.parametrize("either", TIRES, indirect=True)
def test_stand_still_limit_of_the_deflection_rate(either):
    """At rest (vx = vy = Omega = 0): s = 0, f = dF0, vTx = vN, so eq. 20 gives
    (vN*dx + dF0)*dxe = -vN*cx*xe, and Fx = cx*xe + dx*dxe."""
    tire, xe, ye = either, 0.004, -0.002
    out = tire_function(tire)(
        vx=0.0, vy=0.0, Omega=0.0, Fz=tire.FzN, xe=xe, ye=ye, rD=0.3, p=tire_vector(tire)
    )
    if tire.has_axis("y"):
        hx, hy = ref.hx_hy(tire, tire.FzN)
        # direction weights 1/2, 1/2 at s = 0 (smooth.direction_weights, wx0 = 0.5)
        dF0 = np.sqrt(0.5 * (tire.dFx0 * hx) ** 2 + 0.5 * (tire.dFy0 * hy) ** 2)
    else:
        dF0 = tire.dFx0
    dxe = -tire.cx * xe * tire.vN / (tire.vN * tire.dx + dF0)
    dye = -tire.cy * ye * tire.vN / (tire.vN * tire.dy + dF0)
    assert float(out["dxe"]) == pytest.approx(dxe, rel=1e-12)
    assert float(out["dye"]) == pytest.approx(dye, rel=1e-12)
    assert float(out["Fx"]) == pytest.approx(tire.cx * xe + tire.dx * dxe, rel=1e-12)
    assert float(out["sxN"]) == 0.0
    assert float(out["s"]) == 0.0


@pytest.mark.parametrize("either", TIRES, indirect=True)
def test_locked_wheel_limit(either):
    """Omega = 0, vx != 0: vTx = vN, sxN = -vx/vN; rates from eq. 20 at f(|sxN|)."""
    tire, vx, xe = either, 2.0, -0.003
    out = tire_function(tire)(
        vx=vx, vy=0.0, Omega=0.0, Fz=tire.FzN, xe=xe, ye=0.0, rD=0.3, p=tire_vector(tire)
    )
    assert float(out["sxN"]) == pytest.approx(-vx / tire.vN, rel=1e-14)
    _, f = ref.combined_f(tire, -vx / tire.vN, 0.0, tire.FzN)
    dxe = (-f * vx - tire.vN * tire.cx * xe) / (tire.vN * tire.dx + f)
    assert float(out["dxe"]) == pytest.approx(dxe, rel=1e-12)
    assert float(out["Fx"]) == pytest.approx(tire.cx * xe + tire.dx * dxe, rel=1e-12)


@pytest.mark.parametrize("either", TIRES, indirect=True)
def test_slow_rolling_inside_the_velocity_smoothing(either):
    """|rD*Omega| < eps_v: vTx lies between vN + hx*(r - 0.1412*eps_v) and
    vN + hx*r (smooth.py bound), so sxN lies between the two exact values."""
    tire, rD = either, 0.3
    eps = tire.eps_v
    hx, _ = ref.hx_hy(tire, tire.FzN)
    F = tire_function(tire)
    for r_omega in (0.2 * eps, 0.6 * eps, -0.9 * eps):
        vx = r_omega + 0.01
        out = F(
            vx=vx, vy=0.0, Omega=r_omega / rD, Fz=tire.FzN, xe=0, ye=0, rD=rD, p=tire_vector(tire)
        )
        r = abs(r_omega)
        lo = -(vx - r_omega) / (tire.vN + hx * max(r - SMOOTH_ABS_MAX_ERROR * eps, 0.0))
        hi = -(vx - r_omega) / (tire.vN + hx * r)
        assert lo <= float(out["sxN"]) <= hi
