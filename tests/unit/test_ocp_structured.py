"""Structured NLP derivatives (ocp.core.structured) against CasADi's own on the expanded NLP."""

from __future__ import annotations

import json
import shutil

import casadi as ca
import numpy as np
import pytest

from ocp.core import structured
from ocp.core.options import SolverOptions, TranscriptionOptions
from ocp.core.structured import BlockNlp, selection, structured_nlp
from ocp.problems.braking.problem import BrakingProblem, parameter_vector
from ocp.problems.braking.solve import BrakingSolver
from ocp.problems.braking.transcription import build_parts
from tmeasy_sym.cache import keyed_cache
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire


def _reference(nlp: dict) -> tuple[ca.Function, ca.Function]:
    """CasADi's own nlp_jac_g and nlp_hess_l of the NLP expanded to SX."""
    solver = ca.nlpsol("reference", "ipopt", nlp, {"expand": True, "print_time": False})
    return solver.get_function("nlp_jac_g"), solver.get_function("nlp_hess_l")


def _relative(a, b) -> float:
    a, b = np.asarray(ca.DM(a).full()), np.asarray(ca.DM(b).full())
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def _compare(parts: BlockNlp, x, P, lam_f, lam_g, **options) -> None:
    jac_ref, hess_ref = _reference(parts.nlp())
    ours, _ = structured_nlp(parts, **options)
    g, J = ours["jac_g"](x, P)
    g_ref, J_ref = jac_ref(x, P)
    assert _relative(g, g_ref) <= 1e-10
    assert _relative(J, J_ref) <= 1e-10
    H = ours["hess_lag"](x, P, lam_f, lam_g)
    assert H.sparsity().is_triu()  # the convention of nlpsol's own nlp_hess_l
    assert _relative(H, hess_ref(x, P, lam_f, lam_g)) <= 1e-10


@pytest.mark.parametrize("nodes", [3, 7])
@pytest.mark.parametrize("rate_limited", [False, True])
@pytest.mark.parametrize("degree", [3, 1])
def test_assembled_derivatives_equal_casadis_own(nodes, rate_limited, degree):
    tire, car = paper_tire(), paper_quarter_car()
    parts, layout, _ = build_parts(tire, rate_limited, nodes, degree, (10.0, 3.0), 1e-4)
    rng = np.random.default_rng(nodes + 10 * rate_limited)
    problem = BrakingProblem(v0=20.0, slope_deg=5.0, rate=2e4 if rate_limited else None)
    P = parameter_vector(problem, tire, car) * rng.uniform(0.9, 1.1, parts.p.numel())
    x = rng.uniform(-1.0, 1.0, layout.size)
    x[0] = rng.uniform(0.5, 2.0)  # tf_s: the time copies T_k are the last N - 1 entries
    x[-(nodes - 1) :] = x[0] * rng.uniform(0.9, 1.1, nodes - 1)
    n_g = parts.residuals().numel() + parts.rest.numel()
    _compare(parts, x, P, rng.uniform(0.5, 2.0), rng.normal(size=n_g))


def _toy(args_of):
    """A block (a, b, c) -> (a*b^2 + sin(a*c), c*exp(b)) over N = 4 instances."""
    a, b, c = ca.SX.sym("a"), ca.SX.sym("b"), ca.SX.sym("c")
    block = ca.Function("toy", [a, b, c], [ca.vertcat(a * b**2 + ca.sin(a * c), c * ca.exp(b))])
    w, p = ca.MX.sym("w", 9), ca.MX.sym("p")
    args = args_of(w, p)
    f = ca.sumsqr(w) * p
    return BlockNlp(w=w, p=p, f=f, block=block, args=args, rest=w[0] * w[8], nodes=4)


