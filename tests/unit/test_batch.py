"""Batched evaluation (tmeasy_sym.model.batch, tmeasy_sym.codegen.batch)."""

from __future__ import annotations

import numpy as np
import pytest

import tmeasy_sym as tm
from tests import reference as ref
from tmeasy_sym.cli.forces import normalizing_factors_at
from tmeasy_sym.codegen import batch as cbatch
from tmeasy_sym.codegen import kernel_cache
from tmeasy_sym.codegen.generate import find_compiler
from tmeasy_sym.model.functions import steady_force_function, tire_function, tire_vector

BACKENDS = ("c", "exact", "map", "thread", "loop", "auto")
needs_cc = pytest.mark.skipif(find_compiler() is None, reason="no C compiler")


def steady_points(tire, n=257, seed=3):
    rng = np.random.default_rng(seed)
    sxN = rng.normal(scale=0.5, size=n)
    syN = rng.normal(scale=0.5, size=n)
    Fz = rng.uniform(0.0, 2.2 * tire.FzN, size=n)
    sxN[:3], syN[:3], Fz[:3] = (0.0, 1e-9, -2.0), (0.0, 0.0, 0.4), (0.0, tire.FzN, 0.0)
    return sxN, syN, Fz


def tire_points(tire, n=193, seed=5):
    rng = np.random.default_rng(seed)
    return (
        rng.normal(scale=8.0, size=n),
        rng.normal(scale=1.0, size=n),
        rng.normal(scale=25.0, size=n),
        rng.uniform(0.0, 2.0 * tire.FzN, size=n),
        rng.normal(scale=2e-3, size=n),
        rng.normal(scale=2e-3, size=n),
        rng.uniform(0.3, 0.5, size=n),
    )


def close(a, b, rel=1e-12):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return np.all(np.abs(a - b) <= rel * np.maximum(np.abs(b), 1e-300) + 1e-300)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("which", ["paper", "hmmwv"])
def test_steady_forces_are_the_single_calls(backend, which, tire, hmmwv):
    tire = tire if which == "paper" else hmmwv
    if backend == "c" and find_compiler() is None:
        pytest.skip("no C compiler")
    sxN, syN, Fz = steady_points(tire)
    F, p = steady_force_function(tire), tire_vector(tire)
    points = zip(sxN, syN, Fz, strict=True)
    single = np.array([[float(v) for v in F(a, b, c, p)] for a, b, c in points])
    Fx, Fy = tm.steady_forces(sxN, syN, Fz, tire=tire, normalized=True, backend=backend, threads=2)
    assert Fx.shape == Fy.shape == (sxN.size,)
    assert close(Fx, single[:, 0]) and close(Fy, single[:, 1])


