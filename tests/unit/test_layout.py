"""The parameter layout: names, index, pack/unpack, groups, concat; the values class."""

from __future__ import annotations

from dataclasses import fields

import casadi as ca
import numpy as np
import pytest

from tests.conftest import hmmwv_like_tire
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.model.functions import car_vector, tire_vector
from tmeasy_sym.model.vertical_car import VerticalCarParameters
from tmeasy_sym.params.checks import require_finite, require_nonnegative, require_positive
from tmeasy_sym.params.layout import (
    NON_MODEL_FIELDS,
    ParameterLayout,
    ParameterValues,
    TireStructure,
    TireValues,
    car_layout,
    model_layout,
    tire_layout,
)
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.params.sets.rill_hirschberg_2009_vertical import car as vertical_car


def test_index_of_every_name_is_its_position():
    layout = ParameterLayout.group("g", ("a", "b", "c"))
    assert [layout.index(n) for n in layout.names] == [0, 1, 2]
    assert layout.size == 3


def test_unknown_name_raises_parameter_error_listing_the_names():
    layout = ParameterLayout.group("g", ("a", "b"))
    with pytest.raises(ParameterError, match=r"name = 'zz': is not in the layout; known: a, b"):
        layout.index("zz")


def test_repeated_names_are_refused():
    with pytest.raises(ParameterError, match="distinct"):
        ParameterLayout(("a", "a"))


def test_pack_unpack_round_trip_numpy_and_mapping():
    layout = ParameterLayout.group("g", ("x", "y", "z"))
    values = {"x": 1.5, "y": -2.0, "z": 7.0}
    p = layout.pack(values)
    np.testing.assert_array_equal(p, [1.5, -2.0, 7.0])
    assert {k: float(v) for k, v in layout.unpack(p).items()} == values


def test_pack_reads_objects_and_misses_raise():
    car = paper_quarter_car()
    layout = car_layout()
    np.testing.assert_array_equal(layout.pack(car), [car.m, car.Theta, car.r, car.g, car.dN])
    with pytest.raises(ParameterError, match="m = None"):
        layout.pack({})


def test_unpack_of_casadi_symbols_gives_the_entries():
    layout = ParameterLayout.group("g", ("a", "b"))
    for S in (ca.SX, ca.MX):
        p = S.sym("p", 2)
        entries = layout.unpack(p)
        f = ca.Function("f", [p], [entries["a"] - 10 * entries["b"]])
        assert float(f([3.0, 0.5])) == pytest.approx(3.0 - 5.0)


def test_unpack_refuses_a_wrong_length():
    with pytest.raises(ParameterError, match="must have length 2"):
        ParameterLayout.group("g", ("a", "b")).unpack(np.zeros(3))


def test_concat_keeps_groups_and_offsets():
    a = ParameterLayout.group("problem", ("v0", "alpha"))
    b = ParameterLayout.group("tire", ("vN", "cx", "dx"))
    c = ParameterLayout.group("car", ("m",))
    layout = ParameterLayout.concat(a, b, c)
    assert layout.names == ("v0", "alpha", "vN", "cx", "dx", "m")
    assert layout.group_names == ("problem", "tire", "car")
    assert layout.slice("tire") == slice(2, 5)
    p = np.arange(6.0)
    np.testing.assert_array_equal(layout.part(p, "car"), [5.0])
    assert layout.sub("tire").names == ("vN", "cx", "dx")
    with pytest.raises(ParameterError, match="group = 'road'"):
        layout.slice("road")
    with pytest.raises(ParameterError, match="distinct"):
        ParameterLayout.concat(a, a)


def test_pack_by_group_reads_each_group_from_its_own_source():
    layout = ParameterLayout.concat(
        ParameterLayout.group("one", ("a",)), ParameterLayout.group("two", ("b",))
    )
    # The same key in both sources: each group takes its own.
    np.testing.assert_array_equal(
        layout.pack(one={"a": 1.0, "b": 9.0}, two={"a": 9.0, "b": 2.0}), [1.0, 2.0]
    )


@pytest.mark.parametrize("make", [paper_tire, hmmwv_like_tire])
def test_tire_layout_is_the_given_model_fields_in_declaration_order(make):
    tire = make()
    expected = [
        f.name
        for f in fields(tire)
        if f.name not in NON_MODEL_FIELDS and getattr(tire, f.name) is not None
    ]
    layout = tire_layout(tire)
    assert list(layout.names) == expected
    np.testing.assert_array_equal(tire_vector(tire), [getattr(tire, n) for n in expected])


def test_model_layout_is_tire_then_car():
    tire, car = paper_tire(), paper_quarter_car()
    layout = model_layout(tire)
    n = tire_layout(tire).size
    assert layout.slice("tire") == slice(0, n)
    assert layout.slice("car") == slice(n, n + 5)
    np.testing.assert_array_equal(
        layout.pack(tire=tire, car=car), np.concatenate([tire_vector(tire), car_vector(car)])
    )


def test_one_values_class_for_both_cars():
    car, vcar = paper_quarter_car(), vertical_car()
    cv, vcv = ParameterValues.numeric(car), ParameterValues.numeric(vcar)
    assert cv["m"] == car.m and dict(cv) == {f.name: getattr(car, f.name) for f in fields(car)}
    assert vcv["spring_stiffness"] == vcar.spring_stiffness
    layout = car_layout(VerticalCarParameters)
    p = ca.SX.sym("p", layout.size)
    from_p = ParameterValues.from_vector(layout, p)
    assert set(from_p) == set(layout.names) and len(from_p) == layout.size


def test_tire_values_from_vector_and_numeric_agree():
    tire = hmmwv_like_tire()
    numeric = TireValues.numeric(tire)
    from_p = TireValues.from_vector(tire, tire_vector(tire))
    assert numeric.structure == from_p.structure == TireStructure.of(tire)
    assert {k: float(v) for k, v in from_p.items()} == dict(numeric)


@pytest.mark.parametrize(
    ("check", "value", "rule"),
    [
        (require_finite, float("nan"), "must be finite"),
        (require_finite, True, "must be a real number"),
        (require_finite, "1", "must be a real number"),
        (require_positive, 0.0, "must be > 0"),
        (require_nonnegative, -1e-9, "must be >= 0"),
    ],
)
def test_checks_refuse_with_name_value_and_rule(check, value, rule):
    with pytest.raises(ParameterError, match=rule) as info:
        check("k", value)
    assert info.value.field == "k" and info.value.rule == rule


def test_checks_accept_numpy_numbers():
    assert require_positive("k", np.float32(2.0)) == 2.0
    assert require_nonnegative("k", np.int64(0)) == 0.0
