"""The generated C code, compiled with the system C compiler, against CasADi's VM."""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest

from tmeasy_sym.codegen.generate import (
    FUNCTIONS,
    build,
    codegen_functions,
    external_functions,
    find_compiler,
    generate,
    run_driver,
)
from tmeasy_sym.errors import SimulationError
from tmeasy_sym.model.functions import car_vector, tire_vector
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.sim.hill import hill_scenario

pytestmark = pytest.mark.skipif(
    find_compiler() is None, reason="no C compiler found ($CC, cc, gcc or clang on PATH)"
)

N_POINTS = 400
#: Ranges [low, high] of the random inputs, by input name (SI units).
RANGES = {
    "state": [(-50, 50), (-10, 10), (-40, 40), (-0.02, 0.02)],
    "TD": [(-1500, 1500)],
    "TBmax": [(0, 3000)],
    "alpha": [(-0.4, 0.4)],
    "h": [(1e-4, 5e-3)],
    "vx": [(-10, 10)],
    "vy": [(-10, 10)],
    "Omega": [(-40, 40)],
    "Fz": [(1000, 8000)],
    "xe": [(-0.02, 0.02)],
    "ye": [(-0.02, 0.02)],
    "rD": [(0.25, 0.35)],
}


@pytest.fixture(scope="module")
def compiled(tmp_path_factory):
    tire, car = paper_tire(), paper_quarter_car()
    code = generate(tmp_path_factory.mktemp("c"), tire=tire, car=car, scenario=hill_scenario())
    return tire, car, build(code)


def random_inputs(F, tire, car, rng, prepare=None) -> list[np.ndarray]:
    """Random columns for every input of F; the parameters within +-20 % of the paper's.

    The input q of a prepared Function is ``prepare`` (its VM Function) at
    random fixed inputs.
    """
    values = {"p": tire_vector(tire), "p_tire": tire_vector(tire), "p_car": car_vector(car)}
    inputs = []
    for name in F.name_in():
        if name == "q":
            fixed = random_inputs(prepare, tire, car, rng)
            inputs.append(np.array(prepare.map(N_POINTS)(*fixed)))
        elif name in values:
            inputs.append(
                values[name][:, None] * rng.uniform(0.8, 1.2, (values[name].size, N_POINTS))
            )
        else:
            inputs.append(np.vstack([rng.uniform(lo, hi, N_POINTS) for lo, hi in RANGES[name]]))
    return inputs


def max_relative_error(a: np.ndarray, b: np.ndarray) -> float:
    """max |a - b| / |b| over the entries; an entry with b = 0 must have a = 0."""
    a, b = np.asarray(a), np.asarray(b)
    if np.any((b == 0) & (a != 0)):
        return np.inf
    nonzero = b != 0
    return float(np.max(np.abs(a - b)[nonzero] / np.abs(b[nonzero]), initial=0.0))


@pytest.mark.parametrize("name", FUNCTIONS)
def test_compiled_function_agrees_with_the_virtual_machine(name, compiled):
    tire, car, built = compiled
    functions = codegen_functions(tire)
    vm, ext = functions[name], external_functions(built["library"])[name]
    prepare = functions[name[:-1]] if name.endswith("_prepared") else None
    rng = np.random.default_rng(FUNCTIONS.index(name))
    inputs = random_inputs(vm, tire, car, rng, prepare)
    expected = vm.map(N_POINTS)(*inputs)
    got = ext.map(N_POINTS)(*inputs)
    if vm.n_out() == 1:
        expected, got = [expected], [got]
    for i, (a, b) in enumerate(zip(got, expected, strict=True)):
        assert np.all(np.isfinite(np.array(b))), vm.name_out(i)
        assert max_relative_error(np.array(a), np.array(b)) <= 1e-12, vm.name_out(i)


def test_benchmark_program_times_the_functions(compiled):
    _, _, built = compiled
    done = subprocess.run(
        [str(built["bench"]), "1000"], capture_output=True, text=True, check=True
    )
    timings = dict(line.split() for line in done.stdout.splitlines())
    assert set(timings) == {
        "tmeasy_tire_ns",
        "tmeasy_rhs_jac_ns",
        "tmeasy_step_ns",
        "tmeasy_rhs_jac_prepared_ns",
        "tmeasy_step_prepared_ns",
        "tmeasy_step_chained_ns",
        "tmeasy_step_prepared_chained_ns",
    }
    assert all(0 < float(v) < 1e6 for v in timings.values())


def test_driver_refuses_an_unknown_name(compiled):
    _, _, built = compiled
    with pytest.raises(SimulationError, match="not NAME=VALUE with a tire or car name"):
        run_driver(built["driver"], sets={"no_such_value": 1.0})


def test_cli_run_json_reports_the_realtime_figures(tmp_path, capsys):
    """codegen --run --json: C timings, real-time factors of C and IDAS, the
    error against IDAS on the same maneuver (bounds of the hill test)."""
    from tmeasy_sym.cli.main import main

    assert main(["codegen", "--out", str(tmp_path / "c"), "--run", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["scheme"] == "linear_trapezoidal" and summary["steps"] == 100_000
    for key in ("ns_per_step", "rhs_jacobian_ns", "real_time_factor", "idas_real_time_factor"):
        assert 0 < summary[key] < 1e9, key
    assert summary["step_to_rhs_jacobian"] == pytest.approx(
        summary["ns_per_step"] / summary["rhs_jacobian_ns"]
    )
    # 100 s simulated over the driver's own wall time
    assert summary["real_time_factor"] == pytest.approx(
        1e9 * 100.0 / (summary["driver_ns_per_step"] * 100_000), rel=1e-3
    )
    # one thread: its CPU time is at most its wall time (the fastest of each)
    assert summary["cpu_real_time_factor"] >= summary["real_time_factor"] * (1 - 1e-3)
    assert summary["idas_real_time_factor"] == pytest.approx(100.0 / summary["idas_integration_s"])
    assert 0 < summary["max_position_error_m"] <= 1e-4  # measured 5.1e-5 m
