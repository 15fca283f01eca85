"""The vectorized batch kernel (tmeasy_sym.codegen.soa) against single CasADi calls."""

from __future__ import annotations

import math
import platform

import casadi as ca
import numpy as np
import pytest

import tmeasy_sym as tm
from tmeasy_sym.codegen import batch as cbatch
from tmeasy_sym.codegen import kernel_cache as kc
from tmeasy_sym.codegen import soa, soa_emit
from tmeasy_sym.codegen.generate import find_compiler
from tmeasy_sym.model.batch import physical_steady_force_function
from tmeasy_sym.model.functions import steady_force_function, tire_function, tire_vector

pytestmark = pytest.mark.skipif(find_compiler() is None, reason="no C compiler")


def comparisons(F: ca.Function) -> ca.Function:
    """``F``'s inputs -> lhs - rhs of each of its comparisons (where a kink can be)."""
    args = [ca.SX.sym(F.name_in(k), F.size1_in(k)) for k in range(F.n_in())]
    work, diffs = {}, []
    for k in range(F.n_instructions()):
        op, ins, res = F.instruction_id(k), F.instruction_input(k), F.instruction_output(k)
        if op == ca.OP_OUTPUT:
            continue
        if op == ca.OP_INPUT:
            value = args[ins[0]][ins[1]]
        elif op == ca.OP_CONST:
            value = ca.SX(F.instruction_constant(k))
        else:
            value = ca.SX.binary(op, work[ins[0]], work[ins[1]] if len(ins) > 1 else 0)
            if op in (ca.OP_LE, ca.OP_LT):
                diffs.append(work[ins[0]] - work[ins[1]])
        work[res[0]] = value
    return ca.Function("comparisons", args, [ca.vertcat(*diffs)])


