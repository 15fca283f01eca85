"""check_holdable: a slope or a brake that cannot hold the car is refused in words."""

from __future__ import annotations

import math
import re

import pytest

from studies.linear import linearized_hold
from tests.conftest import hmmwv_like_tire
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.parameters import QuarterCarParameters
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.sim.hill import check_holdable, hill_scenario, hill_summary, hold_linearization
from tmeasy_sym.sim.simulation import simulate


def test_steep_slope_the_tire_cannot_hold():
    tire, car = paper_tire(), paper_quarter_car()
    # m*g*sin(60 deg) = 400 * 9.81 * 0.866025 = 3398.3 N > FxM = 3200 N (the paper's tire).
    downhill = 400.0 * 9.81 * math.sin(math.radians(60.0))
    assert f"{downhill:.1f}" == "3398.3"
    expected = f"alpha_deg = 60: m*g*sin(alpha) = {downhill:.1f} N exceeds the tire's FxM = 3200 N"
    with pytest.raises(ParameterError, match=re.escape(expected + ": the car slides")):
        check_holdable(tire, car, alpha_deg=60, TBmax=2000.0)
    with pytest.raises(ParameterError, match="the car slides"):
        hold_linearization(tire, car, alpha_deg=60, TBmax=2000.0)


def test_weak_brake_cannot_hold():
    tire, car = paper_tire(), paper_quarter_car()
    # r*m*g*sin(15 deg) = 0.3 * 400 * 9.81 * 0.258819 = 304.7 N m > TBmax = 100 N m.
    torque = 0.3 * 400.0 * 9.81 * math.sin(math.radians(15.0))
    assert f"{torque:.1f}" == "304.7"
    with pytest.raises(ParameterError, match=r"TBmax = 100: r\*m\*g\*sin\(alpha\) = 304.7 N m"):
        check_holdable(tire, car, alpha_deg=15.0, TBmax=100)
    with pytest.raises(ParameterError, match="exceeds TBmax"):
        hold_linearization(tire, car, alpha_deg=15.0, TBmax=100)


def test_downhill_slopes_count_by_their_size():
    tire, car = paper_tire(), paper_quarter_car()
    with pytest.raises(ParameterError, match="alpha_deg = -60"):
        check_holdable(tire, car, alpha_deg=-60, TBmax=2000.0)
    check_holdable(tire, car, alpha_deg=-15.0, TBmax=2000.0)


def test_load_dependent_tire_uses_fxm_at_the_cars_load():
    tire = hmmwv_like_tire()
    car = QuarterCarParameters(m=1500.0, Theta=2.0, r=0.47)
    # Fz = m*g*cos(alpha), q = Fz/FzN; TMeasy's degressive law through Y1 at FzN and
    # Y2 at 2*FzN: FxM(Fz) = q*(2*Y1 - Y2/2 - (Y1 - Y2/2)*q) (equals Y1 at q = 1, Y2 at q = 2).
    alpha = math.radians(45.0)
    q = car.m * car.g * math.cos(alpha) / tire.FzN
    FxM = q * (2 * tire.FxM - tire.FxM_2 / 2 - (tire.FxM - tire.FxM_2 / 2) * q)
    downhill = car.m * car.g * math.sin(alpha)
    assert downhill > FxM  # the slope is steeper than this tire's peak at that load
    with pytest.raises(ParameterError, match=f"FxM = {FxM:.6g} N"):
        check_holdable(tire, car, alpha_deg=45.0, TBmax=1e5)


@pytest.mark.parametrize(
    ("alpha_deg", "TBmax", "field"),
    [(float("nan"), 1.0, "alpha_deg"), (90.0, 1.0, "alpha_deg"), (10.0, -1.0, "TBmax")],
)
def test_bad_numbers_are_refused(alpha_deg, TBmax, field):
    with pytest.raises(ParameterError) as info:
        check_holdable(paper_tire(), paper_quarter_car(), alpha_deg=alpha_deg, TBmax=TBmax)
    assert info.value.field == field


def test_hill_summary_with_the_tire_refuses_a_slope_that_slides():
    tire, car = paper_tire(), paper_quarter_car()
    times = {"drive_start": 0.2, "brake_start": 0.4, "release": 0.8, "end": 1.0}
    scenario = hill_scenario(alpha_deg=60.0, **times)
    result = simulate(scenario, tire=tire, car=car)
    with pytest.raises(ParameterError, match="the car slides"):
        hill_summary(result, car, tire=tire)


def test_linearized_hold_of_the_studies_refuses_a_weak_brake():
    with pytest.raises(ParameterError, match="exceeds TBmax"):
        linearized_hold(
            paper_tire(), paper_quarter_car(), alpha_deg=15.0, TBmax=100.0, parameters=("vN",)
        )
