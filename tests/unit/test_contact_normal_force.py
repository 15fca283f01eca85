"""Normal force from the deflection (docs/model/contact.md#normal-force)."""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest
from scipy.optimize import brentq

from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.layout import TireValues
from tmeasy_sym.params.sets import paper_tire
from tmeasy_sym.params.sets.rill_hirschberg_2009_vertical import LOADED_RADIUS
from tmeasy_sym.params.sets.rill_hirschberg_2009_vertical import tire as vertical_tire
from tmeasy_sym.road.contact import ContactOptions, point_spacing
from tmeasy_sym.road.normal_force import (
    EPS_FZ,
    nominal_deflection,
    normal_force,
    static_normal_force,
    vertical_coefficients,
)


@pytest.mark.parametrize("c1, c2", [(190e3, 206e3), (250e3, 240e3), (180e3, 180e3)])
def test_tangent_stiffness_at_FzN_and_2FzN(c1, c2):
    """dFzS/d(dz) is c1 where FzS = FzN and c2 where FzS = 2*FzN."""
    tire = dataclasses.replace(vertical_tire(), cz1=c1, cz2=c2)
    tv = TireValues.numeric(tire)
    dz = ca.SX.sym("dz")
    FzS = static_normal_force(tv, dz)
    F = ca.Function("F", [dz], [FzS, ca.jacobian(FzS, dz)])
    for load, stiffness in ((tire.FzN, c1), (2 * tire.FzN, c2)):
        solution = brentq(lambda z, load=load: float(F(z)[0]) - load, 0.0, 0.2, xtol=1e-16)
        value, slope = (float(v) for v in F(solution))
        assert value == pytest.approx(load, rel=1e-12)
        assert slope == pytest.approx(stiffness, rel=1e-12)
    a1, a2 = vertical_coefficients(tv)
    assert a1 == pytest.approx(np.sqrt(2 * c1**2 - c2**2), rel=1e-15)
    assert a2 == pytest.approx((c2**2 - c1**2) / (4 * tire.FzN), rel=1e-15)


def test_nominal_deflection_and_loaded_radius():
    tire = vertical_tire()
    tv = TireValues.numeric(tire)
    dzN = float(nominal_deflection(tv))
    assert float(static_normal_force(tv, dzN)) == pytest.approx(tire.FzN, rel=1e-13)
    assert tire.r0 - dzN == pytest.approx(LOADED_RADIUS, abs=1e-15)
    dx, dy = point_spacing(tv, ContactOptions())
    assert float(dx) == pytest.approx(np.sqrt(tire.r0 * 0.5 * dzN), rel=1e-15)
    assert dy == pytest.approx(0.3 * tire.width)


def test_no_tension_and_smoothing_band():
    tv = TireValues.numeric(vertical_tire())
    dz, rate = ca.SX.sym("dz"), ca.SX.sym("rate")
    Fz = normal_force(tv, dz, rate)
    F = ca.Function("F", [dz, rate], [Fz, ca.gradient(Fz, ca.vertcat(dz, rate))])
    # In the air, and a tire pulled off faster than the damper allows: Fz = 0.
    for args in ((0.0, 0.0), (0.0, -2.0), (0.001, -5.0)):
        value, grad = F(*args)
        assert float(value) == 0.0 and np.all(np.isfinite(np.array(grad)))
    # Above the band the force is exact.
    exact = float(static_normal_force(tv, 0.02)) + tv["dz"] * 0.1
    assert float(F(0.02, 0.1)[0]) == exact
    # Inside the band: 0 <= exact - Fz <= 0.198*eps_Fz (max of u - u^3 (6 - 8u + 3u^2)).
    for raw in np.linspace(0.0, EPS_FZ, 11):
        deflection = raw / float(vertical_coefficients(tv)[0])
        value = float(F(deflection, 0.0)[0])
        exact = float(static_normal_force(tv, deflection))
        assert 0.0 <= exact - value <= 0.198 * EPS_FZ


def test_tire_without_vertical_stiffness_is_refused():
    tv = TireValues.numeric(paper_tire())
    for call in (
        lambda: vertical_coefficients(tv),
        lambda: normal_force(tv, 0.01, 0.0),
        lambda: point_spacing(tv, ContactOptions()),
    ):
        with pytest.raises(ParameterError, match="cz1 = None: tire 'paper' has no vertical"):
            call()
    # An explicit point spacing needs no vertical data.
    assert point_spacing(tv, ContactOptions(dx=0.05))[0] == 0.05


@pytest.mark.parametrize(
    "changes, field",
    [({"dx": -1.0}, "dx"), ({"dy_fraction": 0.9}, "dy_fraction"), ({"eps_dz": 0.0}, "eps_dz"),
     ({"belt_share": 0.0}, "belt_share")],
)  # fmt: skip
def test_contact_options_are_validated(changes, field):
    with pytest.raises(ParameterError) as err:
        ContactOptions(**changes)
    assert err.value.field == field
