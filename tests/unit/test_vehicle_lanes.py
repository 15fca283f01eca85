"""The vehicle's lane kernel (codegen.vehicle_lanes) against the step of codegen.vehicle."""

from __future__ import annotations

import ctypes

import casadi as ca
import numpy as np
import pytest

from tmeasy_sym.codegen import soa_emit
from tmeasy_sym.codegen.fixed_step import StepOptions, block_solver
from tmeasy_sym.codegen.generate import find_compiler
from tmeasy_sym.codegen.vehicle import bench_point, vehicle_ode_function, vehicle_step_function
from tmeasy_sym.codegen.vehicle_lanes import (
    LANE_SCHEMES,
    WHEEL_INPUTS,
    implicit_parts,
    lanes_bench,
    lanes_source,
    vehicle_lanes,
    vehicle_parts,
)
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.model.functions import tire_vector
from tmeasy_sym.params.sets import paper_tire
from tmeasy_sym.params.tires import load_tire
from tmeasy_sym.params.vehicles import load_vehicle, vehicle_vector

H = 1e-3
ROAD = np.array([0.05, -0.02, 1.0, 0.6])  # slopes, mu-split


@pytest.fixture(scope="module")
def pair():
    vehicle = load_vehicle("hmmwv")
    return load_tire(vehicle.tire), vehicle


@pytest.fixture(scope="module")
def kernel(pair):
    if find_compiler() is None:
        pytest.skip("no C compiler found")
    return vehicle_lanes(pair[0], implicit=True)


def casadi_step(tire, scheme: str, solver: str = "blocks"):
    """The step the lane kernel's ``scheme`` is: codegen.vehicle's (W by its wheel blocks)."""
    return vehicle_step_function(tire, StepOptions(scheme=scheme), solver=solver)


@pytest.fixture(scope="module")
def steps(pair):
    return {s: casadi_step(pair[0], s) for s in LANE_SCHEMES}


def states(n: int, seed: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """n states (24 x n) and controls (9 x n): driving, braking, steering, slipping,
    one at stand-still, one spinning backwards."""
    rng = np.random.default_rng(seed)
    X = np.zeros((24, n))
    X[0:3] = rng.normal(0, [[50.0], [20.0], [2.0]], (3, n))
    X[3] = rng.uniform(-2.0, 30.0, n)
    X[4:6] = rng.normal(0, [[0.5], [0.2]], (2, n))
    X[6:10] = X[3] / 0.47 * rng.uniform(0.7, 1.3, (4, n))
    X[10:22] = rng.normal(0, 2e-3, (12, n))
    X[22:24] = rng.normal(0, [[3.0], [1.0]], (2, n))
    U = np.zeros((9, n))
    U[0] = rng.normal(0, 0.05, n)
    U[1:5] = rng.uniform(-200.0, 800.0, (4, n))
    U[5:9] = rng.uniform(0.0, 3000.0, (4, n))
    X[3:10, 0] = 0.0  # stand-still
    X[6:10, 1] = -5.0  # wheels spinning backwards
    return X, U


def assert_close(got: np.ndarray, want: np.ndarray, tol: float = 1e-12) -> None:
    """Within tol of each state's magnitude (its largest over the vehicles, at least 1e-300)."""
    scale = np.maximum(np.abs(want).max(axis=1, keepdims=True), 1e-300)
    err = np.abs(got - want) / scale
    assert np.all(np.isfinite(got)) and err.max() <= tol, err.max()


def test_the_parts_are_the_right_hand_side(pair):
    """post(wheel over pre's four columns) is the ode of the vehicle (CasADi, no C)."""
    tire, vehicle = pair
    pre, wheel, post = vehicle_parts(tire)
    ode = vehicle_ode_function(tire)
    pt, pv = tire_vector(tire), vehicle_vector(vehicle)
    X, U = states(4)
    for i in range(X.shape[1]):
        w, g = (np.array(a).ravel() for a in pre(X[:, i], U[:, i], ROAD, pv))
        W = w.reshape(len(WHEEL_INPUTS), 4)
        o = np.column_stack([np.array(wheel(W[:, j], pt, pv)).ravel() for j in range(4)])
        got = np.array(post(X[:, i], U[:, i], g, o.ravel(), pv)).ravel()
        want = np.array(ode(X[:, i], U[:, i], ROAD, pt, pv)[0]).ravel()
        np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-12)


