"""The two-track vehicle through the fixed-step generator: accuracy against IDAS, C build."""

from __future__ import annotations

import numpy as np
import pytest

from tmeasy_sym.codegen.compiler import optimization_flags
from tmeasy_sym.codegen.fixed_step import StepOptions
from tmeasy_sym.codegen.generate import find_compiler
from tmeasy_sym.codegen.hoist import hoist
from tmeasy_sym.codegen.vehicle import (
    VEHICLE_FIXED,
    input_program,
    simulate_vehicle_fixed_step,
    vehicle_bench,
    vehicle_step_function,
)
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.model.functions import tire_vector
from tmeasy_sym.params.tires import load_tire
from tmeasy_sym.params.vehicles import load_vehicle, vehicle_vector
from tmeasy_sym.sim.vehicle_maneuvers import maneuver
from tmeasy_sym.sim.vehicle_simulation import simulate_vehicle


@pytest.fixture(scope="module")
def pair():
    vehicle = load_vehicle("hmmwv")
    return load_tire(vehicle.tire), vehicle


def test_rk4_at_1ms_follows_idas_on_the_hill(pair):
    """Roll back, drive, brake and hold (10 s) at h = 1 ms: RK4 within 1e-4 m of IDAS
    on the same filtered ODE (the bench measures 6e-6 m over the 100 s)."""
    tire, vehicle = pair
    sc = maneuver("hill", tire=tire, vehicle=vehicle, release=8.0, end=10.0,
                  load_transfer_filtered=1.0, output_step=0.001)  # fmt: skip
    ref = simulate_vehicle(sc, tire=tire, vehicle=vehicle)
    t, X, _ = simulate_vehicle_fixed_step(sc, tire=tire, vehicle=vehicle,
                                          options=StepOptions(scheme="explicit_rk4"))  # fmt: skip
    assert t[-1] == pytest.approx(10.0)
    assert np.max(np.abs(X[0] - np.interp(t, ref.t, ref.outputs["X [m]"]))) < 1e-4
    assert np.ptp(X[0]) > 1.0  # it did move


def test_closed_loops_are_refused(pair):
    tire, vehicle = pair
    with pytest.raises(ParameterError, match="closed loop"):
        input_program(maneuver("mu-split-abs", tire=tire, vehicle=vehicle), 1e-3)


def test_step_function_is_named(pair):
    step = vehicle_step_function(pair[0], StepOptions(scheme="heun"))
    assert step.name() == "tmeasy_vehicle_step"
    assert step.name_in() == ["x", "u", "road", "p_tire", "p_vehicle", "h"]


@pytest.mark.skipif(find_compiler() is None, reason="no C compiler found")
def test_generated_c_builds_and_runs(pair, tmp_path):
    # at -O0 (the C is the benchmark's; -O2 compiles its 345 kB for some 10 s, and the
    # timing is benchmarks/bench_vehicle.py's job)
    ns = vehicle_bench(tmp_path / "c", tire=pair[0], vehicle=pair[1],
                       options=StepOptions(scheme="heun"), calls=200,
                       flags=optimization_flags("O0"))  # fmt: skip
    assert ns["tmeasy_vehicle_step"] > 0 and ns["tmeasy_vehicle_rhs_jac"] > 0
    assert ns["tmeasy_vehicle_step_prepared"] > 0


def test_the_prepared_vehicle_step_is_the_step(pair):
    """hoist on the vehicle: (x, u, q) with q from (road, p_tire, p_vehicle, h)."""
    tire, vehicle = pair
    step = vehicle_step_function(tire, StepOptions(scheme="heun"))
    h = hoist(step, VEHICLE_FIXED)
    fixed = (np.array([0.05, -0.02, 1.0, 0.6]), tire_vector(tire), vehicle_vector(vehicle), 1e-3)
    x = np.array([0.0, 0.0, 0.0, 20.0, 0.1, 0.05, *([60.0] * 4), *([-0.01] * 4), *([0.002] * 4),
                  *([0.001] * 4), -4.0, 0.5])  # fmt: skip
    u = np.array([0.05, 0.0, 0.0, 0.0, 0.0, 2000.0, 2000.0, 1500.0, 1500.0])
    expected = np.array(step(x, u, *fixed)).ravel()
    got = np.array(h.prepared(x, u, h.prepare(*fixed))).ravel()
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-14)
