"""The linearized hold differentiated through the creep equilibrium, against finite differences."""

from __future__ import annotations

import dataclasses
import math

import pytest

from studies.finite_differences import with_value
from studies.linear import linearized_hold
from tests import reference as ref
from tests.conftest import hmmwv_like_tire
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.sim.hill import hold_linearization

NAMES = ("vN", "cx", "dx", "dFx0", "m")


def _reference(tire, car):
    lin = hold_linearization(tire, car, alpha_deg=15.0, TBmax=2000.0)
    pair = lin.eigenvalues[abs(lin.eigenvalues.imag).argmax()]
    return {
        "linearized_frequency_hz": lin.frequency_hz,
        "decay_rate_1_s": -pair.real,
        "damping_ratio": lin.damping_ratio,
    }


@pytest.mark.parametrize(("which", "vN"), [("paper", 0.05), ("paper", 0.002), ("aniso", 0.05)])
def test_eigenvalue_derivatives_match_central_differences(which, vN):
    base = paper_tire() if which == "paper" else hmmwv_like_tire()
    tire, car = dataclasses.replace(base, vN=vN), paper_quarter_car()
    values, derivatives = linearized_hold(
        tire, car, alpha_deg=15.0, TBmax=2000.0, parameters=NAMES
    )
    reference = _reference(tire, car)
    for key, value in values.items():
        assert value == pytest.approx(reference[key], rel=1e-10)
    # The creep state is solved to 1e-14, so the step error O(h^2) dominates: h = 1e-4.
    for j, name in enumerate(NAMES):
        p = getattr(tire, name, None) or getattr(car, name)
        h = 1e-4 * p
        plus = _reference(*with_value(tire, car, name, p + h))
        minus = _reference(*with_value(tire, car, name, p - h))
        for key in values:
            fd = (plus[key] - minus[key]) / (2 * h)
            assert derivatives[key][j] == pytest.approx(
                fd, rel=1e-5, abs=1e-9 * abs(values[key] / p)
            )


def test_creep_state_of_the_anisotropic_tire():
    """Locked wheel, steady creep: Fx = W = m*g*sin(alpha) = cx*xe (dxe = 0), and
    W = F_comb(|sxN|) = F_pure(hx*|sxN|) (spec section 4 at phi = 0), so
    v = -vN*s/hx with s the root of F_pure(s) = W on the first segment:
    (W/sM^2) s^2 + (W*(k - 2)/sM - dF0) s + W = 0, k = dF0*sM/FM.  For this
    tire hx = 0.484 at Fz = m*g*cos(alpha): the creep is twice Chrono's."""
    tire, car = hmmwv_like_tire(), paper_quarter_car()
    alpha = math.radians(15.0)
    Fz, W = car.m * car.g * math.cos(alpha), car.m * car.g * math.sin(alpha)
    dF0, FM, sM, _, _ = ref.pure_characteristic(tire, "x", Fz)
    hx, _ = ref.hx_hy(tire, Fz)
    k = dF0 * sM / FM
    a, b = W / sM**2, W * (k - 2.0) / sM - dF0
    s = (-b - math.sqrt(b * b - 4.0 * a * W)) / (2.0 * a)
    lin = hold_linearization(tire, car, alpha_deg=15.0, TBmax=2000.0)
    v, Omega, xe = lin.state
    assert hx == pytest.approx(0.4839216, rel=1e-6)  # tests/reference.py, q = 0.458
    assert v == pytest.approx(-tire.vN * s / hx, rel=1e-10)
    assert Omega == pytest.approx(0.0, abs=1e-12)
    assert xe == pytest.approx(W / tire.cx, rel=1e-10)