@pytest.mark.parametrize(
    "args_of",
    [
        # the second block input of every instance is one shared variable w[8]
        lambda w, p: (w[:4].T, w[8], ca.horzcat(p, w[4:7].T)),
        # one variable in two inputs of the same block: its Hessian entries sum
        lambda w, p: (w[:4].T, w[:4].T, 2.0),
    ],
    ids=["shared", "repeated"],
)
@pytest.mark.parametrize("map_mode", ["serial", "unroll"])
def test_blocks_sharing_variables(args_of, map_mode):
    parts = _toy(args_of)
    rng = np.random.default_rng(3)
    x, lam_g = rng.normal(size=9), rng.normal(size=9)
    _compare(parts, x, 0.7, 1.3, lam_g, map_mode=map_mode)


def test_an_argument_that_is_not_a_selection_is_refused():
    w = ca.MX.sym("w", 3)
    with pytest.raises(ValueError, match="single entry"):
        selection(2.0 * w, w)
    with pytest.raises(ValueError, match="not a selection"):
        selection(w * w, w)
    index, offset = selection(ca.vertcat(w[2], 5.0, w[0]), w)
    assert index.tolist() == [2, -1, 0]
    assert float(ca.evalf(offset[1])) == 5.0


def test_both_derivative_paths_stop_alike():
    tire, car = paper_tire(), paper_quarter_car()
    problem = BrakingProblem(v0=20.0, slope_deg=0.0)
    t = TranscriptionOptions(nodes=30)
    distances = []
    for derivatives in ("expanded", "structured"):
        bs = BrakingSolver(tire, transcription=t, solver=SolverOptions(derivatives=derivatives))
        result = bs.solve(problem, tire=tire, car=car)
        assert result.success
        distances.append(result.stopping_distance_m)
    # both converge to tol = 1e-8 on the same NLP: the optima agree far below the mesh error
    assert distances[1] == pytest.approx(distances[0], rel=1e-7)


@pytest.mark.skipif(shutil.which("gcc") is None and shutil.which("cc") is None,
                    reason="needs a C compiler")  # fmt: skip
def test_compiled_blocks_equal_casadis_own():
    _compare(*_small_case(5), jit=True)


@pytest.mark.skipif(shutil.which("gcc") is None and shutil.which("cc") is None,
                    reason="needs a C compiler")  # fmt: skip
def test_the_nlp_through_the_compiled_residual_gives_the_same_values_and_lam_p():
    """Compiled, the NLP's constraints go through the block's compiled residual
    (ocp.core.solve.nlp_and_options): the same g bit for bit, its reverse derivative
    (lam_p's) to rounding; and a whole solve the same stop and multipliers of P."""
    from ocp.core.solve import nlp_and_options

    parts, x, P, _, lam_g = _small_case(7)
    nlp_vm, _ = nlp_and_options(SolverOptions(jit=False), parts)
    nlp_c, _ = nlp_and_options(SolverOptions(jit=True), parts)
    assert not ca.Function("g", [nlp_c["x"], nlp_c["p"]], [nlp_c["g"]]).has_free()
    values = []
    for nlp in (nlp_vm, nlp_c):
        g = nlp["g"]
        f = ca.Function(
            "g_adj", [nlp["x"], nlp["p"]], [g, ca.jtimes(g, nlp["p"], ca.DM(lam_g), True)]
        )
        values.append([np.asarray(v) for v in f(x, P)])
    assert np.array_equal(values[0][0], values[1][0])
    assert np.allclose(values[0][1], values[1][1], rtol=1e-12, atol=1e-12)
    tire, car = paper_tire(), paper_quarter_car()
    problem = BrakingProblem(v0=20.0, slope_deg=-5.0)
    t = TranscriptionOptions(nodes=30)
    results = [
        BrakingSolver(tire, transcription=t, solver=SolverOptions(jit=jit)).solve(
            problem, tire=tire, car=car
        )
        for jit in (False, True)
    ]
    assert results[0].success and results[1].success
    assert results[1].iterations == results[0].iterations
    assert results[1].stopping_distance_m == pytest.approx(
        results[0].stopping_distance_m, rel=1e-12
    )
    lam_p = [r.nlp.lam_p for r in results]
    assert np.any(lam_p[0] != 0) and np.allclose(lam_p[1], lam_p[0], rtol=1e-8, atol=1e-12)


