"""Fuzz: the Python entry points (``load_tire``, ``simulate``, ``steady_forces``,
``solve_braking``) refuse bad input with a one-line ParameterError (or
ParameterFileError) before computing."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import tmeasy_sym as tm
from tests.fuzz.cases import make_inputs
from tests.fuzz.harness import raises_one_line
from tmeasy_sym.errors import ParameterError, ParameterFileError

BAD_NUMBERS = [math.nan, math.inf, -math.inf, "abc", None, True, 1e308, -1e308]

FILES = [
    ("missing.toml", "not found"),
    ("binary.toml", "not a text"),
    ("empty.toml", None),
    ("nofxm.toml", "FxM"),
    ("huge.toml", "FzN"),
    ("negative.toml", "cx"),
    ("nested.json", "nested too deeply"),
    ("nested.toml", "nested too deeply"),
    ("large.json", "limit"),
    ("garbage.json", "not a valid JSON file"),
    ("bad_points.csv", None),
    ("", None),
]


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    return make_inputs(tmp_path_factory.mktemp("inputs"))


@pytest.mark.parametrize(("name", "words"), FILES)
def test_load_tire_refuses_bad_files(inputs, name, words):
    error = ParameterError if name in ("huge.toml", "negative.toml") else ParameterFileError
    raises_one_line(lambda: tm.load_tire(inputs / name if name else inputs), error, words)


@pytest.mark.parametrize("name", ["nosuch", "", "PAPER ", "hmmwv.json"])
def test_load_tire_refuses_unknown_names(name):
    raises_one_line(lambda: tm.load_tire(name), ParameterFileError)


@pytest.mark.parametrize("value", [123, None, 1.5, b"paper"])
def test_load_tire_refuses_what_is_no_name(value):
    raises_one_line(lambda: tm.load_tire(value), ParameterError, "name_or_path")


def _numeric_fields():
    for f in dataclasses.fields(tm.TireParameters):
        if f.metadata.get("sign") is not None and not f.metadata.get("optional"):
            yield f.name


@pytest.mark.parametrize("field", sorted(_numeric_fields()))
@pytest.mark.parametrize("value", [math.nan, -math.inf, 1e308])
def test_tire_fields_refuse_bad_numbers(field, value):
    tire = tm.paper_tire()
    raises_one_line(lambda: dataclasses.replace(tire, **{field: value}), ParameterError, field)


@pytest.mark.parametrize("argument", ["sx", "sy", "Fz"])
@pytest.mark.parametrize(
    "value", [math.nan, math.inf, "abc", None, [[1.0, 2.0]], np.array([0.1, math.nan])]
)
def test_steady_forces_refuses_bad_inputs(argument, value):
    args = {"sx": 0.1, "sy": 0.0, "Fz": 3000.0, argument: value}
    raises_one_line(
        lambda: tm.steady_forces(args["sx"], args["sy"], args["Fz"], tire=tm.paper_tire()),
        ParameterError,
        argument,
    )


@pytest.mark.parametrize(
    ("option", "value"),
    [("backend", "gpu"), ("threads", 0), ("threads", -2), ("threads", 1.5), ("normalized", "yes")],
)
def test_steady_forces_refuses_bad_options(option, value):
    raises_one_line(
        lambda: tm.steady_forces(0.1, 0.0, 3000.0, tire=tm.paper_tire(), **{option: value}),
        ParameterError,
        option,
    )


@pytest.mark.parametrize(
    ("option", "value"),
    [
        ("end", 1e9),
        ("end", math.nan),
        ("release", 1.0),
        ("brake_start", -1.0),
        ("drive_start", math.inf),
        ("TD", 1e308),
        ("TBmax", -1.0),
        ("alpha_deg", 90.0),
        ("alpha_deg", math.nan),
        ("output_step", 0.0),
        ("output_step", 1e-9),
    ],
)
def test_hill_scenarios_refuse_bad_options(option, value):
    raises_one_line(lambda: tm.hill_scenario(**{option: value}), ParameterError, option)


@pytest.mark.parametrize(
    ("option", "value"),
    [
        ("reltol", 0.0),
        ("reltol", math.nan),
        ("abstol", -1.0),
        ("max_num_steps", 0),
        ("max_num_steps", 1.5),
        ("method", "euler"),
    ],
)
def test_simulate_refuses_bad_integrator_options(option, value):
    def call():
        options = tm.IntegratorOptions(**{option: value})
        tm.simulate(tm.hill_scenario(), tire=tm.paper_tire(), options=options)

    raises_one_line(call, ParameterError, option)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("v0", math.nan),
        ("v0", 0.0),
        ("v0", 1e9),
        ("slope_deg", 90.0),
        ("slope_deg", math.inf),
        ("TBmax", 1e308),
        ("TBmax", 0.0),
        ("rate", 1e308),
        ("rate", -1.0),
        ("slip_margin", 1.0),
        ("onset_window", -1.0),
        ("friction", "icy"),
    ],
)
def test_solve_braking_refuses_bad_problems(field, value):
    from ocp.problems.braking.problem import BrakingProblem

    raises_one_line(lambda: BrakingProblem(**{"v0": 10.0, field: value}), ParameterError, field)


@pytest.mark.parametrize(
    ("field", "value"),
    [("nodes", 0), ("nodes", 10**8), ("nodes", 10.5), ("degree", 9), ("grading", -1.0)],
)
def test_solve_braking_refuses_bad_transcriptions(field, value):
    from ocp.core.options import TranscriptionOptions

    raises_one_line(lambda: TranscriptionOptions(**{field: value}), ParameterError, field)


def test_solve_braking_refuses_a_bad_initial_vector():
    from ocp.problems.braking.problem import BrakingProblem
    from ocp.problems.braking.robust import solve_braking

    problem = BrakingProblem(v0=10.0)
    tire, car = tm.paper_tire(), tm.paper_quarter_car()
    raises_one_line(
        lambda: solve_braking(problem, tire=tire, car=car, initial=np.zeros(3)),
        ParameterError,
        "initial",
    )
