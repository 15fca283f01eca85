"""Atomic outputs and the output-path check of tmeasy_sym.files."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from tmeasy_sym.errors import ParameterError
from tmeasy_sym.files import atomic_folder, atomic_path, atomic_write, check_output_path
from tmeasy_sym.sim.results import SimulationResult


class Boom(RuntimeError):
    pass


def test_atomic_write_replaces_the_file_only_when_complete(tmp_path: Path) -> None:
    path = tmp_path / "out.csv"
    path.write_text("old\n")
    with pytest.raises(Boom), atomic_write(path) as handle:
        handle.write("new row 1\n")
        raise Boom
    assert path.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]  # no temporary left
    with atomic_write(path, "wb") as handle:
        handle.write(b"a,b\n1,2\n")
    assert path.read_bytes() == b"a,b\n1,2\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]


def test_atomic_path_keeps_the_suffix_and_cleans_up(tmp_path: Path) -> None:
    target = tmp_path / "fig.png"
    with atomic_path(target) as temp:
        assert temp.suffix == ".png" and temp.parent == tmp_path and temp != target
        temp.write_bytes(b"png")
    assert target.read_bytes() == b"png"
    with pytest.raises(Boom), atomic_path(tmp_path / "other.png") as temp:
        temp.write_bytes(b"half")
        raise Boom
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig.png"]


def _result(n: int) -> SimulationResult:
    t = np.linspace(0.0, 1.0, n)
    return SimulationResult(
        t=t,
        states={"x [m]": t},
        outputs={"x [m]": t, "v [m/s]": 2 * t},
        stats={},
        success=True,
        message="",
    )


def test_write_csv_failing_mid_way_leaves_no_partial_file(tmp_path, monkeypatch) -> None:
    import csv

    result = _result(1000)
    path = tmp_path / "run.csv"
    result.write_csv(path)
    complete = path.read_text()
    assert complete.count("\n") == 1001  # header and 1000 rows
    real_writer = csv.writer

    class Failing:
        def __init__(self, handle):
            self.inner = real_writer(handle)

        def writerow(self, row):
            self.inner.writerow(row)

        def writerows(self, rows):
            for i, row in enumerate(rows):
                if i == 500:
                    raise OSError(28, "No space left on device")
                self.inner.writerow(row)

    monkeypatch.setattr(csv, "writer", Failing)
    with pytest.raises(OSError, match="No space"):
        _result(2000).write_csv(path)
    assert path.read_text() == complete  # the old file, not half of the new one
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.csv"]
    with pytest.raises(OSError, match="No space"):
        _result(2000).write_csv(tmp_path / "new.csv")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.csv"]


def test_atomic_folder_swaps_in_or_keeps_the_old_content(tmp_path: Path) -> None:
    out = tmp_path / "code"
    with atomic_folder(out) as temp:
        (temp / "a.c").write_text("a1")
        assert not out.exists()  # nothing visible before the swap
    assert (out / "a.c").read_text() == "a1"
    (out / "keep.txt").write_text("mine")
    with pytest.raises(Boom), atomic_folder(out) as temp:
        (temp / "a.c").write_text("a2")
        (temp / "b.c").write_text("b2")
        raise Boom
    assert sorted(p.name for p in out.iterdir()) == ["a.c", "keep.txt"]
    assert (out / "a.c").read_text() == "a1"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["code"]  # no temporary left
    with atomic_folder(out) as temp:
        (temp / "a.c").write_text("a3")
    assert (out / "a.c").read_text() == "a3" and (out / "keep.txt").read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["code"]


def unwritable_folder(tmp_path: Path) -> Path:
    """A folder this process cannot create files in (root ignores permissions)."""
    if os.name == "posix" and os.geteuid() == 0:
        return Path("/proc")  # not writable even by root
    folder = tmp_path / "locked"
    folder.mkdir()
    folder.chmod(0o500)
    return folder


@pytest.mark.parametrize(
    ("make", "rule"),
    [
        (lambda tmp: tmp / "missing" / "out.csv", "folder '.*missing' does not exist"),
        (lambda tmp: tmp, "is a folder, not a file"),
        (lambda tmp: unwritable_folder(tmp) / "out.csv", "folder .* is not writable"),
    ],
)
def test_check_output_path_names_option_value_and_rule(tmp_path, make, rule) -> None:
    path = make(tmp_path)
    with pytest.raises(ParameterError, match=rf"--csv = '{path}': {rule}"):
        check_output_path("--csv", path)
    assert check_output_path("--csv", tmp_path / "fine.csv") == tmp_path / "fine.csv"
    assert not (tmp_path / "fine.csv").exists()  # the check writes nothing


def test_check_output_folder(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("x")
    with pytest.raises(ParameterError, match="is a file, not a folder"):
        check_output_path("--out", tmp_path / "file", folder=True)
    assert check_output_path("--out", tmp_path / "new", folder=True) == tmp_path / "new"
    assert check_output_path("--out", tmp_path, folder=True) == tmp_path
    with pytest.raises(ParameterError, match="does not exist"):
        check_output_path("--out", tmp_path / "a" / "b", folder=True)


def test_codegen_with_a_failing_step_leaves_the_old_folder_intact(tmp_path, monkeypatch):
    from tmeasy_sym.codegen import generate as codegen
    from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
    from tmeasy_sym.sim.hill import hill_scenario

    out = tmp_path / "c"
    out.mkdir()
    (out / "tmeasy.c").write_text("old library")
    (out / "notes.txt").write_text("mine")

    def failing_bench(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(codegen, "bench_source", failing_bench)
    kw = dict(tire=paper_tire(), car=paper_quarter_car(), scenario=hill_scenario())
    with pytest.raises(OSError, match="No space"):
        codegen.generate(out, **kw)
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt", "tmeasy.c"]
    assert (out / "tmeasy.c").read_text() == "old library"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c"]  # no temporary folder left
    monkeypatch.undo()
    code = codegen.generate(out, **kw)
    assert set(code.files.values()) <= set(out.iterdir())
    assert (out / "notes.txt").read_text() == "mine"  # other files are kept
    assert "tmeasy_tire" in (out / "tmeasy.c").read_text()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c"]


def test_outputs_get_ordinary_permissions(tmp_path: Path) -> None:
    # tempfile makes private files (0600) and folders (0700); outputs must not stay so.
    mask = os.umask(0o022)
    try:
        with atomic_write(tmp_path / "a.csv") as handle:
            handle.write("x")
        with atomic_path(tmp_path / "b.png") as temp:
            temp.write_bytes(b"x")
        with atomic_folder(tmp_path / "c") as temp:
            (temp / "f").write_text("x")
    finally:
        os.umask(mask)
    assert (tmp_path / "a.csv").stat().st_mode & 0o777 == 0o644
    assert (tmp_path / "b.png").stat().st_mode & 0o777 == 0o644
    assert (tmp_path / "c").stat().st_mode & 0o777 == 0o755
    (tmp_path / "a.csv").chmod(0o640)
    with atomic_write(tmp_path / "a.csv") as handle:
        handle.write("y")
    assert (tmp_path / "a.csv").stat().st_mode & 0o777 == 0o640  # an existing file keeps its mode