@pytest.mark.parametrize("backend", ["c", "map"])
def test_steady_forces_match_the_independent_transcription(backend, hmmwv):
    if backend == "c" and find_compiler() is None:
        pytest.skip("no C compiler")
    # Loads above 0 and slips outside the smoothing width eps_s, where the
    # reference (the model by hand, tests/reference.py) has no smoothing.
    rng = np.random.default_rng(11)
    angle, size = rng.uniform(0, 2 * np.pi, 40), rng.uniform(0.02, 2.0, 40)
    sxN, syN = size * np.cos(angle), size * np.sin(angle)
    Fz = rng.uniform(0.2, 2.2, 40) * hmmwv.FzN
    Fx, Fy = tm.steady_forces(sxN, syN, Fz, tire=hmmwv, normalized=True, backend=backend)
    points = zip(sxN, syN, Fz, strict=True)
    expected = np.array([ref.steady_forces(hmmwv, a, b, c) for a, b, c in points])
    assert np.allclose(Fx, expected[:, 0], rtol=1e-6, atol=1e-6)
    assert np.allclose(Fy, expected[:, 1], rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("backend", ["c", "map", "loop"])
def test_physical_slips_are_read_as_tmeasy_forces_reads_them(backend, hmmwv):
    """sxN = sx/hx, syN = sy/hy with hx, hy at each load (the route of ``tmeasy forces``:
    cli.forces.normalizing_factors_at, then single calls of steady_force_function)."""
    if backend == "c" and find_compiler() is None:
        pytest.skip("no C compiler")
    sx, sy, Fz = steady_points(hmmwv, n=60, seed=8)
    Fx, Fy = tm.steady_forces(sx, sy, Fz, tire=hmmwv, backend=backend)
    F, p = steady_force_function(hmmwv), tire_vector(hmmwv)
    for i in range(sx.size):
        hx, hy = normalizing_factors_at(hmmwv, Fz[i])
        expected = [float(v) for v in F(sx[i] / hx, sy[i] / hy, Fz[i], p)]
        assert close(Fx[i], expected[0], rel=1e-11) and close(Fy[i], expected[1], rel=1e-11)


@pytest.mark.parametrize("backend", BACKENDS)
def test_tire_forces_are_the_single_calls(backend, hmmwv):
    if backend == "c" and find_compiler() is None:
        pytest.skip("no C compiler")
    points = tire_points(hmmwv)
    F, p = tire_function(hmmwv), tire_vector(hmmwv)
    out = tm.tire_forces(*points, tire=hmmwv, backend=backend, threads=2)
    assert list(out) == list(F.name_out())
    for i in range(points[0].size):
        single = F(*(a[i] for a in points), p)
        for name, value in zip(F.name_out(), single, strict=True):
            assert close(out[name][i], float(value)), (name, i)


@pytest.mark.parametrize("which", ["paper", "hmmwv"])
def test_the_exact_backend_is_the_single_calls_bit_for_bit(which, tire, hmmwv):
    """The backend "exact" (the braking OCP's baselines use it): no reciprocal or folded
    coefficient, so the values are those of the Function itself, not only within 1e-12."""
    tire = tire if which == "paper" else hmmwv
    points = tire_points(tire)
    F, p = tire_function(tire), tire_vector(tire)
    out = tm.tire_forces(*points, tire=tire, backend="exact")
    single = np.array([[float(v) for v in F(*(a[i] for a in points), p)] for i in range(40)])
    for k, name in enumerate(F.name_out()):
        np.testing.assert_array_equal(out[name][:40], single[:, k], err_msg=name)


def test_numbers_are_broadcast_and_all_numbers_give_floats(tire):
    sxN = np.linspace(-0.5, 0.5, 11)
    Fx, Fy = tm.steady_forces(sxN, 0.0, 3000.0, tire=tire, normalized=True)
    F, p = steady_force_function(tire), tire_vector(tire)
    assert close(Fx, [float(F(s, 0.0, 3000.0, p)[0]) for s in sxN])
    assert np.all(Fy == 0.0)
    one = tm.steady_forces(0.1, 0.0, 3000.0, tire=tire, normalized=True)
    assert isinstance(one[0], float) and one[0] == pytest.approx(Fx[6], rel=1e-12)
    empty = tm.steady_forces(np.zeros(0), 0.0, 3000.0, tire=tire)
    assert empty[0].shape == (0,)


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"sy": np.zeros(4)}, "sy"),
        ({"Fz": np.array([1.0, -1.0, 2.0])}, "Fz"),
        ({"sx": np.array([0.1, np.nan, 0.2])}, "sx"),
        ({"sy": np.inf}, "sy"),
        ({"Fz": np.ones((3, 1))}, "Fz"),
        ({"sx": "fast"}, "sx"),
        ({"normalized": "yes"}, "normalized"),
    ],
)
def test_bad_input_names_the_field(changes, field, tire):
    values = {"sx": np.zeros(3), "sy": 0.0, "Fz": 3000.0, **changes}
    with pytest.raises(tm.ParameterError) as info:
        tm.steady_forces(**values, tire=tire)
    assert info.value.field == field


def test_bad_tire_input_names_the_field(hmmwv):
    points = list(tire_points(hmmwv, n=5))
    points[6] = -points[6]
    with pytest.raises(tm.ParameterError) as info:
        tm.tire_forces(*points, tire=hmmwv)
    assert info.value.field == "rD"


