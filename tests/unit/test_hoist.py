"""hoist: a Function split into its fixed part (once) and the rest (every call)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from tmeasy_sym.codegen.fixed_step import (
    STEP_FIXED,
    StepOptions,
    prepared_rhs_jacobian,
    prepared_step,
    rhs_jacobian_function,
    step_function,
)
from tmeasy_sym.codegen.hoist import hoist
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.model.functions import car_vector, tire_vector
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire


def operations(F: ca.Function, op: int) -> int:
    """How many instructions of F's algorithm are the operation ``op``."""
    return sum(F.instruction_id(k) == op for k in range(F.n_instructions()))


@pytest.fixture(scope="module")
def small():
    """f(x, p) = x/p0 + x/3 + sin(p1)*x + x/(p0 + 1/p1) + (x + p0)/x."""
    x, p = ca.SX.sym("x"), ca.SX.sym("p", 2)
    f = x / p[0] + x / 3 + ca.sin(p[1]) * x + x / (p[0] + 1 / p[1]) + (x + p[0]) / x
    return ca.Function("f", [x, p], [f], ["x", "p"], ["f"])


def test_a_small_function_loses_its_fixed_divisions_and_sine(small):
    h = hoist(small, ("p",))
    assert h.prepare.name_in() == ["p"] and h.prepared.name_in() == ["x", "q"]
    # four divisions (1/p1 is CasADi's inverse operation), three of them by fixed values
    assert operations(small, ca.OP_DIV) == 4 and operations(small, ca.OP_INV) == 1
    assert operations(small, ca.OP_SIN) == 1
    # left per call: the one division by x, a varying value
    assert operations(h.prepared, ca.OP_DIV) == 1
    assert operations(h.prepared, ca.OP_INV) == operations(h.prepared, ca.OP_SIN) == 0
    rng = np.random.default_rng(3)
    for x, p0, p1 in rng.uniform(0.5, 2.0, (20, 3)):
        expected = x / p0 + x / 3 + np.sin(p1) * x + x / (p0 + 1 / p1) + (x + p0) / x
        got = float(h.prepared(x, h.prepare([p0, p1])))
        assert got == pytest.approx(expected, rel=1e-14)


def test_unknown_fixed_inputs_are_refused(small):
    with pytest.raises(ParameterError, match="fixed"):
        hoist(small, ("p", "nope"))


@pytest.mark.parametrize(
    ("expression", "fixed", "size"),
    [
        (lambda x, p: x + p, ("p",), 1),  # p read as it is: nothing to extract
        (lambda x, p: 2 * x, ("p",), 1),  # p not read at all
        (lambda x, p: x * ca.sin(p), (), 0),  # nothing fixed: q is empty
    ],
)
def test_a_function_with_nothing_to_extract_is_split_all_the_same(expression, fixed, size):
    x, p = ca.SX.sym("x"), ca.SX.sym("p")
    F = ca.Function("f", [x, p], [expression(x, p)], ["x", "p"], ["y"])
    h = hoist(F, fixed)
    assert h.size == size
    q = h.prepare.call([0.5] if fixed else [])[0]
    args = [3.0, q] if fixed else [3.0, 0.5, q]
    assert float(h.prepared(*args)) == float(F(3.0, 0.5))


def values():
    tire, car = paper_tire(), paper_quarter_car()
    return tire, {"alpha": 0.26, "p_tire": tire_vector(tire), "p_car": car_vector(car), "h": 1e-3}


@pytest.mark.parametrize("scheme", ["linear_trapezoidal", "ros2", "trapezoidal"])
def test_the_prepared_step_is_the_step(scheme):
    tire, fixed = values()
    options = StepOptions(scheme=scheme)
    F, h = step_function(tire, options), prepared_step(tire, options)
    q = h.prepare(*(fixed[n] for n in STEP_FIXED))
    rng = np.random.default_rng(7)
    assert operations(h.prepared, ca.OP_DIV) < operations(F, ca.OP_DIV)
    assert operations(h.prepared, ca.OP_SIN) == 0 < operations(F, ca.OP_SIN)
    for _ in range(50):
        state = rng.uniform([-50, -10, -40, -0.02], [50, 10, 40, 0.02])
        TD, TBmax = rng.uniform(-1500, 1500), rng.uniform(0, 3000)
        expected = np.array(F(state, TD, TBmax, *(fixed[n] for n in STEP_FIXED))).ravel()
        got = np.array(h.prepared(state, TD, TBmax, q)).ravel()
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-15)


def test_the_prepared_jacobian_keeps_its_sparsity_and_values():
    tire, fixed = values()
    F, h = rhs_jacobian_function(tire), prepared_rhs_jacobian(tire)
    assert h.prepared.sparsity_out("jac") == F.sparsity_out("jac")
    q = h.prepare(*(fixed[n] for n in STEP_FIXED[:-1]))
    state = np.array([5.0, 4.0, 14.0, 0.003])
    ode, jac = F(state, 500.0, 0.0, *(fixed[n] for n in STEP_FIXED[:-1]))
    ode_h, jac_h = h.prepared(state, 500.0, 0.0, q)
    np.testing.assert_allclose(np.array(ode_h), np.array(ode), rtol=1e-13)
    np.testing.assert_allclose(np.array(jac_h), np.array(jac), rtol=1e-13, atol=1e-9)


def test_divisions_by_one_varying_value_share_one_division():
    """a/b + c/b + d/b with b = y + 1 varying: one division 2/b, exact scalings."""
    y, p = ca.SX.sym("y"), ca.SX.sym("p", 3)
    b = y + 1
    F = ca.Function("g", [y, p], [p[0] / b + p[1] / b + p[2] / b + y / (y - 3)], ["y", "p"], ["g"])
    h = hoist(F, ("p",))
    assert operations(F, ca.OP_DIV) == 4
    assert operations(h.prepared, ca.OP_DIV) == 2  # 2/b once, y/(y - 3) used once
    rng = np.random.default_rng(5)
    for y0, *p0 in rng.uniform(-0.9, 2.0, (20, 4)):
        expected = (p0[0] + p0[1] + p0[2]) / (y0 + 1) + y0 / (y0 - 3)
        assert float(h.prepared(y0, h.prepare(p0))) == pytest.approx(expected, rel=1e-13)
