"""A compile says so: one note before it, one with its time after it (tmeasy_sym.notes).

An empty kernel cache compiles and notes; a warm one is silent; ``TMEASY_QUIET``
(Python) and ``--quiet`` (the command line) silence the notes.  Every test has
its own cache folder.
"""

from __future__ import annotations

import ctypes
import fcntl
import json
import os
import re
import threading
import time

import pytest

import tmeasy_sym as tm
from tmeasy_sym import notes
from tmeasy_sym.cli.main import main
from tmeasy_sym.codegen import kernel_cache as kc
from tmeasy_sym.codegen.generate import find_compiler

pytestmark = pytest.mark.skipif(find_compiler() is None, reason="no C compiler")

SOURCE = "double tmeasy_twice(double x) { return 2 * x; }\n"
DONE = re.compile(r"compiled (.+) in \d+\.\d s$")


@pytest.fixture
def cache(monkeypatch, tmp_path):
    folder = tmp_path / "kernels"
    monkeypatch.setenv(kc.CACHE_ENV, str(folder))
    monkeypatch.delenv(notes.QUIET_ENV, raising=False)
    tm.clear_caches()
    yield folder
    tm.clear_caches()


def twice(source: str = SOURCE) -> float:
    library = kc.compiled_library("twice", source, symbols=("tmeasy_twice",), what="the twice")
    library.tmeasy_twice.restype = ctypes.c_double
    library.tmeasy_twice.argtypes = [ctypes.c_double]
    return library.tmeasy_twice(1.5)


def compile_pair(lines: list[str], prefix: str, what: str) -> None:
    """``lines`` are exactly the two notes of compiling ``what``."""
    assert len(lines) == 2, lines
    assert lines[0].startswith(f"{prefix}note: compiling {what} ("), lines
    match = DONE.search(lines[1])
    assert lines[1].startswith(f"{prefix}note: ") and match and match[1] == what, lines


def test_a_cold_cache_notes_the_compile_and_a_warm_one_is_silent(cache, capsys):
    assert twice() == 3.0
    lines = capsys.readouterr().err.splitlines()
    compile_pair(lines, "tmeasy_sym: ", "the twice")
    assert "kB of C" in lines[0] and f"once per machine, into {cache}" in lines[0]
    assert twice() == 3.0
    assert capsys.readouterr().err == ""  # compiled once: nothing to say


def test_tmeasy_quiet_silences_the_notes(cache, capsys, monkeypatch):
    monkeypatch.setenv(notes.QUIET_ENV, "1")
    assert twice() == 3.0
    assert capsys.readouterr().err == ""
    assert list(cache.glob("twice-*.so"))  # it did compile


def test_a_damaged_library_is_recompiled_with_a_note_that_says_why(cache, capsys):
    twice()
    capsys.readouterr()
    (path,) = cache.glob("twice-*.so")
    kc.digest_path(path).write_text(f"{'0' * 64}  {path.name}\n")
    assert twice() == 3.0
    lines = capsys.readouterr().err.splitlines()
    compile_pair(lines, "tmeasy_sym: ", "the twice")
    assert "damaged or did not load" in lines[0]


def test_notes_to_routes_the_notes_of_every_thread(cache, capsys):
    got: list[str] = []
    with notes.notes_to(got.append):
        worker = threading.Thread(target=twice)
        worker.start()
        worker.join()
    assert capsys.readouterr().err == ""
    assert len(got) == 2 and got[0].startswith("compiling the twice (") and DONE.search(got[1])


def test_a_wait_for_another_process_compile_is_noted(cache, capsys):
    source = SOURCE.replace("2 * x", "2.0 * x")  # another entry
    path = kc.entry_path("twice", source, find_compiler())
    cache.mkdir()
    lock = os.open(path.with_name(f".{path.name}.lock"), os.O_RDWR | os.O_CREAT, 0o644)
    fcntl.flock(lock, fcntl.LOCK_EX)  # "another process" compiles this entry
    release = threading.Timer(0.5, os.close, (lock,))
    release.start()
    started = time.perf_counter()
    assert twice(source) == 3.0
    assert time.perf_counter() - started >= 0.5
    lines = capsys.readouterr().err.splitlines()
    assert lines[0].startswith("tmeasy_sym: note: waiting for another process that compiles")
    assert re.search(r"note: waited \d+\.\d s for the twice$", lines[1]), lines
    compile_pair(lines[2:], "tmeasy_sym: ", "the twice")  # the other one left it unbuilt
    release.join()


def test_the_command_line_notes_a_compile_and_quiet_silences_it(cache, capsys):
    argv = ["hill", "--method", "rodas", "--json"]
    assert main([*argv, "--quiet"]) == 0
    captured = capsys.readouterr()
    assert captured.err == "" and json.loads(captured.out)["method"] == "rodas"
    assert list(cache.glob("rodas_*.so"))
    for entry in cache.iterdir():  # an empty cache again
        entry.unlink()
    tm.clear_caches()
    assert main(argv) == 0
    lines = capsys.readouterr().err.splitlines()
    compile_pair(lines[:2], "tmeasy hill: ", "the RODAS integrator of quarter_car")
    compile_pair(lines[2:], "tmeasy hill: ", "the batch kernel of quarter_car")
    tm.clear_caches()  # a new process: a warm cache, nothing to compile
    assert main(argv) == 0
    assert capsys.readouterr().err == ""
    assert os.environ.get(notes.QUIET_ENV) is None  # --quiet's variable is restored
