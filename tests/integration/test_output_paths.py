"""The command line never replaces what an output path must not: a device, a FIFO or
a link stays what it was, an output that is the run's input or another output is
refused before computing, a standard output that cannot be written is one line."""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
import threading

import pytest

from tmeasy_sym.cli import commands as hill_commands
from tmeasy_sym.cli.main import main
from tmeasy_sym.params.io_toml import write_toml
from tmeasy_sym.params.sets import paper_tire

CONTACT = ["contact", "--road", "flat", "--points", "11"]


@pytest.fixture
def no_computation(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("the computation started before the outputs were checked")

    monkeypatch.setattr(hill_commands, "simulate", refuse)


def one_line(capsys, argv, code, words):
    status = main(argv)
    captured = capsys.readouterr()
    assert status == code, captured.err
    assert captured.err.count("\n") == 1 and "Traceback" not in captured.err, captured.err
    assert words in captured.err, captured.err
    return captured.err


def test_a_character_device_as_csv_and_plot_stays_a_device(tmp_path, capsys) -> None:
    node = tmp_path / "null"
    try:
        os.mknod(node, stat.S_IFCHR | 0o666, os.makedev(1, 3))
    except PermissionError:
        pytest.skip("making a device node needs root")
    assert main([*CONTACT, "--csv", str(node), "--json"]) == 0
    capsys.readouterr()
    assert stat.S_ISCHR(os.lstat(node).st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["null"]


def test_a_fifo_as_csv_receives_the_rows(tmp_path, capsys) -> None:
    fifo = tmp_path / "rows.csv"
    os.mkfifo(fifo)
    received = []
    reader = threading.Thread(target=lambda: received.append(fifo.read_text()))
    reader.start()
    assert main([*CONTACT, "--csv", str(fifo), "--json"]) == 0
    reader.join(30)
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert received and received[0].count("\n") == 12  # the header and 11 positions


def test_links_as_csv_and_plot_are_followed_and_stay(tmp_path, capsys) -> None:
    data = tmp_path / "data"
    data.mkdir()
    (data / "old.csv").write_text("old\n")
    csv_link, plot_link = tmp_path / "c.csv", tmp_path / "p.png"
    csv_link.symlink_to(data / "old.csv")
    plot_link.symlink_to(data / "new.png")  # dangling until written
    assert main([*CONTACT, "--csv", str(csv_link), "--plot", str(plot_link), "--json"]) == 0
    capsys.readouterr()
    assert csv_link.is_symlink() and plot_link.is_symlink()
    rows = (data / "old.csv").read_text().splitlines()
    assert len(rows) == 12 and rows[0] != "old"  # the header and 11 positions
    assert (data / "new.png").read_bytes()[:4] == b"\x89PNG"


def test_an_output_that_is_the_tire_file_is_refused(tmp_path, capsys, no_computation) -> None:
    tire = tmp_path / "good.toml"
    write_toml(paper_tire(), tire)
    before = tire.read_bytes()
    err = one_line(
        capsys,
        ["hill", "--tire", str(tire), "--csv", str(tire)],
        2,
        "is an input of this run (--tire): refused",
    )
    assert err.startswith("tmeasy hill: --csv = ")
    link = tmp_path / "link.csv"
    link.symlink_to(tire)
    one_line(capsys, ["hill", "--tire", str(tire), "--csv", str(link)], 2, "(--tire)")
    hard = tmp_path / "hard.csv"
    os.link(tire, hard)
    one_line(capsys, ["hill", "--tire", str(tire), "--plot", str(tmp_path / "h.png"),
                      "--csv", str(hard)], 2, "(--tire)")  # fmt: skip
    assert tire.read_bytes() == before


def test_a_road_file_as_output_is_refused(tmp_path, capsys) -> None:
    road = tmp_path / "road.csv"
    road.write_text("x,z\n0,0\n10,0\n")
    one_line(
        capsys,
        ["contact", "--road", f"points:{road}", "--csv", str(road)],
        2,
        "is an input of this run (--road)",
    )
    assert road.read_text() == "x,z\n0,0\n10,0\n"


def test_two_outputs_on_one_path_are_refused(tmp_path, capsys, no_computation) -> None:
    dup = tmp_path / "dup.png"
    err = one_line(
        capsys,
        ["hill", "--csv", str(dup), "--plot", str(dup)],
        2,
        "names the same file as --csv",
    )
    assert err.startswith("tmeasy hill: --plot = ")
    assert not dup.exists()


@pytest.mark.parametrize("name", ["out", "out.txt", "out.tmp", "out.csv"])
def test_a_plot_without_a_figure_suffix_is_refused_first(tmp_path, capsys, no_computation, name):
    one_line(
        capsys,
        ["hill", "--plot", str(tmp_path / name)],
        2,
        "the suffix must name a figure format",
    )


def test_a_name_too_long_is_refused_first(tmp_path, capsys, no_computation) -> None:
    one_line(
        capsys,
        ["hill", "--csv", str(tmp_path / ("n" * 300 + ".csv"))],
        2,
        "longer than the file system's",
    )


def test_json_has_the_wall_time(tmp_path, capsys) -> None:
    assert main(["tires", "--json"]) in (0,)
    out = json.loads(capsys.readouterr().out)
    assert "wall_time_s" not in out or out["wall_time_s"] >= 0  # a map of names: may omit
    assert main([*CONTACT, "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert 0 < summary["wall_time_s"] < 600


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
def test_a_full_standard_output_is_one_line_and_exit_1() -> None:
    with open("/dev/full", "w") as full:
        done = subprocess.run(
            [sys.executable, "-m", "tmeasy_sym", "tires", "--json"],
            stdout=full,
            stderr=subprocess.PIPE,
            text=True,
            timeout=120,
        )
    assert done.returncode == 1, done.stderr
    assert done.stderr == (
        "tmeasy tires: cannot write the standard output: No space left on device\n"
    )
