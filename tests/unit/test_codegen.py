"""The fixed-step scheme and the C sources, without a C compiler."""

from __future__ import annotations

import json
import re
from dataclasses import replace

import numpy as np
import pytest

from tests.conftest import central_difference_jacobian
from tmeasy_sym.cli.main import main
from tmeasy_sym.codegen.fixed_step import (
    StepOptions,
    phase_table,
    rhs_jacobian_function,
    step_count,
    step_function,
    torque_program,
)
from tmeasy_sym.codegen.generate import FUNCTIONS, codegen_functions, generate
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.model.functions import car_vector, quarter_car_function, tire_vector
from tmeasy_sym.sim.hill import hill_scenario
from tmeasy_sym.sim.scenario import Phase, Scenario

H = 1e-3


@pytest.mark.parametrize(
    ("changes", "name"),
    [
        ({"scheme": "rk4"}, "scheme"),
        ({"newton_iterations": 0}, "newton_iterations"),
        ({"newton_iterations": 1.5}, "newton_iterations"),
        ({"newton_iterations": True}, "newton_iterations"),
        ({"step": 0.0}, "step"),
        ({"step": float("inf")}, "step"),
    ],
)
def test_step_options_name_the_bad_field(changes, name):
    with pytest.raises(ParameterError) as err:
        StepOptions(**changes)
    assert err.value.field == name


def test_step_must_divide_the_scenario():
    assert step_count(hill_scenario(), H) == 100_000
    with pytest.raises(ParameterError, match="must divide the scenario duration 100 s"):
        step_count(hill_scenario(), 0.003)


