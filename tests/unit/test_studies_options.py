"""Options and parameter selection of the studies: validation names field, value, rule."""

from __future__ import annotations

import math

import numpy as np
import pytest

from studies.options import (
    SensitivityOptions,
    elasticity,
    model_names,
    model_vector,
    parameter_indices,
    parameter_scales,
)
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"reltol": 0.0}, "reltol"),
        ({"abstol": math.nan}, "abstol"),
        ({"fsens_err_con": 1}, "fsens_err_con"),
        ({"max_num_steps": 0}, "max_num_steps"),
        ({"second_order_correction": "no"}, "second_order_correction"),
    ],
)
def test_bad_options_name_the_field(kwargs, field):
    with pytest.raises(ParameterError) as info:
        SensitivityOptions(**kwargs)
    assert info.value.field == field


def test_parameter_names_and_vector_line_up():
    tire, car = paper_tire(), paper_quarter_car()
    names, vector = model_names(tire), model_vector(tire, car)
    assert len(names) == vector.size
    assert vector[names.index("vN")] == tire.vN and vector[names.index("m")] == car.m
    assert parameter_indices(tire, ["cx", "vN"]) == (names.index("cx"), names.index("vN"))


@pytest.mark.parametrize("names", [["vN", "nope"], ["cx", "cx"], [], "vN"])
def test_bad_parameter_selection_is_refused(names):
    with pytest.raises(ParameterError, match="parameters"):
        parameter_indices(paper_tire(), names)


def test_scales_and_elasticity():
    assert parameter_scales(np.array([-2.0, 0.0, 5.0])).tolist() == [2.0, 1.0, 5.0]
    assert elasticity(2.0, 3.0, 4.0) == 6.0
    assert math.isnan(elasticity(0.0, 1.0, 1.0))