@pytest.mark.parametrize(("option", "value"), [("backend", "gpu"), ("threads", 0)])
def test_bad_options_are_refused(option, value, tire):
    with pytest.raises(tm.ParameterError) as info:
        tm.steady_forces(0.1, 0.0, 3000.0, tire=tire, **{option: value})
    assert info.value.field == option


def test_without_a_compiler_auto_maps_and_c_says_why(monkeypatch, tire):
    sxN, syN, Fz = steady_points(tire, n=30)
    expected = tm.steady_forces(sxN, syN, Fz, tire=tire, backend="loop")
    monkeypatch.setattr("tmeasy_sym.codegen.compiler.find_compiler", lambda: None)
    tm.clear_caches()
    try:
        got = tm.steady_forces(sxN, syN, Fz, tire=tire)
        assert close(got[0], expected[0]) and close(got[1], expected[1])
        with pytest.raises(tm.ParameterError) as info:
            tm.steady_forces(sxN, syN, Fz, tire=tire, backend="c")
        assert info.value.field == "CC"
    finally:
        tm.clear_caches()


@needs_cc
def test_the_kernel_is_compiled_once_into_the_cache_folder(monkeypatch, tmp_path, hmmwv):
    monkeypatch.setenv(cbatch.CACHE_ENV, str(tmp_path))
    F = steady_force_function(hmmwv)
    kernel = cbatch.compiled_batch(F, (0, 1, 2))
    assert kernel.path.parent == tmp_path and kernel.path.exists()
    stamp = kernel.path.stat().st_mtime_ns
    again = cbatch.compiled_batch(steady_force_function(hmmwv), (0, 1, 2))
    assert again.path == kernel.path and again.path.stat().st_mtime_ns == stamp
    sxN, syN, Fz = steady_points(hmmwv, n=5000)
    p = tire_vector(hmmwv)
    one, two = kernel([sxN, syN, Fz, p], 5000, 1), kernel([sxN, syN, Fz, p], 5000, 2)
    assert all(np.array_equal(a, b) for a, b in zip(one, two, strict=True))
    with pytest.raises(tm.ParameterError):
        kernel([sxN[:10], syN, Fz, p], 5000, 1)


@needs_cc
def test_openmp_is_detected_and_its_absence_compiles_serially(monkeypatch, tmp_path, tire):
    monkeypatch.setenv(cbatch.CACHE_ENV, str(tmp_path))
    monkeypatch.setattr(kernel_cache, "OPENMP_FLAG", "-fno-such-openmp-flag")
    kernel = cbatch.compiled_batch(steady_force_function(tire), (0, 1, 2))
    assert kernel.openmp is False  # the flag was refused, the loop compiled without it
    sxN, syN, Fz = steady_points(tire, n=50)
    Fx, Fy = kernel([sxN, syN, Fz, tire_vector(tire)], 50, 2)
    expected = tm.steady_forces(sxN, syN, Fz, tire=tire, backend="loop", normalized=True)
    assert close(Fx[:, 0], expected[0]) and close(Fy[:, 0], expected[1])


@needs_cc
def test_an_unwritable_cache_folder_is_a_build_error_and_auto_maps(monkeypatch, tmp_path, tire):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv(cbatch.CACHE_ENV, str(blocker / "kernels"))
    with pytest.raises(cbatch.KernelBuildError, match="TMEASY_KERNEL_CACHE"):
        cbatch.compiled_batch(steady_force_function(tire), (0, 1, 2))
    tm.clear_caches()
    try:
        sxN, syN, Fz = steady_points(tire, n=20)
        with pytest.warns(UserWarning, match="cannot be written"):
            got = tm.steady_forces(sxN, syN, Fz, tire=tire)
        expected = tm.steady_forces(sxN, syN, Fz, tire=tire, backend="loop")
        assert close(got[0], expected[0]) and close(got[1], expected[1])
    finally:
        tm.clear_caches()