def implicit_step(parts, pre, x, u, road, pt, pv, h) -> np.ndarray:
    """The linearly implicit step of implicit_parts in CasADi: the lanes one by one."""
    wheel_jac, mid, elim, final = parts
    w = np.array(pre(x, u, road, pv)[0]).reshape(len(WHEEL_INPUTS), 4)
    tires = [wheel_jac(w[:, i], pt, pv) for i in range(4)]
    o, j = (np.column_stack([np.array(t[k]).ravel() for t in tires]) for k in (0, 1))
    f, s0, fz, p, fo_z, fo_r = (np.array(a).ravel() for a in mid(x, u, o.ravel(), road, pv, h))
    lanes = [a.reshape(-1, 4) for a in (fo_z, fo_r, p, fz)]
    out = [elim(j[:, i], *(a[:, i] for a in lanes), h) for i in range(4)]
    sc, rc, d, qz = (np.column_stack([np.array(e[k]).ravel() for e in out]) for k in range(4))
    return np.array(final(x, f, s0, sc.ravel(), rc.ravel(), d.ravel(), qz.ravel(), h)).ravel()


@pytest.mark.parametrize("h", [H, 0.05])
def test_the_implicit_parts_are_the_linearly_implicit_step(pair, steps, h):
    """wheel_jac, mid, elim and final (CasADi, no C): the step of codegen.vehicle with W
    by its wheel blocks, at h = 1 ms and at a step 50 times that."""
    tire, vehicle = pair
    parts, pre = implicit_parts(tire), vehicle_parts(tire)[0]
    pt, pv = tire_vector(tire), vehicle_vector(vehicle)
    X, U = states(6, seed=4)
    want = np.column_stack([
        np.array(steps["linear_trapezoidal"](X[:, i], U[:, i], ROAD, pt, pv, h)).ravel()
        for i in range(6)
    ])  # fmt: skip
    got = np.column_stack([implicit_step(parts, pre, X[:, i], U[:, i], ROAD, pt, pv, h)
                           for i in range(6)])  # fmt: skip
    assert_close(got, want)


@pytest.mark.parametrize("scheme", LANE_SCHEMES)
def test_one_step_is_the_casadi_step(kernel, steps, pair, scheme):
    tire, vehicle = pair
    pt, pv = tire_vector(tire), vehicle_vector(vehicle)
    q = kernel.prepare(ROAD, pt, pv, H)
    X, U = states(9)
    want = np.column_stack(
        [np.array(steps[scheme](X[:, i], U[:, i], ROAD, pt, pv, H)).ravel() for i in range(9)]
    )
    got = np.column_stack([kernel.step(X[:, i], U[:, i], q, scheme) for i in range(9)])
    assert_close(got, want)


@pytest.mark.parametrize("scheme", LANE_SCHEMES)
def test_the_batch_is_single_steps(kernel, pair, scheme):
    """7 vehicles (a block of 4 and 3 alone), 3 steps, 2 threads: the single steps."""
    tire, vehicle = pair
    q = kernel.prepare(ROAD, tire_vector(tire), vehicle_vector(vehicle), H)
    X, U = states(7, seed=5)
    want = X.copy()
    for _ in range(3):
        want = np.column_stack([kernel.step(want[:, i], U[:, i], q, scheme) for i in range(7)])
    got = kernel.batch(X, U, q, 3, scheme=scheme, threads=2)
    assert_close(got, want)
    assert_close(kernel.batch(X, U, q, 0, scheme=scheme), X)


@pytest.mark.parametrize("tire_name", ["hmmwv", "paper"])
def test_a_stiff_step_needs_the_jacobian(kernel, pair, tire_name):
    """h = 50 ms, where the explicit steps are far off: the linearly implicit step is
    the CasADi step with W by its blocks and with W dense (another solver of the
    same W), and far from explicit Euler's (the step W^-1 f with J = 0): a wrong
    Jacobian would show.  Stand-still (vehicle 0) included."""
    tire = pair[0] if tire_name == "hmmwv" else paper_tire()
    lanes = kernel if tire_name == "hmmwv" else vehicle_lanes(tire, implicit=True)
    h, pt, pv = 0.05, tire_vector(tire), vehicle_vector(pair[1])
    q = lanes.prepare(ROAD, pt, pv, h)
    X, U = states(6, seed=21)
    got = np.column_stack([lanes.step(X[:, i], U[:, i], q, "linear_trapezoidal")
                           for i in range(6)])  # fmt: skip
    for solver in ("dense", "blocks"):
        step = casadi_step(tire, "linear_trapezoidal", solver)
        want = np.column_stack(
            [np.array(step(X[:, i], U[:, i], ROAD, pt, pv, h)).ravel() for i in range(6)]
        )
        # the dense solver (QR of the 20 x 20 block) is 2e-11 off the blocks' step itself
        assert_close(got, want, 1e-10 if solver == "dense" else 1e-12)
    euler = np.column_stack([lanes.step(X[:, i], U[:, i], q, "explicit_euler") for i in range(6)])
    scale = np.abs(got).max(axis=1)
    assert (np.abs(euler - got).max(axis=1) > 1e-2 * scale).sum() >= 8


