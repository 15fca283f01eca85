"""The named CasADi Functions of the model agree with each other."""

from __future__ import annotations

import numpy as np

from tmeasy_sym.model.functions import (
    car_vector,
    quarter_car_function,
    quarter_car_torque_function,
    tire_vector,
)


def test_torque_function_reproduces_the_dry_friction_brake(tire, car):
    brake = quarter_car_function(tire)
    torque = quarter_car_torque_function(tire)
    assert torque.name_in()[2] == "TB" and torque.name_out()[2] == "TB_applied"
    rng = np.random.default_rng(2)
    p_tire, p_car = tire_vector(tire), car_vector(car)
    for _ in range(20):
        state = [
            rng.uniform(0, 30),
            rng.uniform(-5, 20),
            rng.uniform(-20, 70),
            rng.uniform(-1, 1) * 1e-2,
        ]
        TD, TBmax, alpha = rng.uniform(0, 900), rng.uniform(0, 2000), rng.uniform(-0.2, 0.2)
        out = brake(state, TD, TBmax, alpha, p_tire, p_car)
        again = torque(state, TD, out[2], alpha, p_tire, p_car)
        np.testing.assert_array_equal(np.array(again[0]), np.array(out[0]))
        assert float(again[2]) == float(out[2])
