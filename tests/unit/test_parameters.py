"""Bad parameters are refused with a message naming field, value and rule."""

from __future__ import annotations

import re
from dataclasses import replace

import pytest

from tests.conftest import hmmwv_like_tire
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.parameters import QuarterCarParameters, TireParameters
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire


def load_dependent_tire() -> TireParameters:
    """The HMMWV tire of Project Chrono (HMMWV_TMeasyTire.json), typed in by hand."""
    return hmmwv_like_tire(name="HMMWV (Chrono)")


def message(field: str, value: object, rule: str) -> str:
    """Regex for ParameterError's ``"<field> = <value!r>: <rule>"``."""
    return re.escape(f"{field} = {value!r}: ") + rule


def test_reference_sets_are_valid() -> None:
    assert paper_tire().dFx0 == 100_000.0
    tire = load_dependent_tire()
    assert tire.load_dependent
    assert tire.has_axis("y")
    assert tire.load_range == (0.25 * tire.FzN, 2.0 * tire.FzN)


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("cx", 0.0),
        ("cx", -1.0),
        ("cy", 0.0),
        ("dx", -5.0),
        ("dy", 0.0),
        ("r0", 0.0),
        ("r0", -0.3),
        ("vN", 0.0),
        ("vN", -0.05),
        ("FzN", 0.0),
    ],
)
def test_non_positive_value_is_refused(name: str, value: float) -> None:
    with pytest.raises(ParameterError, match=message(name, value, "must be > 0")) as info:
        replace(paper_tire(), **{name: value})
    assert info.value.field == name
    assert info.value.value == value


@pytest.mark.parametrize(("name", "value"), [("m", 0.0), ("Theta", -1.2), ("r", 0.0)])
def test_non_positive_quarter_car_value_is_refused(name: str, value: float) -> None:
    with pytest.raises(ParameterError, match=message(name, value, "must be > 0")):
        replace(paper_quarter_car(), **{name: value})
    with pytest.raises(ParameterError, match=message(name, value, "must be > 0")):
        QuarterCarParameters(**{"m": 400.0, "Theta": 1.2, "r": 0.3, name: value})


@pytest.mark.parametrize("sxM", [0.4, 0.5])
def test_slip_at_maximum_must_be_below_sliding_slip(sxM: float) -> None:
    rule = rf"gives sM = {sxM:g}, must be < sxS = 0\.4"
    with pytest.raises(ParameterError, match=message("sxM", sxM, rule)):
        replace(paper_tire(), sxM=sxM)


def test_sliding_force_must_not_exceed_maximum() -> None:
    rule = r"gives FS = 3300, must be <= FxM = 3200"
    with pytest.raises(ParameterError, match=message("FxS", 3300.0, rule)):
        replace(paper_tire(), FxS=3300.0)
    assert replace(paper_tire(), FxS=3200.0).FxS == 3200.0  # FS = FM is allowed


def test_small_initial_slope_is_refused_unless_repair_is_asked() -> None:
    # 2*FxM/sxM = 2*3200/0.1 = 64000 N
    rule = r"gives dF0 = 50000 N, must be >= 2\*FxM/sxM = 64000 N.*repair='chrono'"
    with pytest.raises(ParameterError, match=message("dFx0", 50_000.0, rule)):
        replace(paper_tire(), dFx0=50_000.0)
    repaired = replace(paper_tire(), dFx0=50_000.0, repair="chrono")
    assert repaired.repair == "chrono"
    assert repaired.dFx0 == 50_000.0  # the stored value is the given one
    assert replace(paper_tire(), dFx0=64_000.0).dFx0 == 64_000.0  # the limit itself is fine


def test_load_dependent_slope_is_checked_over_the_load_range() -> None:
    tire = load_dependent_tire()
    # At FzN/10 (q = 0.1): sM = 0.12 + 0.03*(-0.9) = 0.093,
    # dF0 = 0.1*(2*151447.29 - 236412.79/2 - (151447.29 - 236412.79/2)*0.1) = 18136.4 N,
    # FM = 0.1*(2*7575.3614 - 12808.276/2 - (7575.3614 - 12808.276/2)*0.1) = 862.946 N,
    # 2*FM/sM = 18558.0 N > dF0: the set is not valid down to FzN/10.
    rule = r"gives dF0 = 18136\.4 N, must be >= 2\*FxM/sxM = 18558 N \(at Fz = 856\.283 N\)"
    with pytest.raises(ParameterError, match=message("dFx0", 151447.29, rule)):
        replace(tire, Fz_min=0.1 * tire.FzN)
    assert replace(tire, Fz_min=0.1 * tire.FzN, repair="chrono").Fz_min == 0.1 * tire.FzN


@pytest.mark.parametrize(
    ("name", "value"),
    [("cx", float("nan")), ("FxM", float("inf")), ("vN", float("-inf")), ("FzN", float("nan"))],
)
def test_non_finite_value_is_refused(name: str, value: float) -> None:
    with pytest.raises(ParameterError, match=message(name, value, "must be finite")):
        replace(paper_tire(), **{name: value})