def test_the_lu_block_solver_is_the_qr_one():
    """block_solver(W, "lu") (the implicit step's Schur complement): a 6 x 6 block with
    structural zeros and fill-in, and a 1 x 1 block coupled to it, solved as by QR."""
    rng = np.random.default_rng(7)
    pattern = rng.uniform(size=(7, 7)) < 0.6
    pattern[6, :6] = False  # the last state alone, read by the others
    values = np.where(pattern, rng.normal(0, 0.3, (7, 7)), 0.0) + np.eye(7)
    Wsym = ca.SX.sym("w", ca.Sparsity.dense(7, 7))
    rows, cols = np.nonzero(pattern | np.eye(7, dtype=bool))
    W = ca.SX(ca.Sparsity.triplet(7, 7, rows.tolist(), cols.tolist()), 0)
    for i, j in zip(rows, cols, strict=True):
        W[i, j] = Wsym[i, j]
    assert list(W.sparsity().btf()[3]) == [0, 1, 7]  # the 1 x 1 block, then a 6 x 6 with zeros
    b = ca.SX.sym("b", 7)
    solve = {f: ca.Function(f, [Wsym, b], [block_solver(W, f)(b)]) for f in ("qr", "lu")}
    rhs = rng.normal(size=7)
    want = np.linalg.solve(values, rhs)
    for f in ("qr", "lu"):
        np.testing.assert_allclose(np.array(solve[f](values, rhs)).ravel(), want, rtol=1e-12)
    with pytest.raises(ParameterError, match="factorization"):
        block_solver(W, "cholesky")


def test_the_threads_share_the_blocks_and_agree_bit_for_bit(kernel, pair):
    """45 vehicles (11 blocks of 4 in structures of arrays and one alone), 4 steps: the
    same on 1 and 2 threads (the dynamic schedule deals the blocks out), and each
    vehicle's the same as its single steps."""
    tire, vehicle = pair
    q = kernel.prepare(ROAD, tire_vector(tire), vehicle_vector(vehicle), H)
    X, U = states(45, seed=9)
    one = kernel.batch(X, U, q, 4, threads=1)
    np.testing.assert_array_equal(kernel.batch(X, U, q, 4, threads=2), one)
    for i in (0, 5, 22, 44):
        x = X[:, i]
        for _ in range(4):
            x = kernel.step(x, U[:, i], q)
        np.testing.assert_array_equal(one[:, i], x)


def test_the_batch_takes_a_q_per_vehicle(kernel, steps, pair):
    """Each vehicle its own road and step size: two steps of the CasADi step each."""
    tire, vehicle = pair
    pt, pv = tire_vector(tire), vehicle_vector(vehicle)
    X, U = states(5, seed=8)
    roads = [ROAD * [1.0, 1.0, 1.0, 1.0], [0.0, 0.1, 0.8, 0.8], ROAD, [-0.1, 0.0, 1.0, 0.3], ROAD]
    hs = [H, 2e-3, 5e-4, H, H]
    Q = np.vstack([kernel.prepare(r, pt, pv, h) for r, h in zip(roads, hs, strict=True)])
    want = []
    for i in range(5):
        x = X[:, i]
        for _ in range(2):
            x = np.array(steps["heun"](x, U[:, i], roads[i], pt, pv, hs[i])).ravel()
        want.append(x)
    assert_close(kernel.batch(X, U, Q, 2, threads=2), np.column_stack(want))


def test_wrong_shapes_are_refused(kernel, pair):
    tire, vehicle = pair
    q = kernel.prepare(ROAD, tire_vector(tire), vehicle_vector(vehicle), H)
    X, U = states(3)
    with pytest.raises(ParameterError, match="scheme"):
        kernel.step(X[:, 0], U[:, 0], q, "explicit_rk4")
    with pytest.raises(ParameterError, match="U"):
        kernel.batch(X, U[:, :2], q)
    with pytest.raises(ParameterError, match="q"):
        kernel.batch(X, U, q[:-1])
    with pytest.raises(ParameterError, match="k"):
        kernel.batch(X, U, q, -1)
    with pytest.raises(ParameterError, match="h"):
        kernel.prepare(ROAD, tire_vector(tire), vehicle_vector(vehicle), 0.0)


