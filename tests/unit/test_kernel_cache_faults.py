"""Faults of the kernel cache (tmeasy_sym.codegen.kernel_cache): damaged entries,
unwritable folders, locks, killed builds and orphaned compilers.

Every test has its own cache folder (``TMEASY_KERNEL_CACHE`` in ``tmp_path``),
the steady forces' library built once and copied there where a test damages it;
a damaged library is loaded only by a child process, so that a crash fails
the test instead of ending the suite.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
import warnings
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import tmeasy_sym as tm
from tmeasy_sym.codegen import kernel_cache as kc
from tmeasy_sym.codegen.generate import find_compiler

pytestmark = pytest.mark.skipif(find_compiler() is None, reason="no C compiler")

#: A child that evaluates the steady forces with the compiled kernel and prints them.
STEADY = """
import numpy as np, tmeasy_sym as tm
sx = np.linspace(-1, 1, 7)
Fx, Fy = tm.steady_forces(sx, 0.1, 3000.0, tire=tm.paper_tire(), backend="{backend}")
print(repr(np.concatenate([Fx, Fy]).tolist()))
"""


def rebuild_notes(stderr: str, prefix: str = "tmeasy_sym: ") -> bool:
    """``stderr`` is exactly the two notes of a recompile of a damaged library
    (tmeasy_sym.notes): what it compiles and why, then its time."""
    lines = stderr.splitlines()
    return (
        len(lines) == 2
        and lines[0].startswith(f"{prefix}note: compiling ")
        and "damaged or did not load" in lines[0]
        and re.match(rf"{re.escape(prefix)}note: compiled .* in \d+\.\d s$", lines[1]) is not None
    )


def child(code: str, cache: Path, *args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    env = {**os.environ, kc.CACHE_ENV: str(cache)}
    command = [sys.executable, "-c", code, *args]
    return subprocess.run(command, env=env, capture_output=True, text=True, timeout=timeout)


@pytest.fixture
def cache(monkeypatch, tmp_path):
    folder = tmp_path / "kernels"
    monkeypatch.setenv(kc.CACHE_ENV, str(folder))
    tm.clear_caches()
    yield folder
    tm.clear_caches()


def expected_forces() -> list[float]:
    Fx, Fy = tm.steady_forces(
        np.linspace(-1, 1, 7), 0.1, 3000.0, tire=tm.paper_tire(), backend="loop"
    )
    return np.concatenate([Fx, Fy]).tolist()


@pytest.fixture(scope="module")
def built_entry(tmp_path_factory) -> Path:
    """The library of ``tm.steady_forces``'s kernel (paper tire), built once in a cache
    folder of its own (its digest beside it)."""
    folder = tmp_path_factory.mktemp("built-kernels")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv(kc.CACHE_ENV, str(folder))
        tm.clear_caches()
        tm.steady_forces(0.1, 0.0, 3000.0, tire=tm.paper_tire(), backend="c")
        tm.clear_caches()
    (path,) = folder.glob("*.so")
    return path


@pytest.fixture
def steady_entry(cache, built_entry) -> Path:
    """``built_entry`` and its digest copied into ``cache``: the library, verified."""
    cache.mkdir(parents=True, exist_ok=True)
    for source in (built_entry, kc.digest_path(built_entry)):
        shutil.copy2(source, cache / source.name)
    path = cache / built_entry.name
    assert kc.verified(path)
    return path


def rewrite(path: Path, data: bytes) -> None:
    """New bytes for ``path`` in a new file: this process has the old one mapped."""
    tmp = path.with_name(path.name + ".new")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def garble(path: Path) -> None:
    """Random bytes over the middle half of ``path``: same size, digest left stale."""
    data = bytearray(path.read_bytes())
    n = len(data)
    data[n // 4 : 3 * n // 4] = np.random.default_rng(1).bytes(3 * n // 4 - n // 4)
    rewrite(path, bytes(data))


DAMAGE = {
    "garbled": garble,
    "truncated": lambda p: rewrite(p, p.read_bytes()[: p.stat().st_size // 3]),
    "empty": lambda p: rewrite(p, b""),
    "no digest": lambda p: kc.digest_path(p).unlink(),
    "wrong digest": lambda p: kc.digest_path(p).write_text(f"{'0' * 64}  {p.name}\n"),
}


@pytest.mark.parametrize("damage", sorted(DAMAGE))
@pytest.mark.parametrize("backend", ["c", "auto"])
def test_a_damaged_entry_is_rebuilt_and_gives_the_right_forces(
    cache, steady_entry, damage, backend
):
    path = steady_entry
    good = path.read_bytes()
    DAMAGE[damage](path)
    done = child(STEADY.format(backend=backend), cache)
    assert done.returncode == 0, done.stderr[-2000:]
    assert rebuild_notes(done.stderr), done.stderr  # rebuilt, said in two notes only
    assert np.allclose(eval(done.stdout), expected_forces(), rtol=1e-12, atol=1e-9)
    assert kc.verified(path) and path.read_bytes() == good


def test_a_library_without_the_kernels_symbols_is_rebuilt(cache, steady_entry):
    path = steady_entry
    other = cache / "other.so"
    source = "double tmeasy_other(double x) { return x; }\n"
    kc._compile(source, find_compiler(), other)
    os.replace(other, path)  # another kernel's library, with a digest that matches it
    kc.digest_path(path).write_text(f"{kc._sha256(path)}  {path.name}\n")
    done = child(STEADY.format(backend="c"), cache)
    assert done.returncode == 0 and rebuild_notes(done.stderr), done.stderr[-2000:]
    assert np.allclose(eval(done.stdout), expected_forces(), rtol=1e-12, atol=1e-9)


def test_a_rebuild_that_fails_is_one_error_for_c_and_one_warning_for_auto(
    cache, steady_entry, monkeypatch
):
    path = steady_entry
    garble(path)
    tm.clear_caches()  # this process loads the kernel again, as a new one would
    failed = subprocess.CompletedProcess([], 1, "", "kernel.c:1: error: no space left\n")
    monkeypatch.setattr(kc, "run_compiler", lambda command, cwd: failed)  # it always fails
    with pytest.raises(kc.KernelBuildError, match=r"compiling kernel .* failed") as info:
        tm.steady_forces(0.1, 0.0, 3000.0, tire=tm.paper_tire(), backend="c")
    assert "\n" not in str(info.value)
    assert not path.exists()  # the damaged library is never left to be loaded
    tm.clear_caches()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for _ in range(3):
            got = tm.steady_forces(np.linspace(-1, 1, 7), 0.1, 3000.0, tire=tm.paper_tire())
            assert np.allclose(np.concatenate(got), expected_forces(), rtol=1e-12)
    notes = [w for w in caught if issubclass(w.category, kc.KernelFallbackWarning)]
    assert len(notes) == 1 and "Function.map" in str(notes[0].message)


def test_a_damaged_rodas_kernel_is_rebuilt_by_hill(cache):
    code = "import sys; from tmeasy_sym.cli.main import main; sys.exit(main(sys.argv[1:]))"
    first = child(code, cache, "hill", "--method", "rodas", "--json")
    assert first.returncode == 0, first.stderr[-2000:]
    entries = sorted(cache.glob("rodas_*.so"))
    assert len(entries) == 1
    garble(entries[0])
    again = child(code, cache, "hill", "--method", "rodas", "--json")
    assert again.returncode == 0, again.stderr[-2000:]
    assert rebuild_notes(again.stderr, "tmeasy hill: "), again.stderr[-2000:]
    one, two = (
        {k: v for k, v in json.loads(d.stdout).items() if "time" not in k} for d in (first, again)
    )
    assert one == two and len(one) > 5
    assert kc.verified(entries[0])


def casadi_loader(names):
    return lambda path: tuple(ca.external(n, str(path)) for n in names)


def test_an_external_function_entry_is_verified_too(cache):
    x = ca.SX.sym("x")
    F = ca.Function("tmeasy_square", [x], [x * x])
    gen = ca.CodeGenerator("square.c")
    gen.add(F)
    (first,) = kc.load_compiled("square", gen.dump(), casadi_loader(["tmeasy_square"]))
    assert float(first(3.0)) == 9.0
    (path,) = cache.glob("square-*.so")
    garble(path)
    code = (
        "import casadi as ca, sys\n"
        "from tmeasy_sym.codegen import kernel_cache as kc\n"
        "(f,) = kc.load_compiled('square', sys.stdin.read(),"
        " lambda p: (ca.external('tmeasy_square', str(p)),))\n"
        "print(float(f(4.0)))\n"
    )
    env = {**os.environ, kc.CACHE_ENV: str(cache)}
    done = subprocess.run(
        [sys.executable, "-c", code], input=gen.dump(), env=env, capture_output=True, text=True
    )
    assert done.returncode == 0 and done.stdout.strip() == "16.0", done.stderr[-2000:]


def test_an_unwritable_cache_lets_the_braking_blocks_run_uncompiled(monkeypatch, tmp_path):
    from ocp.core import structured

    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv(kc.CACHE_ENV, str(blocker / "kernels"))
    tm.clear_caches()
    x, p = ca.SX.sym("x", 2), ca.SX.sym("p")
    block = ca.Function("block", [x, p], [ca.vertcat(x[0] * x[1] - p, ca.sin(x[0]))])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        jac, _hess, J_sp, _H_sp, _res = structured.block_functions(block, [0], jit=True)
    notes = [w for w in caught if issubclass(w.category, kc.KernelFallbackWarning)]
    assert len(notes) == 1 and "cannot be written" in str(notes[0].message)
    assert "TMEASY_KERNEL_CACHE" in str(notes[0].message)
    res, nz = jac([1.0, 2.0], 0.5)
    assert np.allclose(np.asarray(res).ravel(), [1.5, np.sin(1.0)])
    assert J_sp.nnz() == np.asarray(nz).size
    tm.clear_caches()


def test_a_held_entry_lock_times_out_with_one_error(cache, monkeypatch):
    import fcntl

    monkeypatch.setattr(kc, "LOCK_TIMEOUT", 0.3)
    source = "double tmeasy_held(double x) { return x; }\n"
    path = kc.entry_path("held", source, find_compiler())
    cache.mkdir(parents=True)
    with open(path.with_name(f".{path.name}.lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        start = time.monotonic()
        with pytest.raises(kc.KernelBuildError, match="another process has held"):
            kc.compiled_library_path("held", source)
        assert time.monotonic() - start < 5
    assert kc.verified(kc.compiled_library_path("held", source))  # free again: it builds


def test_concurrent_first_calls_compile_once(cache, monkeypatch):
    calls = []
    compile_ = kc._compile

    def counted(*args):
        calls.append(args)
        time.sleep(0.2)
        compile_(*args)

    monkeypatch.setattr(kc, "_compile", counted)
    source = "double tmeasy_once(double x) { return 2 * x; }\n"
    paths = []
    threads = [
        threading.Thread(target=lambda: paths.append(kc.compiled_library_path("once", source)))
        for _ in range(4)
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(calls) == 1 and len(set(paths)) == 1 and len(paths) == 4


def test_stale_build_folders_are_removed_and_live_ones_kept(cache):
    import fcntl

    cache.mkdir(parents=True)
    stale, live = cache / ".build-stale", cache / ".build-live"
    for folder in (stale, live):
        folder.mkdir()
        (folder / "kernel.c").write_text("int x;\n")
        folder.with_name(folder.name + ".lock").write_text("")
    old = cache / ".build-old"  # of an earlier version: no lock file, an hour old
    old.mkdir()
    os.utime(old, (time.time() - 2 * kc.UNLOCKED_BUILD_AGE,) * 2)
    young = cache / ".build-young"
    young.mkdir()
    with open(live.with_name(live.name + ".lock")) as held:
        fcntl.flock(held, fcntl.LOCK_EX)
        kc.compiled_library_path("fresh", "double tmeasy_fresh(void) { return 1; }\n")
        assert live.exists() and young.exists()
    assert not stale.exists() and not stale.with_name(".build-stale.lock").exists()
    assert not old.exists()
    assert sorted(p.name for p in cache.glob(".build-*")) == [
        ".build-live",
        ".build-live.lock",
        ".build-young",
    ]


def alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().split(") ")[1][0] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc")
def test_the_compiler_dies_with_a_killed_process(tmp_path):
    marker = tmp_path / "compiler.pid"
    fake = f"import os, time; open({str(marker)!r}, 'w').write(str(os.getpid())); time.sleep(120)"
    code = (
        "import sys\nfrom pathlib import Path\n"
        "from tmeasy_sym.codegen.kernel_cache import run_compiler\n"
        "run_compiler([sys.executable, '-c', sys.argv[1]], Path('.'))\n"
    )
    parent = subprocess.Popen([sys.executable, "-c", code, fake], cwd=tmp_path)
    try:
        deadline = time.monotonic() + 60
        while not (marker.exists() and marker.read_text()):
            assert time.monotonic() < deadline and parent.poll() is None
            time.sleep(0.05)
        compiler = int(marker.read_text())
        assert alive(compiler)
        parent.kill()  # SIGKILL: no handler of the parent runs
        parent.wait()
        deadline = time.monotonic() + 10
        while alive(compiler) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not alive(compiler)
    finally:
        parent.kill()
        parent.wait()


def test_the_compiler_dies_on_an_interrupt(tmp_path, monkeypatch):
    """A real SIGINT (Ctrl-C) while the compiler runs: KeyboardInterrupt at once, compiler gone."""
    marker = tmp_path / "compiler.pid"
    fake = f"import os, time; open({str(marker)!r}, 'w').write(str(os.getpid())); time.sleep(120)"

    waiting = threading.get_ident()  # the thread that runs the compiler and waits for it

    def interrupt():
        deadline = time.monotonic() + 60
        while not (marker.exists() and marker.read_text()) and time.monotonic() < deadline:
            time.sleep(0.05)
        # SIGINT to the waiting thread itself (a signal sent to the process may be taken
        # by any of its threads that does not block it)
        signal.pthread_kill(waiting, signal.SIGINT)

    # A process started with SIGINT ignored (a background job of a non-interactive
    # shell, as a CI runner may start the tests: then the worker's SIGINT is SIG_IGN and
    # this test waited the compiler's whole 120 s) gets Python's own handler here, which
    # is what an interactive user has.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        threading.Thread(target=interrupt, daemon=True).start()
        started = time.monotonic()
        with pytest.raises(KeyboardInterrupt):
            kc.run_compiler([sys.executable, "-c", fake], tmp_path)
    finally:
        signal.signal(signal.SIGINT, previous)
    assert time.monotonic() - started < 60  # it did not wait for the compiler's 120 s
    compiler = int(marker.read_text())
    deadline = time.monotonic() + 10
    while alive(compiler) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not alive(compiler)
