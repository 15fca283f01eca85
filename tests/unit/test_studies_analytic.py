"""Closed forms of the studies: creep balance, stand-still time constant, hold mode."""

from __future__ import annotations

import dataclasses
import math

import pytest

from studies.analytic import creep_slip, hold_prediction
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.model.characteristic import force
from tmeasy_sym.model.dynamics import standstill_time_constants
from tmeasy_sym.params.layout import TireValues
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.sim.hill import hold_linearization


@pytest.mark.parametrize("W", [10.0, 1015.6, 3000.0])
def test_creep_slip_carries_the_force_on_the_first_segment(W):
    tire = paper_tire()
    s = creep_slip(tire.dFx0, tire.FxM, tire.sxM, W)
    assert 0 < s <= tire.sxM
    F = float(force(s, tire.dFx0, tire.FxM, tire.sxM, tire.FxS, tire.sxS))
    assert F == pytest.approx(W, rel=1e-12)


def test_creep_slip_refuses_a_force_the_tire_cannot_carry():
    tire = paper_tire()
    with pytest.raises(ParameterError, match="downhill force"):
        creep_slip(tire.dFx0, tire.FxM, tire.sxM, tire.FxM)


@pytest.mark.parametrize(("vN", "cx"), [(0.05, 180e3), (0.001, 180e3), (1.0, 50e3), (0.2, 500e3)])
def test_closed_form_hold_mode_is_the_linearization(vN, cx):
    # The wheel's mode decouples (dOmega/dt = -dN*Omega/Theta while held), so the
    # two-state Kelvin-Voigt/slip-damper model must give the eigenvalue pair exactly.
    tire, car = dataclasses.replace(paper_tire(), vN=vN, cx=cx), paper_quarter_car()
    closed = hold_prediction(tire, car, alpha_deg=15.0)
    lin = hold_linearization(tire, car, alpha_deg=15.0, TBmax=2000.0)
    pair = lin.eigenvalues[abs(lin.eigenvalues.imag).argmax()]
    assert closed.frequency_hz == pytest.approx(lin.frequency_hz, rel=1e-9)
    assert closed.damping_ratio == pytest.approx(lin.damping_ratio, rel=1e-8)
    assert closed.decay_rate_1_s == pytest.approx(-pair.real, rel=1e-8)
    # hold_linearization solves its ode residual to 1e-14, the state to about 1e-9.
    assert closed.creep_velocity_mm_s == pytest.approx(-1e3 * lin.state[0], rel=1e-8)


def test_standstill_time_constant_and_sticking_frequency():
    tire, car = paper_tire(), paper_quarter_car()
    closed = hold_prediction(tire, car, alpha_deg=15.0)
    Tx, _ = standstill_time_constants(TireValues.numeric(tire), tire.dFx0)
    assert closed.standstill_time_constant_s == pytest.approx(Tx, rel=1e-14)
    assert closed.standstill_time_constant_s == pytest.approx(1500 / 180e3 + 1e5 / 9e3)
    assert closed.sticking_frequency_hz == pytest.approx(math.sqrt(180e3 / 400) / (2 * math.pi))
    # The paper's 3.4 Hz is the sticking patch; the creeping patch is slower.
    # (was 3.3 < f < 3.45): the paper gives it to two digits
    assert round(closed.sticking_frequency_hz, 1) == 3.4
    assert closed.frequency_hz < closed.sticking_frequency_hz


def test_creep_is_proportional_to_vN_and_independent_of_cx():
    car = paper_quarter_car()
    base = hold_prediction(paper_tire(), car, alpha_deg=15.0)
    slow = hold_prediction(dataclasses.replace(paper_tire(), vN=0.005), car, alpha_deg=15.0)
    stiff = hold_prediction(dataclasses.replace(paper_tire(), cx=400e3), car, alpha_deg=15.0)
    assert slow.creep_velocity_mm_s == pytest.approx(base.creep_velocity_mm_s / 10, rel=1e-12)
    assert stiff.creep_velocity_mm_s == pytest.approx(base.creep_velocity_mm_s, rel=1e-12)