def kinks(F: ca.Function, a: np.ndarray, b: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Points of the segment a -> b (rows: points, columns: the varying inputs) where a
    comparison of ``F`` flips, each with its neighbours at 1e-9 relative either side."""
    G, t = comparisons(F), np.linspace(0.0, 1.0, 801)

    def along(u):
        return a[None, :] + np.outer(u, b - a)

    def sign(r, u):
        return np.sign(float(G(*along(np.array([u]))[0], p)[r]))

    diffs = np.array(G.map(t.size)(*along(t).T, p))
    found = []
    for r, row in enumerate(diffs):
        for j in np.flatnonzero(np.diff(np.sign(row)) != 0):
            lo, hi = t[j], t[j + 1]
            for _ in range(50):  # bisection on the sign of comparison r
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if sign(r, mid) == np.sign(row[j]) else (lo, mid)
            found += [lo * (1 - 1e-9), lo, hi, hi * (1 + 1e-9)]
    return along(np.array(found)) if found else np.empty((0, a.size))


def steady_cases(tire, F, n=301, seed=7) -> np.ndarray:
    """Random points, slip 0, tiny slips and the kinks along two segments."""
    rng = np.random.default_rng(seed)
    random = np.column_stack(
        [rng.normal(0, 0.4, n), rng.normal(0, 0.4, n), rng.uniform(0, 2.2, n) * tire.FzN]
    )
    special = np.array([[0.0, 0.0, tire.FzN], [1e-9, 0.0, tire.FzN], [0.0, -1e-7, 0.5 * tire.FzN]])
    p = tire_vector(tire)
    segments = [
        kinks(F, np.array([0.0, 0.0, tire.FzN]), np.array([1.5, 0.4, tire.FzN]), p),
        kinks(F, np.array([-1.2, -0.6, 0.3 * tire.FzN]), np.array([0.0, 0.0, 1.8 * tire.FzN]), p),
    ]
    assert sum(len(k) for k in segments) >= 8  # the kinks are found
    points = np.vstack([random, special, *segments])
    return points[points.shape[0] % 4 == 0 :]  # not a multiple of the vector width


def tire_cases(tire, F, n=203, seed=11) -> np.ndarray:
    rng = np.random.default_rng(seed)
    random = np.column_stack(
        [
            rng.normal(0, 8, n),
            rng.normal(0, 1, n),
            rng.normal(0, 25, n),
            rng.uniform(0, 2, n) * tire.FzN,
            rng.normal(0, 2e-3, n),
            rng.normal(0, 2e-3, n),
            rng.uniform(0.3, 0.5, n),
        ]
    )
    still = np.array([[0.0, 0.0, 0.0, tire.FzN, 0.0, 0.0, 0.45], [0.0, 0.0, 0.0, 0, 1e-3, 0, 0.4]])
    p = tire_vector(tire)
    a = np.array([10.0, -1.0, 33.0, tire.FzN, 1e-3, -1e-3, 0.45])
    b = np.array([10.0, 1.5, 10.0, 0.4 * tire.FzN, -1e-3, 2e-3, 0.45])
    found = kinks(F, a, b, p)
    assert len(found) >= 8
    points = np.vstack([random, still, found])
    return points[points.shape[0] % 4 == 0 :]


def single_calls(F: ca.Function, points: np.ndarray, p: np.ndarray) -> np.ndarray:
    """One CasADi call per point: rows of the outputs."""
    return np.array([[float(v) for v in F(*row, p)] for row in points])


def assert_close(got: np.ndarray, want: np.ndarray, tol: float = 1e-12) -> None:
    """Within tol of each output's scale (its largest magnitude over the points)."""
    scale = np.maximum(np.abs(want).max(axis=0), 1e-300)
    err = np.abs(got - want) / scale
    assert np.all(np.isfinite(got)) and err.max() <= tol, err.max()


@pytest.fixture(params=["paper", "hmmwv"])
def either(request, tire, hmmwv):
    return tire if request.param == "paper" else hmmwv


@pytest.mark.parametrize("normalized", [False, True])
@pytest.mark.parametrize("threads", [1, 2])
def test_steady_forces_are_the_single_calls(either, normalized, threads, monkeypatch):
    monkeypatch.setattr(soa, "MIN_POINTS_PER_THREAD", 16)  # two slices even here
    F = (steady_force_function if normalized else physical_steady_force_function)(either)
    points = steady_cases(either, F)
    assert points.shape[0] % 4 != 0
    want = single_calls(F, points, tire_vector(either))
    got = tm.steady_forces(
        *points.T, tire=either, normalized=normalized, backend="c", threads=threads
    )
    assert_close(np.column_stack(got), want)


@pytest.mark.parametrize("threads", [1, 2])
def test_the_dynamic_tire_is_the_single_calls(either, threads, monkeypatch):
    monkeypatch.setattr(soa, "MIN_POINTS_PER_THREAD", 16)
    F = tire_function(either)
    points = tire_cases(either, F)
    want = single_calls(F, points, tire_vector(either))
    out = tm.tire_forces(*points.T, tire=either, backend="c", threads=threads)
    assert list(out) == list(F.name_out())
    assert_close(np.column_stack(list(out.values())), want)


def test_without_shared_reciprocals_the_kernel_is_bit_identical(hmmwv):
    F = physical_steady_force_function(hmmwv)
    points = steady_cases(hmmwv, F, n=101)
    kernel = soa.soa_batch(F, (0, 1, 2), native=False, fast_math=False, reciprocals=False)
    p = tire_vector(hmmwv)
    got = kernel([*points.T, p], points.shape[0], 1)
    want = single_calls(F, points, p)
    assert np.array_equal(np.column_stack(got), want)


def _loop_of(source: str) -> str:
    return source[source.index("for (i = start") : source.index("return ok")]


def test_the_hmmwv_loop_divides_five_times_a_point(hmmwv):
    F = physical_steady_force_function(hmmwv)
    shared, _ = soa.soa_source(F, (0, 1, 2))
    plain, _ = soa.soa_source(F, (0, 1, 2), reciprocals=False)
    assert _loop_of(shared).count(" / ") == 5  # deferred, shared (25 as CasADi divides)
    assert _loop_of(plain).count(" / ") == 25
    assert _loop_of(shared).count("sqrt(") == _loop_of(plain).count("sqrt(") == 6


def test_a_chain_of_invariant_coefficients_is_one_product_and_one_sum():
    x, p = ca.SX.sym("x"), ca.SX.sym("p", 2)
    F = ca.Function("chain", [x, p], [p[0] * (p[1] + 3.0 * (x / 4.0 - 1.0)) - 2.0, -x - x])
    source, _ = soa.soa_source(F, (0,))
    lines = [line.strip() for line in _loop_of(source).splitlines()]
    assert sum(" * " in line or " + " in line or " - " in line for line in lines) == 2
    xs, pv = np.array([-3.0, 0.0, 0.7, 1e6]), np.array([1.5, -0.25])
    got = np.column_stack(soa.soa_batch(F, (0,))([xs, pv], xs.size, 1))
    want = np.array([[float(v) for v in F(u, pv)] for u in xs])
    assert np.allclose(got, want, rtol=1e-15, atol=1e-15 * np.abs(want).max())


def test_threads_split_the_points_and_agree_exactly(hmmwv, monkeypatch):
    F = tire_function(hmmwv)
    kernel = soa.soa_batch(F, tuple(range(7)))
    points = tire_cases(hmmwv, F, n=997)
    args, n = [*points.T, tire_vector(hmmwv)], points.shape[0]
    one = kernel(args, n, 1)
    monkeypatch.setattr(soa, "MIN_POINTS_PER_THREAD", 1)
    for threads in (2, 3, 7):
        again = kernel(args, n, threads)
        assert all(np.array_equal(a, b) for a, b in zip(one, again, strict=True))


@pytest.mark.parametrize("n", [0, 1, 7, 9])
def test_any_number_of_points(hmmwv, n):
    F = steady_force_function(hmmwv)
    points = steady_cases(hmmwv, F)[:n]
    Fx, Fy = tm.steady_forces(*points.T, tire=hmmwv, normalized=True, backend="c")
    assert Fx.shape == Fy.shape == (n,)
    if n:
        assert_close(np.column_stack([Fx, Fy]), single_calls(F, points, tire_vector(hmmwv)))
    one = tm.steady_forces(0.1, -0.05, 4000.0, tire=hmmwv, normalized=True, backend="c")
    assert isinstance(one[0], float)
    assert one[0] == pytest.approx(float(F(0.1, -0.05, 4000.0, tire_vector(hmmwv))[0]), rel=1e-12)


@pytest.mark.parametrize(
    ("values", "field", "value", "rule"),
    [
        ({"sy": np.zeros(4)}, "sy", "length 4", "length 3 of sx"),
        ({"sx": np.array([0.1, np.nan, 0.2])}, "sx", "nan", "finite (entry 1)"),
        ({"Fz": np.array([1.0, -1.0, 2.0])}, "Fz", "-1.0", ">= 0 (entry 1)"),
        ({"sy": np.full(3, np.inf)}, "sy", "inf", "finite (entry 0)"),
    ],
)
def test_bad_input_names_field_value_and_rule(tire, values, field, value, rule):
    args = {"sx": np.zeros(3), "sy": np.zeros(3), "Fz": np.full(3, 3000.0), **values}
    with pytest.raises(tm.ParameterError) as info:
        tm.steady_forces(**args, tire=tire, backend="c")
    assert info.value.field == field
    assert value in str(info.value) and rule in str(info.value)


def test_a_kernel_call_of_the_wrong_shape_is_refused(tire):
    kernel = soa.soa_batch(steady_force_function(tire), (0, 1, 2))
    p = tire_vector(tire)
    with pytest.raises(tm.ParameterError) as info:
        kernel([np.zeros(5), np.zeros(4), np.zeros(5), p], 5, 1)
    assert info.value.field == "input 1" and "needs 5 x 1" in str(info.value)
    with pytest.raises(tm.ParameterError):
        kernel([np.zeros(5), np.zeros(5), np.zeros(5)], 5, 1)


def test_branch_free_forms_keep_casadi_semantics_for_nan_and_signed_zeros():
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    outs = [
        ca.fmin(x, y),
        ca.fmax(x, y),
        ca.sign(x),
        ca.if_else(x, y, 0.0),
        ca.if_else(x <= y, x, y + 1),
        ca.logic_not(x),
        ca.logic_and(x, y),
        ca.logic_or(x, y),
        x < y,
        x == y,
        ca.fabs(x),
        x / y,
    ]
    F = ca.Function("semantics", [x, y], outs)
    values = [math.nan, -math.inf, -1.5, -0.0, 0.0, 2.0, math.inf]
    a, b = (np.array(v) for v in zip(*[(u, w) for u in values for w in values], strict=True))
    kernel = soa.soa_batch(F, (0, 1))
    got = np.column_stack(kernel([a, b], a.size, 1))
    want = np.vstack([np.array(v) for v in F.map(a.size)(a, b)]).T
    same = (got == want) | (np.isnan(got) & np.isnan(want))
    assert same.all() and np.array_equal(np.signbit(got), np.signbit(want))


def test_an_operation_without_a_c_form_falls_back_to_the_per_point_kernel(monkeypatch):
    x = ca.SX.sym("x")
    F = ca.Function("with_hypot", [x], [ca.hypot(x, 2 * x) + 1])
    monkeypatch.delitem(soa_emit._TEMPLATES, ca.OP_HYPOT)  # as if the emitter had no form for it
    with pytest.raises(soa.SoaUnsupported, match="OP_HYPOT"):
        soa.soa_source(F, (0,))
    kernel = soa.batch_kernel(F, (0,))
    assert isinstance(kernel, cbatch.CompiledBatch)
    assert kernel([np.array([3.0])], 1, 1)[0][0, 0] == pytest.approx(math.hypot(3, 6) + 1)


def test_compiled_once_into_the_cache_with_a_note(monkeypatch, tmp_path, tire, capsys):
    monkeypatch.setenv(cbatch.CACHE_ENV, str(tmp_path))
    monkeypatch.delenv("TMEASY_QUIET", raising=False)
    monkeypatch.delenv(kc.LEVEL_ENV, raising=False)  # the kernel's own level (the suite sets O0)
    F = steady_force_function(tire)
    kernel = soa.soa_batch(F, (0, 1, 2), native=False)
    err = capsys.readouterr().err
    assert "compiling the batch kernel of tmeasy_steady (" in err and "of C at -O3" in err
    assert kernel.path.parent == tmp_path and not kernel.native
    stamp = kernel.path.stat().st_mtime_ns
    again = soa.soa_batch(F, (0, 1, 2), native=False)
    assert again.path == kernel.path and again.path.stat().st_mtime_ns == stamp
    assert capsys.readouterr().err == ""


def test_the_level_variable_sets_every_kernels_level(monkeypatch, tmp_path, tire, capsys):
    monkeypatch.setenv(cbatch.CACHE_ENV, str(tmp_path))
    monkeypatch.delenv("TMEASY_QUIET", raising=False)
    F = steady_force_function(tire)
    monkeypatch.setenv(kc.LEVEL_ENV, "O1")
    one = soa.soa_batch(F, (0, 1, 2), native=False)
    assert "of C at -O1" in capsys.readouterr().err
    monkeypatch.setenv(kc.LEVEL_ENV, "")  # empty: the kernel's own level, an entry of its own
    own = soa.soa_batch(F, (0, 1, 2), native=False)
    assert "of C at -O3" in capsys.readouterr().err and own.path != one.path
    x = [np.array([0.1, -0.3]), np.array([0.2, 0.0]), np.array([3e3, 5e3]), tire_vector(tire)]
    assert all(map(np.array_equal, one(x, 2, 1), own(x, 2, 1)))
    monkeypatch.setenv(kc.LEVEL_ENV, "-O2")
    with pytest.raises(tm.ParameterError) as info:
        soa.soa_batch(F, (0, 1, 2), native=False)
    assert info.value.field == kc.LEVEL_ENV and "must be one of O0, O1, O2, O3" in str(info.value)


def test_bad_options_name_the_field(tire, monkeypatch):
    F = steady_force_function(tire)
    with pytest.raises(tm.ParameterError) as info:
        soa.soa_batch(F, (0, 1, 2), native="yes")
    assert info.value.field == "native"
    monkeypatch.setenv(soa.FAST_MATH_ENV, "0")
    assert soa._flag(None, soa.FAST_MATH_ENV, "fast_math") is False


@pytest.mark.skipif(
    platform.machine() not in ("x86_64", "AMD64") or "clang" in (find_compiler() or ""),
    reason="the native opt-in reads GCC's -march=native on x86-64",
)
def test_native_is_an_opt_in_with_its_own_cache_entry(tire, monkeypatch):
    F = steady_force_function(tire)
    default = soa.soa_batch(F, (0, 1, 2), native=False)
    monkeypatch.setenv(soa.NATIVE_ENV, "1")
    native = soa.soa_batch(F, (0, 1, 2))
    assert native.native and native.path != default.path
    points = steady_cases(tire, F, n=64)
    p = tire_vector(tire)
    a = default([*points.T, p], points.shape[0], 1)
    b = native([*points.T, p], points.shape[0], 1)
    assert_close(np.column_stack(b), np.column_stack(a))


def test_recycled_output_memory_never_overwrites_a_held_result(hmmwv, monkeypatch):
    F = tire_function(hmmwv)
    kernel = soa.soa_batch(F, tuple(range(7)))
    monkeypatch.setattr(kernel.blocks, "min_size", 1)  # recycle even these small blocks
    points = tire_cases(hmmwv, F, n=61)
    args, n = [*points.T, tire_vector(hmmwv)], points.shape[0]
    held = kernel(args, n, 1)[0][::2, 0]  # a slice of one output keeps the block
    copy = held.copy()
    other = kernel([*(points[::-1].T), tire_vector(hmmwv)], n, 1)
    assert not np.shares_memory(held, other[0]) and np.array_equal(held, copy)
    address = other[0].__array_interface__["data"][0]
    del other
    again = kernel(args, n, 1)  # the dropped block comes back
    assert again[0].__array_interface__["data"][0] == address
    assert np.array_equal(again[0][::2, 0], copy)


def test_without_openmp_python_threads_split_the_points(monkeypatch, tmp_path, tire):
    from tmeasy_sym.codegen import kernel_cache

    monkeypatch.setenv(cbatch.CACHE_ENV, str(tmp_path))
    monkeypatch.setattr(kernel_cache, "OPENMP_FLAG", "-fno-such-openmp-flag")
    F = steady_force_function(tire)
    kernel = soa.soa_batch(F, (0, 1, 2))
    assert kernel.openmp is False  # the flag was refused, the loop compiled without it
    points = steady_cases(tire, F, n=97)
    args, n = [*points.T, tire_vector(tire)], points.shape[0]
    one = kernel(args, n, 1)
    monkeypatch.setattr(soa, "MIN_POINTS_PER_THREAD", 8)
    two = kernel(args, n, 3)
    assert all(np.array_equal(a, b) for a, b in zip(one, two, strict=True))
    assert_close(np.column_stack(two), single_calls(F, points, tire_vector(tire)))


def test_fast_math_is_an_opt_in_close_to_the_single_calls(hmmwv, monkeypatch):
    F = physical_steady_force_function(hmmwv)
    monkeypatch.setenv(soa.FAST_MATH_ENV, "1")
    kernel = soa.soa_batch(F, (0, 1, 2), native=False)
    assert kernel.fast_math and not soa.soa_batch(F, (0, 1, 2), fast_math=False).fast_math
    points = steady_cases(hmmwv, F, n=101)
    p = tire_vector(hmmwv)
    got = kernel([*points.T, p], points.shape[0], 1)
    assert_close(np.column_stack(got), single_calls(F, points, p), tol=1e-9)


def test_a_vectorized_kernel_that_does_not_compile_falls_back_with_one_note(
    monkeypatch, tmp_path, tire
):
    from tmeasy_sym.codegen.kernel_cache import KernelFallbackWarning

    monkeypatch.setenv(cbatch.CACHE_ENV, str(tmp_path))
    monkeypatch.setattr(soa_emit, "_TEMPLATE", "#error refused\n" + soa_emit._TEMPLATE)
    F = steady_force_function(tire)
    with pytest.warns(KernelFallbackWarning, match="per-point C kernel"):
        kernel = soa.batch_kernel(F, (0, 1, 2))
    assert isinstance(kernel, cbatch.CompiledBatch)
    points = steady_cases(tire, F, n=33)
    got = kernel([*points.T, tire_vector(tire)], points.shape[0], 1)
    assert_close(np.column_stack(got), single_calls(F, points, tire_vector(tire)))


@pytest.mark.parametrize("threads", [1, 2])
def test_the_kernel_finds_bad_entries_as_it_reads_them(tire, threads, monkeypatch):
    monkeypatch.setattr(soa, "MIN_POINTS_PER_THREAD", 8)
    F = steady_force_function(tire)
    kernel = soa.soa_batch(F, (0, 1, 2))
    points = steady_cases(tire, F, n=61)
    n, p = points.shape[0], tire_vector(tire)
    assert kernel.checked([*points.T, p], n, threads, (2,))[1] is False
    for column, value, rule in [(0, np.nan, ()), (1, -np.inf, ()), (2, -1.0, (2,))]:
        bad = points.copy()
        bad[n - 3, column] = value
        assert kernel.checked([*bad.T, p], n, threads, rule)[1] is True
    negative = points.copy()
    negative[5, 0] = -3.0  # a negative slip is no fault
    assert kernel.checked([*negative.T, p], n, threads, (2,))[1] is False


@pytest.mark.parametrize("backend", ["c", "c-calls", "map"])
def test_every_backend_names_a_bad_entry_and_a_number_beside_empty_arrays(tire, backend):
    with pytest.raises(tm.ParameterError) as info:
        tm.steady_forces(np.zeros(0), np.nan, 3000.0, tire=tire, backend=backend)
    assert info.value.field == "sy"
    values = [np.full(9, 0.45) for _ in range(7)]
    values[3][6] = -1.0  # Fz
    with pytest.raises(tm.ParameterError) as info:
        tm.tire_forces(*values, tire=tire, backend=backend)
    assert info.value.field == "Fz" and "entry 6" in str(info.value)
    values[3][6], values[6][8] = 3000.0, np.inf  # rD
    with pytest.raises(tm.ParameterError) as info:
        tm.tire_forces(*values, tire=tire, backend=backend)
    assert info.value.field == "rD" and "entry 8" in str(info.value)