@pytest.mark.parametrize("scheme", LANE_SCHEMES)
def test_the_paper_tire_steps_as_the_casadi_step(pair, scheme):
    """Another tire structure (isotropic, no load dependence), other divisions deferred."""
    if find_compiler() is None:
        pytest.skip("no C compiler found")
    tire, vehicle = paper_tire(), pair[1]
    kernel = vehicle_lanes(tire, implicit=scheme == "linear_trapezoidal")
    pt, pv = tire_vector(tire), vehicle_vector(vehicle)
    q = kernel.prepare(ROAD, pt, pv, H)
    X, U = states(9, seed=13)
    step = casadi_step(tire, scheme)
    want = np.column_stack(
        [np.array(step(X[:, i], U[:, i], ROAD, pt, pv, H)).ravel() for i in range(9)]
    )
    got = np.column_stack([kernel.step(X[:, i], U[:, i], q, scheme) for i in range(9)])
    assert_close(got, want)


def test_the_explicit_kernel_steps_as_the_implicit_one_and_refuses_its_scheme(kernel, pair):
    """vehicle_lanes without ``implicit``: no implicit step in its C, Euler and Heun
    (single and batch) bit for bit the implicit kernel's, linear_trapezoidal refused."""
    tire, vehicle = pair
    explicit = vehicle_lanes(tire)
    assert kernel.implicit and not explicit.implicit and explicit.nq < kernel.nq
    assert not hasattr(explicit._library, "tmeasy_lanes_linear_trapezoidal")
    assert len(lanes_source(tire)[0]) < 0.5 * len(lanes_source(tire, implicit=True)[0])
    pt, pv = tire_vector(tire), vehicle_vector(vehicle)
    q, qi = explicit.prepare(ROAD, pt, pv, H), kernel.prepare(ROAD, pt, pv, H)
    np.testing.assert_array_equal(q, qi[: q.size])
    X, U = states(6, seed=8)
    for scheme in ("explicit_euler", "heun"):
        for x, u in zip(X.T, U.T, strict=True):
            np.testing.assert_array_equal(
                explicit.step(x, u, q, scheme), kernel.step(x, u, qi, scheme)
            )
        np.testing.assert_array_equal(
            explicit.batch(X, U, q, 2, scheme=scheme), kernel.batch(X, U, qi, 2, scheme=scheme)
        )
    for call in (lambda: explicit.step(X[:, 0], U[:, 0], q, "linear_trapezoidal"),
                 lambda: explicit.batch(X, U, q, 1, scheme="linear_trapezoidal")):  # fmt: skip
        with pytest.raises(ParameterError, match="implicit=True"):
            call()


def _divisions(lines) -> int:
    return sum(line.count(" / ") for line in lines)


def test_deferred_divisions_leave_one_where_the_value_is_needed():
    """((a/b)/c + d/e) / f read by a square root and a product: one division, not four."""
    x = ca.SX.sym("x", 6)
    y = ((x[0] / x[1]) / x[2] + x[3] / x[4]) / x[5]
    F = ca.Function("f", [x], [ca.sqrt(y) + y * y])
    steps = soa_emit._instruction_steps(F, lambda k, j: (f"x[{j}]", False), lambda k, j: (k, j))
    write = lambda key, value: f"out = {value};"  # noqa: E731
    (cut,) = soa_emit._division_plan(steps, set())  # y, the last division
    assert next(step[1] for step in steps if step[0] == cut) == ca.OP_DIV
    _, plain = soa_emit.straight_lines(F, lambda k, j: (f"x[{j}]", False), write, [(0, 0)])
    _, deferred = soa_emit.straight_lines(
        F, lambda k, j: (f"x[{j}]", False), write, [(0, 0)], fractions=8
    )
    assert (_divisions(plain), _divisions(deferred)) == (4, 1)


def test_the_hmmwv_tire_divides_12_times_not_22(pair):
    """The wheel's loop of the lane kernel: the divisions left by the plan (soa_emit),
    two pairs a / b and b / a of them made by one division each."""
    source = lanes_source(pair[0])[0]
    wheel = source[source.index("#define LANES_WHEEL_BODY") : source.index("LANES_WHEELS(lanes")]
    assert _divisions(wheel.split("\\\n")) == 12