def _small_case(seed: int):
    """(parts, x, P, lam_f, lam_g) of a 3-interval braking NLP at random x and lam_g."""
    tire, car = paper_tire(), paper_quarter_car()
    parts, layout, _ = build_parts(tire, False, 3, 2, (0.0, 0.0), 1e-4)
    rng = np.random.default_rng(seed)
    P = parameter_vector(BrakingProblem(v0=10.0, slope_deg=0.0), tire, car)
    x = rng.uniform(0.2, 1.0, layout.size)
    n_g = parts.residuals().numel() + parts.rest.numel()
    return parts, x, P, 1.0, rng.normal(size=n_g)


def test_an_entry_of_w_shifted_by_a_parameter_is_refused():
    w, p = ca.MX.sym("w", 3), ca.MX.sym("p")
    with pytest.raises(ValueError, match="shifted"):
        selection(ca.vertcat(w[0] + p, w[1]), w)
    index, _ = selection(ca.vertcat(p, w[1]), w)  # an entry of p alone is an offset
    assert index.tolist() == [-1, 1]


@pytest.mark.parametrize("value", ["yes", 1, None])
def test_jit_constraints_takes_true_or_false(value):
    with pytest.raises(ParameterError, match=r"jit_constraints = .*must be True or False"):
        SolverOptions(jit_constraints=value)


def test_the_constraints_stay_in_the_vm_where_asked_or_expanded(monkeypatch):
    """jit_constraints=False and expand=True keep g on the block as given; the default
    takes the compiled residual (an External of the block's name)."""
    from ocp.core.solve import nlp_and_options
    from ocp.core.structured import BlockNlp

    parts, *_ = _small_case(3)
    seen, original = [], BlockNlp.nlp
    monkeypatch.setattr(BlockNlp, "nlp", lambda self, block=None: seen.append(block)
                        or original(self, block))  # fmt: skip
    for options in (SolverOptions(jit_constraints=False), SolverOptions(expand=True),
                    SolverOptions(jit=False), SolverOptions(jit=True)):  # fmt: skip
        nlp_and_options(options, parts)
    assert all(block is None or not block.is_a("External") for block in seen[:3])
    assert seen[3].is_a("External") and seen[3].name() == parts.block.name()


@pytest.mark.parametrize("value", ["yes", 1, None])
def test_jit_takes_true_false_or_auto(value):
    with pytest.raises(ParameterError, match="jit"):
        SolverOptions(jit=value)
    assert SolverOptions().jit == "auto"


@pytest.mark.skipif(shutil.which("gcc") is None and shutil.which("cc") is None,
                    reason="needs a C compiler")  # fmt: skip
def test_a_hessian_compiled_in_pieces_at_o0_equals_casadis_own(monkeypatch, tmp_path, capsys):
    """The large-block path on a small block: pieces of 50 instructions, every source "large"."""
    monkeypatch.setenv("TMEASY_KERNEL_CACHE", str(tmp_path / "kernels"))
    monkeypatch.delenv("TMEASY_QUIET", raising=False)  # the notes are checked below
    monkeypatch.setattr(structured, "PIECE_INSTRUCTIONS", 50)
    monkeypatch.setattr(structured, "LARGE_SOURCE_BYTES", 0)
    monkeypatch.setattr(structured, "_BLOCKS", keyed_cache("test_pieces"))
    _compare(*_small_case(6), jit=True)
    notes = capsys.readouterr().err
    assert "Hessian, part 1 of " in notes and "at -O0" in notes and "at -O2" not in notes
    libraries = sorted((tmp_path / "kernels").glob("ocp-block-*.so"))
    assert len(libraries) >= 3  # the Jacobian and at least two pieces of the Hessian


@pytest.mark.skipif(shutil.which("gcc") is None and shutil.which("cc") is None,
                    reason="needs a C compiler")  # fmt: skip
