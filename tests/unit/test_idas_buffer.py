"""IDAS evaluated into NumPy (tmeasy_sym.sim.simulation.call_into_numpy): the numbers
and the failures of the plain call."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from tmeasy_sym.sim.simulation import call_into_numpy
from tmeasy_sym.sundials import captured, failure


def oscillator(grid):
    x, p = ca.SX.sym("x", 2), ca.SX.sym("p", 2)
    dae = {"x": x, "p": p, "ode": ca.vertcat(x[1], -p[0] * x[0] - p[1] * x[1])}
    return ca.integrator("oscillator", "idas", dae, 0.0, grid, {"reltol": 1e-8})


def test_the_buffer_gives_bitwise_the_plain_call():
    grid = np.linspace(0.0, 3.0, 301)[1:]
    integrator, x0, p = oscillator(grid), np.array([1.0, 0.0]), np.array([4.0, 0.1])
    got, stats = call_into_numpy(integrator, x0, p, grid.size)  # before any plain call
    expected = np.array(integrator(x0=x0, p=p)["xf"])
    assert got.shape == (2, 300) and np.array_equal(got, expected)
    assert stats["nsteps"] == integrator.stats()["nsteps"] > 10  # this call's, not stale
    # and the solution it is: x'' + 0.1 x' + 4 x = 0 from (1, 0), at t = 1 s
    w = np.sqrt(4.0 - 0.05**2)
    exact = np.exp(-0.05) * (np.cos(w) + 0.05 / w * np.sin(w))
    assert abs(got[0, 99] - exact) < 1e-6


def test_a_failure_raises_the_plain_calls_error():
    x = ca.SX.sym("x")
    blow_up = ca.integrator("blow_up", "idas", {"x": x, "ode": x**2}, 0.0, [1.0, 2.0],
                            {"max_num_steps": 50})  # fmt: skip
    with pytest.raises(RuntimeError) as err, captured() as lines:
        call_into_numpy(blow_up, np.array([1.0]), np.zeros(0), 2)
    assert failure(err.value, lines).endswith("(IDASolve: IDA_TOO_MUCH_WORK)")