def test_powers_of_two_are_carried_as_scales_and_multiplied_out_once():
    """0.5 * (2 * x) is x, 2 / d then 0.5 * is 1 / d: no multiplication of them is made,
    and the values are those of the lines as written, bit for bit."""
    before = ["const double c2 = 2.0;", "const double h = 0.5;", "const double k = 3.0;"]
    body = [
        "const double a = x * c2;",
        "const double b = h * a;",
        "const double r = c2 / d;",
        "const double p = y * r;",
        "const double s = p * k + a - b * c2;",
        "const double t = (b <= s) ? s : p;",
        "o[0] = t;",
    ]
    out = soa_emit.scaled_lines(before, body)
    assert not [line for line in out if "c2" in line or "h *" in line]

    def run(lines):
        env = {"x": 0.3, "y": -1.7, "d": 0.7, "c2": 2.0, "h": 0.5, "k": 3.0, "o": [0.0]}
        for line in lines:
            line = line.removeprefix("const double ").rstrip(";")
            name, expr = line.split(" = ", 1)
            if "?" in expr:
                cond, rest = expr.split(" ? ")
                a, b = rest.split(" : ")
                expr = f"({a} if {cond} else {b})"
            exec(f"{name} = {expr}", {}, env)
        return env["o"][0]

    assert run(out) == run(body)


def test_a_quotient_and_its_inverse_are_one_division():
    body = ["const double x = a / b;", "const double z = x + c;", "const double y = b / a;"]
    out = soa_emit.paired_quotients(body)
    assert _divisions(out) == 1
    env = {"a": 0.3, "b": -1.7, "c": 2.5}
    for line in out:
        name, expr = line.removeprefix("const double ").rstrip(";").split(" = ")
        env[name] = eval(expr, {}, env)
    assert env["x"] == pytest.approx(0.3 / -1.7, rel=4e-16)
    assert env["y"] == pytest.approx(-1.7 / 0.3, rel=4e-16)


def test_the_kernels_sine_and_cosine_are_libms_to_an_ulp_of_one(kernel):
    """lanes_sincos (the yaw and steering angles): a vector of them, and one at a time."""
    rng = np.random.default_rng(2)
    a = np.concatenate([
        rng.uniform(-4.0, 4.0, 4000), rng.uniform(-1e5, 1e5, 4000), np.linspace(-10, 10, 2001),
        [0.0, np.pi / 4, np.pi / 2, np.pi, 1e5 + 1.0, 1e300, np.nan, np.inf],
    ])  # fmt: skip
    pointer = ctypes.POINTER(ctypes.c_double)

    def sincos(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x = np.ascontiguousarray(x)
        c, s = np.empty_like(x), np.empty_like(x)
        kernel._library.tmeasy_lanes_sincos(
            x.size, x.ctypes.data_as(pointer), c.ctypes.data_as(pointer), s.ctypes.data_as(pointer)
        )
        return c, s

    c, s = sincos(a)
    finite = np.isfinite(a)
    assert np.abs(c[finite] - np.cos(a[finite])).max() <= 2.3e-16
    assert np.abs(s[finite] - np.sin(a[finite])).max() <= 2.3e-16
    assert np.isnan(c[~finite]).all() and np.isnan(s[~finite]).all()
    for i in np.flatnonzero(finite)[::97]:  # the lanes of a vector are the single calls
        one = sincos(a[i : i + 1])
        assert (one[0][0], one[1][0]) == (c[i], s[i])


def test_the_benchmark_builds_its_programs_in_a_folder_it_makes(tmp_path, pair):
    """lanes_bench (benchmarks/bench_vehicle.py's lane rows) in a folder not yet there."""
    if find_compiler() is None:
        pytest.skip("no C compiler found")
    tire, vehicle = pair
    x, u = bench_point(vehicle)
    out = tmp_path / "not" / "yet"
    ns = lanes_bench(out, tire=tire, vehicle=vehicle, x=x, u=u, calls=40, vehicles=8, steps=2)
    assert sorted(p.name for p in out.iterdir()) == ["explicit", "implicit"]
    keys = [f"tmeasy_lanes_{s}" for s in ("euler", "heun", "linear_trapezoidal")]
    keys += [f"batch_{s}_{t}" for s in ("euler", "heun") for t in (1, 2)]
    assert sorted(ns) == sorted(keys)
    assert all(np.isfinite(v) and v > 0 for v in ns.values())
