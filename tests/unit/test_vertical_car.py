"""The vertical quarter car's right-hand side by value, from its docstring's equations.

Expected values are hand computations (typed in with their arithmetic) or the
independent reference of tests/reference.py, never the package itself.
"""

from __future__ import annotations

import math

import pytest

from tests import reference as ref
from tmeasy_sym.model.vertical_car import load_proportional, vertical_car_rhs
from tmeasy_sym.params.layout import ParameterValues, TireValues
from tmeasy_sym.params.sets.rill_hirschberg_2009_vertical import car as vertical_car
from tmeasy_sym.params.sets.rill_hirschberg_2009_vertical import tire as vertical_tire
from tmeasy_sym.road.surfaces import Plane

ALPHA = math.radians(15.0)
#: Wheel centre height above the base plane at rest: the vertical set's loaded
#: radius, 0.3 m (its cz1 is chosen so that FzN = m g cos(15 deg) deflects r0 - 0.3).
REST = 0.3
#: x, v, Omega, xe, zC, vzC, zW, vzW: braking at 10 % slip, chassis 1 cm above the
#: rest height and sinking, wheel 4 mm above it and rising.
STATE = [3.0, 8.0, 8.0 / 0.3 * 0.9, -0.003, REST + 0.01, -0.2, REST + 0.004, 0.3]
AT_REST = [0.0, 0.0, 0.0, 0.0, REST, 0.0, REST, 0.0]


def _rhs(tire, state, TD=50.0, TBmax=800.0):
    out = vertical_car_rhs(
        Plane(slope_deg=15.0),
        TireValues.numeric(tire),
        ParameterValues.numeric(vertical_car()),
        state,
        TD,
        TBmax,
        ALPHA,
    )
    return {k: [float(v) for v in (out[k].full().ravel() if hasattr(out[k], "full") else [out[k]])]
            for k in out}  # fmt: skip


def _tires(aniso_tire):
    return {"vertical": load_proportional(vertical_tire()), "aniso": aniso_tire}


def test_suspension_force_by_hand():
    # Fs = cS (zW - zC) + mC g + dS (vzW - vzC) = 20000*(-0.006) + 360*9.81 + 1500*0.5
    #    = -120 + 3531.6 + 750 = 4161.6 N
    out = _rhs(load_proportional(vertical_tire()), STATE)
    assert out["Fs"][0] == pytest.approx(4161.6, rel=1e-12)


def test_at_the_design_position_the_load_is_the_rigid_cars():
    """zC = zW = the loaded radius at rest on the plane: Fz = (mC + mW) g cos(alpha)
    (the docstring's rigid-car load), Fs = mC g, rS = 0.3 m."""
    car = vertical_car()
    out = _rhs(load_proportional(vertical_tire()), AT_REST, TD=0.0, TBmax=0.0)
    assert out["rS"][0] == pytest.approx(REST, abs=1e-9)
    # 400 * 9.81 * cos(15 deg) = 3790.29 N; Fs = 360 * 9.81 = 3531.6 N
    assert out["Fz"][0] == pytest.approx(400 * 9.81 * math.cos(ALPHA), rel=1e-9)
    assert out["Fs"][0] == pytest.approx(3531.6, rel=1e-14)
    # the spring carries mC g, not its normal part mC g cos(alpha): the chassis is pushed
    # up by g (1 - cos) = 0.3343 m/s^2, the wheel down by mC g (1 - cos)/mW = 3.008 m/s^2
    ode = out["ode"]
    one_minus_cos = 1.0 - math.cos(ALPHA)
    assert ode[5] == pytest.approx(9.81 * one_minus_cos, rel=1e-12)
    assert ode[7] == pytest.approx(-360 * 9.81 * one_minus_cos / 40, rel=1e-8)
    assert ode[1] == pytest.approx(-car.g * math.sin(ALPHA), rel=1e-12)  # Fx = 0 at xe = 0


def test_plane_geometry_of_the_wheel_travel():
    """On the plane the deflection falls by the wheel's rise and its rate is -vzW."""
    tire = load_proportional(vertical_tire())
    rest, moved = _rhs(tire, AT_REST), _rhs(tire, STATE)
    assert moved["dz"][0] == pytest.approx(rest["dz"][0] - 0.004, abs=1e-12)
    assert moved["dz_rate"][0] == pytest.approx(-0.3, abs=1e-12)


@pytest.mark.parametrize("which", ["vertical", "aniso"])
def test_equations_of_motion_by_value(which, aniso_tire):
    """(mC + mW) dv/dt = Fx - m g sin(alpha), mC dvzC/dt = Fs - mC g cos(alpha),
    mW dvzW/dt = Fz - Fs - mW g cos(alpha), Theta dOmega/dt = TD + TB - rS Fx
    (on the plane the track frame is the car's: F.t = Fx, F.n = Fz); Fx, dxe
    and TB from the reference with the load and radii of the contact."""
    tire, car = _tires(aniso_tire)[which], vertical_car()
    TD, TBmax = 50.0, 800.0
    out = _rhs(tire, STATE, TD, TBmax)
    Fz, rS, rD, Fs = out["Fz"][0], out["rS"][0], out["rD"][0], out["Fs"][0]
    _, v, Omega, xe, _, vzC, _, vzW = STATE
    rates = ref.tire_rates(tire, v, 0.0, Omega, Fz, xe, 0.0, rD)
    TB = ref.brake_torque(TD, TBmax, rates.Fx, Omega, rS, car.dN)
    assert out["Fx"][0] == pytest.approx(rates.Fx, rel=1e-10)
    assert out["TB"][0] == pytest.approx(TB, rel=1e-10)
    gn = car.g * math.cos(ALPHA)
    expected = [
        v,
        (rates.Fx - car.m * car.g * math.sin(ALPHA)) / car.m,
        (TD + TB - rS * rates.Fx) / car.Theta,
        rates.dxe,
        vzC,
        Fs / car.chassis_mass - gn,
        vzW,
        (Fz - Fs) / car.wheel_mass - gn,
    ]
    assert out["ode"] == pytest.approx(expected, rel=1e-9, abs=1e-9)