def test_a_later_process_loads_the_compiled_derivatives_from_the_manifest(monkeypatch, tmp_path):
    """The second build of a block (a new process: an empty in-memory cache) builds nothing:
    the manifest names the libraries; a damaged manifest or library is built again."""
    cache = tmp_path / "kernels"
    monkeypatch.setenv("TMEASY_KERNEL_CACHE", str(cache))
    block = _toy(lambda w, p: (w[:4].T, w[8], 2.0)).block  # a small block: quick compiles
    variables = [0, 1]
    hess_vm = structured.block_functions(block, variables, False)[1]
    # a Hessian in two pieces
    monkeypatch.setattr(structured, "PIECE_INSTRUCTIONS", hess_vm.n_instructions() // 2 + 1)
    rng = np.random.default_rng(1)
    inputs = [rng.uniform(0.2, 1.0, hess_vm.sparsity_in(i).shape) for i in range(hess_vm.n_in())]
    block_inputs = [rng.uniform(0.2, 1.0, block.sparsity_in(i).shape) for i in range(block.n_in())]

    def values(functions):
        jac, hess, J_sp, H_sp, residual = functions
        res, nz = jac(*inputs[:-1])
        return [np.asarray(res), np.asarray(nz), np.asarray(hess(*inputs)),
                J_sp.serialize(), H_sp.serialize(),
                np.asarray(residual.call(block_inputs)[0])]  # fmt: skip

    def fresh():
        monkeypatch.setattr(structured, "_BLOCKS", keyed_cache("test_manifest"))
        return structured.block_functions(block, variables, True)

    built = values(fresh())
    (manifest,) = cache.glob("ocp-block-manifest-*.json")
    assert len(json.loads(manifest.read_text())["hess"]) >= 2
    builds = []
    original = structured._block_functions
    monkeypatch.setattr(structured, "_block_functions",
                        lambda *a: builds.append(a) or original(*a))  # fmt: skip
    loaded = values(fresh())
    assert builds == [] and all(np.array_equal(a, b) for a, b in zip(loaded, built, strict=True))
    # a garbled manifest: built again, and the manifest written again
    manifest.write_text("{not json")
    assert all(np.array_equal(a, b) for a, b in zip(values(fresh()), built, strict=True))
    assert built[-1].tolist() == np.asarray(block.call(block_inputs)[0]).tolist()
    assert len(builds) == 1
    assert json.loads(manifest.read_text())["format"] == structured.MANIFEST_FORMAT
    # a library it names fails its digest: built again (and the library rebuilt)
    library = cache / json.loads(manifest.read_text())["hess"][0][0]
    damaged = library.with_name("damaged")
    damaged.write_bytes(b"damaged")
    damaged.replace(library)  # a new file: this process has the old one mapped
    assert all(np.array_equal(a, b) for a, b in zip(values(fresh()), built, strict=True))
    assert len(builds) == 2
    assert all(np.array_equal(a, b) for a, b in zip(values(fresh()), built, strict=True))
    assert len(builds) == 2  # the manifest serves again


def test_pieces_stack_to_the_function():
    x = ca.SX.sym("x", 4)
    y = ca.SX.sym("y")
    out = ca.vertcat(*[ca.sin(x[i] * y) * ca.exp(x[(i + 1) % 4]) for i in range(4)], x[0] * y)
    F = ca.Function("F", [x, y], [out], ["x", "y"], ["out"])
    parts = structured.pieces(F, max(1, F.n_instructions() // 3))
    assert len(parts) >= 3
    assert structured.pieces(F, F.n_instructions()) == [F]
    args = (np.array([0.3, -1.2, 0.7, 2.0]), 0.9)
    stacked = np.vstack([np.asarray(p(*args)) for p in parts])
    assert np.array_equal(stacked, np.asarray(F(*args)))


@pytest.mark.parametrize("value", ["O4", "fast", "-O2"])
def test_the_large_kernel_level_must_be_a_level(monkeypatch, value):
    monkeypatch.setenv("TMEASY_LARGE_KERNEL_LEVEL", value)
    with pytest.raises(ParameterError, match="TMEASY_LARGE_KERNEL_LEVEL"):
        structured.large_kernel_level()
    monkeypatch.setenv("TMEASY_LARGE_KERNEL_LEVEL", "")
    assert structured.large_kernel_level() == "O0"