@pytest.mark.parametrize(("name", "value"), [("cx", "180000"), ("sxM", None), ("dx", True)])
def test_non_number_is_refused(name: str, value: object) -> None:
    with pytest.raises(ParameterError, match=message(name, value, "must be a real number")):
        replace(paper_tire(), **{name: value})


def test_incomplete_lateral_characteristic_is_refused() -> None:
    rule = "the lateral characteristic is incomplete"
    with pytest.raises(ParameterError, match=message("FyM", None, rule)):
        replace(paper_tire(), dFy0=50_000.0)
    with pytest.raises(ParameterError, match=message("syS", None, rule)):
        replace(load_dependent_tire(), syS=None)


def test_twins_are_given_all_or_none() -> None:
    rule = r"values at 2\*FzN are given all or none"
    with pytest.raises(ParameterError, match=message("FxM_2", None, rule)):
        replace(paper_tire(), dFx0_2=150_000.0)
    rule = "load dependence must be given for both axes"
    tire = load_dependent_tire()
    lateral_twins = dict.fromkeys(TireParameters.characteristic_names("y", "_2"))
    with pytest.raises(ParameterError, match=message("dFy0_2", None, rule)):
        replace(tire, **lateral_twins)


def test_force_like_pair_negative_at_low_load_is_refused() -> None:
    tire = load_dependent_tire()
    # q = 1/4: dF0 = (1.75*Y1 - 0.375*Y2)/4 < 0 when Y2 > 4.67*Y1, although
    # the values at FzN and 2*FzN are both positive.
    rule = r"gives -[\d.e+]+ <= 0 \(at Fz = 2140\.71 N\)"
    with pytest.raises(ParameterError, match=message("dFx0", 151447.29, rule)):
        replace(tire, dFx0_2=5 * tire.dFx0)


def test_slip_pair_non_positive_at_low_load_is_refused() -> None:
    tire = load_dependent_tire()
    # q = 1/4: sM = 0.12 + (0.3 - 0.12)*(0.25 - 1) = -0.015
    rule = r"gives -0\.015 <= 0 \(at Fz = 2140\.71 N\)"
    with pytest.raises(ParameterError, match=message("sxM", 0.12, rule)):
        replace(tire, sxM_2=0.3, sxS_2=0.95)


def test_force_like_pair_negative_beyond_twice_nominal_load_is_refused() -> None:
    tire = load_dependent_tire()
    # Y(q) = q*(2*Y1 - Y2/2 - (Y1 - Y2/2)*q) is Y2 > 0 at q = 2, but at q = 3
    # it is 3*(Y2 - Y1) < 0 when Y2 < Y1; validating up to 3*FzN catches it.
    sliding = {"FxS": 4000.0, "FxS_2": 3500.0}
    assert replace(tire, **sliding).characteristic_at("x", 2 * tire.FzN)[3] == 3500.0
    with pytest.raises(ParameterError, match=message("FxS", 4000.0, r"gives -[\d.e+]+ <= 0")):
        replace(tire, **sliding, Fz_max=3 * tire.FzN)


def test_option_and_vertical_rules() -> None:
    with pytest.raises(ParameterError, match=message("shape", "spline", "must be one of cubic")):
        replace(paper_tire(), shape="spline")
    with pytest.raises(ParameterError, match=message("repair", "always", "must be one of none")):
        replace(paper_tire(), repair="always")
    with pytest.raises(ParameterError, match=message("cz2", 600_000.0, r"must be < sqrt\(2\)")):
        replace(load_dependent_tire(), cz2=600_000.0)
    with pytest.raises(ParameterError, match=message("rD_weight", 1.5, r"must lie in \[0, 1\]")):
        replace(paper_tire(), rD_weight=1.5)
    with pytest.raises(ParameterError, match=message("dz", -1.0, "must be >= 0")):
        replace(paper_tire(), dz=-1.0)


def test_slope_rule_is_checked_at_the_vertex_between_grid_loads() -> None:
    # dF0*sM - 2*FM is quadratic in q per unit load; this set dips below zero only
    # near q = 1.1 (by 0.5 N), between the points of a coarse grid.
    tire = paper_tire()
    dip = {
        "dFx0": 80000.0,
        "FxM": 3995.025,
        "sxM": 0.1,
        "FxS": 0.9 * 3995.025,
        "sxS": 0.4,
        "dFx0_2": 200000.0,
        "FxM_2": 14190.05,
        "sxM_2": 0.15,
        "FxS_2": 0.9 * 14190.05,
        "sxS_2": 0.5,
    }
    rule = r"gives dF0 = 90200 N, must be >= 2\*FxM/sxM = 90200\.5 N \(at Fz = 4169\.3\d N\)"
    with pytest.raises(ParameterError, match=message("dFx0", 80000.0, rule)):
        replace(tire, **dip, Fz_min=0.9 * tire.FzN, Fz_max=1.3 * tire.FzN)