def rolling_points(tire, car, n, seed=0):
    """Random rolling states (brake open: TBmax = 0, no kink) with their inputs."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        v = rng.uniform(-8.0, 8.0)
        Omega = v / car.r * (1 + rng.uniform(-0.2, 0.2))
        state = np.array([rng.uniform(-5, 5), v, Omega, rng.uniform(-0.01, 0.01)])
        yield state, rng.uniform(-900, 900), 0.0, rng.uniform(-0.3, 0.3)


@pytest.mark.parametrize("scheme", ["trapezoidal", "implicit_euler"])
def test_newton_solves_the_theta_method_equations(scheme, tire, car):
    """Enough fixed iterations give a state_next that satisfies
    z = x + h*((1 - theta)*f(x) + theta*f(z)), checked with the model itself."""
    step = step_function(tire, StepOptions(scheme=scheme, newton_iterations=8))
    rhs = quarter_car_function(tire)
    p, q = tire_vector(tire), car_vector(car)
    theta = 0.5 if scheme == "trapezoidal" else 1.0
    for state, TD, TBmax, alpha in rolling_points(tire, car, 20):
        z = np.array(step(state, TD, TBmax, alpha, p, q, H)).ravel()
        f0, fz = (np.array(rhs(y, TD, TBmax, alpha, p, q)[0]).ravel() for y in (state, z))
        residual = z - state - H * ((1 - theta) * f0 + theta * fz)
        assert np.all(np.abs(residual) <= 1e-13 * (np.abs(state) + H * np.abs(f0) + 1e-3))
        assert np.all(np.abs(z - state) > 0)


@pytest.mark.parametrize(
    ("scheme", "factor"),
    [("trapezoidal", lambda a: (1 - a) / (1 + a)), ("implicit_euler", lambda a: 1 / (1 + 2 * a))],
)
def test_held_wheel_decays_with_the_brake_mode(scheme, factor, tire, car):
    """With the brake holding, Theta*dOmega/dt = -dN*Omega exactly (docs/model/wheel.md#locked):
    one step multiplies Omega by the scheme's factor at h*lambda = -h*dN/Theta."""
    step = step_function(tire, StepOptions(scheme=scheme))
    downhill = car.m * car.g * np.sin(hill_scenario().alpha)
    state = np.array([30.0, -5e-4, 0.01, downhill / tire.cx])
    out = np.array(
        step(state, 0.0, 2000.0, hill_scenario().alpha, tire_vector(tire), car_vector(car), H)
    ).ravel()
    a = H * car.dN / (2 * car.Theta)
    assert a == pytest.approx(0.2083, abs=1e-4)  # h*|lambda| = 0.42: well inside stability
    assert out[2] == pytest.approx(state[2] * factor(a), rel=1e-9)


def test_rhs_jacobian_matches_finite_differences(tire, car):
    F = rhs_jacobian_function(tire)
    p, q = tire_vector(tire), car_vector(car)
    for state, TD, TBmax, alpha in rolling_points(tire, car, 5, seed=3):
        ode, jac = (np.array(v) for v in F(state, TD, TBmax, alpha, p, q))
        np.testing.assert_array_equal(
            ode.ravel(),
            np.array(quarter_car_function(tire)(state, TD, TBmax, alpha, p, q)[0]).ravel(),
        )
        fd = central_difference_jacobian(
            lambda z, a=(TD, TBmax, alpha): np.array(F(z, *a, p, q)[0]).ravel(),
            state,
            np.array([1e-3, 1e-5, 1e-4, 1e-7]),
        )
        np.testing.assert_allclose(jac, fd, rtol=1e-6, atol=1e-6 * np.abs(jac).max())


def test_torque_program_holds_the_midpoint_value():
    program = torque_program(hill_scenario(), H)
    assert program.shape == (2, 100_000)
    # the brake onset 4.505 s is a grid point: step 4504 still drives, step 4505 brakes
    np.testing.assert_array_equal(program[:, 4504], [932.8, 0.0])
    np.testing.assert_array_equal(program[:, 4505], [0.0, 2000.0])
    ramp = Scenario(
        name="ramp", alpha_deg=0.0, phases=(Phase(label="r", duration=1.0, TD_end=10.0),)
    )
    np.testing.assert_allclose(torque_program(ramp, 0.25)[0], [1.25, 3.75, 6.25, 8.75])


def test_codegen_functions_have_the_documented_signatures(tire):
    functions = codegen_functions(tire)
    assert tuple(functions) == FUNCTIONS
    assert functions["tmeasy_step"].name_in() == [
        "state", "TD", "TBmax", "alpha", "p_tire", "p_car", "h"
    ]  # fmt: skip
    assert functions["tmeasy_step"].name_out() == ["state_next"]
    assert functions["tmeasy_rhs_jac"].size_out("jac") == (4, 4)
    assert all(not F.has_free() and F.is_a("SXFunction") for F in functions.values())


def c_array(source: str, name: str) -> list[float]:
    body = re.search(rf"{name}\[[A-Z_]+\] = \{{(.*?)\n\}};", source, re.S).group(1)
    return [float(v) for v in re.findall(r"^\s*([-+0-9.eE]+),", body, re.M)]


def test_driver_holds_the_exact_defaults(tmp_path, tire, car):
    scenario = hill_scenario()
    code = generate(tmp_path / "c", tire=tire, car=car, scenario=scenario)
    assert all(path.is_file() for path in code.files.values())
    main_c = code.files["driver"].read_text()
    assert c_array(main_c, "p_tire") == tire_vector(tire).tolist()
    assert c_array(main_c, "p_car") == car_vector(car).tolist()
    phases = re.findall(r"\{([-+0-9.eE, ]+)\} /\*", main_c)
    np.testing.assert_array_equal(
        [[float(v) for v in p.split(",")] for p in phases], phase_table(scenario)
    )
    assert "#define N_STEPS 100000L" in main_c
    header = code.files["header"].read_text()
    assert all(f"int {name}(const casadi_real** arg" in header for name in FUNCTIONS)


def test_cli_writes_the_overridden_values(tmp_path, capsys, tire):
    out = tmp_path / "gen"
    assert (
        main(["codegen", "--out", str(out), "--set", "cx=150000", "--set", "TD=900", "--json"])
        == 0
    )
    summary = json.loads(capsys.readouterr().out)
    assert set(summary["files"]) == {"library", "header", "driver", "bench"}
    assert summary["scheme"] == "linear_trapezoidal" and summary["newton_iterations"] is None
    main_c = (out / "main.c").read_text()
    assert c_array(main_c, "p_tire") == tire_vector(replace(tire, cx=150000.0)).tolist()
    assert "900.0, 900.0, 0.0, 0.0} /* drive */" in main_c


def test_cli_chooses_the_optimization_level(tmp_path, capsys):
    assert main(["codegen", "--out", str(tmp_path), "--opt", "O3", "--json"]) == 0
    commands = json.loads(capsys.readouterr().out)["build_commands"]
    assert all(c.split()[1] == "-O3" for c in commands.values())
    # no errno from sqrt: the same values, one instruction (codegen.generate.MATH_FLAGS)
    assert all(c.split()[2] == "-fno-math-errno" for c in commands.values())


def test_cli_refuses_a_bad_newton_count(tmp_path, capsys):
    assert main(["codegen", "--out", str(tmp_path), "--newton", "0"]) == 2
    assert "newton_iterations = 0" in capsys.readouterr().err


@pytest.mark.parametrize(("scheme", "order"), [("trapezoidal", 2), ("implicit_euler", 1)])
def test_local_error_has_the_order_of_the_scheme(scheme, order, tire, car):
    """One step of h against two of h/2 (h is an input): the difference is the
    local error, O(h^(order+1)), so halving h divides it by 2^(order+1).  The
    median over random rolling points is taken: a point where the step
    crosses the C1 joint of the characteristic loses an order."""
    step = step_function(tire, StepOptions(scheme=scheme, newton_iterations=8))
    p, q = tire_vector(tire), car_vector(car)
    scale = np.array([1.0, 1.0, 1.0 / car.r, 1e-3])
    ratios = []
    for state, *inputs in rolling_points(tire, car, 20, seed=7):
        errors = []
        for h in (2e-4, 1e-4):
            one = np.array(step(state, *inputs, p, q, h)).ravel()
            two = np.array(step(step(state, *inputs, p, q, h / 2), *inputs, p, q, h / 2)).ravel()
            errors.append(np.linalg.norm((one - two) / scale))
        ratios.append(errors[0] / errors[1])
    assert np.median(ratios) == pytest.approx(2 ** (order + 1), rel=0.1)
