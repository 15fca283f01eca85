"""What an output path names is never destroyed: devices, FIFOs and links stay what
they were; the outputs of a run go in place together or not at all; a killed
run's temporaries are cleaned (tmeasy_sym.files)."""

from __future__ import annotations

import os
import stat
import subprocess
import sys
import textwrap
import threading
from pathlib import Path

import pytest

from tmeasy_sym.errors import ParameterError, ParameterFileError
from tmeasy_sym.files import (
    TEMP_TAG,
    OutputError,
    atomic_path,
    atomic_write,
    check_output_path,
    clean_stale,
    output_transaction,
    read_text_file,
)


def kind(path: Path) -> int:
    return stat.S_IFMT(os.lstat(path).st_mode)


def null_device(tmp_path: Path) -> Path:
    """A character device like /dev/null, made in the test's folder (root only)."""
    node = tmp_path / "null"
    try:
        os.mknod(node, stat.S_IFCHR | 0o666, os.makedev(1, 3))
    except (PermissionError, AttributeError):
        pytest.skip("making a device node needs root")
    return node


def test_a_device_is_written_to_not_replaced(tmp_path: Path) -> None:
    node = null_device(tmp_path)
    assert check_output_path("--csv", node) == node
    with atomic_write(node) as handle:
        handle.write("t,x\n0,1\n")
    assert stat.S_ISCHR(os.lstat(node).st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["null"]


def test_a_full_device_is_an_output_error_and_stays(tmp_path: Path) -> None:
    node = tmp_path / "full"
    try:
        os.mknod(node, stat.S_IFCHR | 0o666, os.makedev(1, 7))  # /dev/full
    except PermissionError:
        pytest.skip("making a device node needs root")
    with pytest.raises(OutputError, match="No space left"), atomic_write(node) as handle:
        handle.write("x" * 10_000)
    assert stat.S_ISCHR(os.lstat(node).st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["full"]


def test_a_fifo_is_written_to_not_replaced(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    received = []
    reader = threading.Thread(target=lambda: received.append(fifo.read_text()))
    reader.start()
    with atomic_write(fifo) as handle:
        handle.write("a,b\n1,2\n")
    reader.join(10)
    assert received == ["a,b\n1,2\n"]
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)


def test_a_link_is_followed_and_stays_a_link(tmp_path: Path) -> None:
    real = tmp_path / "data" / "real.csv"
    real.parent.mkdir()
    real.write_text("old\n")
    link = tmp_path / "link.csv"
    link.symlink_to(real)
    assert check_output_path("--csv", link) == real
    with atomic_write(link) as handle:
        handle.write("new\n")
    assert kind(link) == stat.S_IFLNK and os.readlink(link) == str(real)
    assert real.read_text() == "new\n"
    dangling = tmp_path / "dangling.png"
    dangling.symlink_to(tmp_path / "data" / "made.png")
    with atomic_path(dangling) as temp:
        temp.write_bytes(b"png")
    assert kind(dangling) == stat.S_IFLNK and (tmp_path / "data" / "made.png").read_bytes()


@pytest.mark.parametrize(
    "make, rule",
    [
        (lambda p: p.mkdir(), "is a folder, not a file"),
        (lambda p: p.parent.joinpath("x").mkdir() or p.symlink_to(p.parent / "x"), "is a folder"),
    ],
)
def test_a_folder_is_refused_also_behind_a_link(tmp_path: Path, make, rule) -> None:
    target = tmp_path / "out.csv"
    make(target)
    with pytest.raises(ParameterError, match=rule):
        check_output_path("--csv", target)


def test_a_socket_is_refused(tmp_path: Path) -> None:
    import socket

    path = tmp_path / "s.csv"
    with socket.socket(socket.AF_UNIX) as server:
        server.bind(str(path))
        with pytest.raises(ParameterError, match="neither a file, a device nor a FIFO"):
            check_output_path("--csv", path)


def test_a_name_too_long_and_a_plot_that_is_no_format_are_refused(tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match="longer than the file system's 255 bytes"):
        check_output_path("--csv", tmp_path / ("x" * 300 + ".csv"))
    for name in ("out", "out.txt", "out.tmp"):
        with pytest.raises(ParameterError, match=r"--plot = .*suffix must name a figure format"):
            check_output_path("--plot", tmp_path / name, plot=True)
    check_output_path("--plot", tmp_path / ("y" * 251 + ".png"), plot=True)  # fits: accepted
    with atomic_path(tmp_path / ("y" * 251 + ".png")) as temp:  # its temporary fits too
        temp.write_bytes(b"png")


def test_outputs_of_a_transaction_appear_together_or_not_at_all(tmp_path: Path) -> None:
    csv, png = tmp_path / "out.csv", tmp_path / "out.png"
    csv.write_text("old\n")
    with pytest.raises(RuntimeError), output_transaction():
        with atomic_write(csv) as handle:
            handle.write("new\n")
        with atomic_path(png) as temp:
            temp.write_bytes(b"png")
        assert csv.read_text() == "old\n" and not png.exists()  # held back
        raise RuntimeError("the run fails after writing")
    assert csv.read_text() == "old\n" and not png.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]
    with output_transaction():
        with atomic_write(csv) as handle:
            handle.write("new\n")
        with atomic_path(png) as temp:
            temp.write_bytes(b"png")
    assert csv.read_text() == "new\n" and png.read_bytes() == b"png"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv", "out.png"]


def test_a_failing_output_restores_the_ones_already_put(tmp_path: Path) -> None:
    node = tmp_path / "full"
    try:
        os.mknod(node, stat.S_IFCHR | 0o666, os.makedev(1, 7))
    except PermissionError:
        pytest.skip("making a device node needs root")
    csv, png = tmp_path / "out.csv", tmp_path / "new.png"
    csv.write_text("old\n")
    with pytest.raises(OutputError), output_transaction():
        with atomic_write(node) as handle:  # written last, fails: ENOSPC
            handle.write("x" * 10_000)
        with atomic_write(csv) as handle:
            handle.write("new\n")
        with atomic_path(png) as temp:
            temp.write_bytes(b"png")
    assert csv.read_text() == "old\n" and not png.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["full", "out.csv"]


def test_new_outputs_follow_the_umask(tmp_path: Path) -> None:
    old = os.umask(0o027)
    try:
        with output_transaction(), atomic_path(tmp_path / "a.png") as temp:
            temp.write_bytes(b"png")
    finally:
        os.umask(old)
    assert stat.S_IMODE(os.stat(tmp_path / "a.png").st_mode) == 0o640


KILLED_WRITER = textwrap.dedent(
    """
    import os, sys, time
    from tmeasy_sym.files import atomic_path, output_transaction
    with output_transaction():
        with atomic_path(sys.argv[1]) as temp:
            temp.write_bytes(b"half")
        print("staged", flush=True)
        time.sleep(60)
    """
)


def test_a_killed_run_leaves_a_temporary_that_the_next_write_removes(tmp_path: Path) -> None:
    target = tmp_path / "out.png"
    run = subprocess.Popen(
        [sys.executable, "-c", KILLED_WRITER, str(target)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert run.stdout.readline() == "staged\n"
        temps = [p for p in tmp_path.iterdir() if TEMP_TAG in p.name]
        assert len(temps) == 1 and not target.exists()
        assert clean_stale(tmp_path) == []  # held by a live run: left alone
    finally:
        run.kill()
        run.wait()
    with atomic_path(target) as temp:  # the next write into the folder cleans it
        temp.write_bytes(b"png")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.png"]


def test_terminated_command_leaves_no_output_and_no_temporary(tmp_path: Path) -> None:
    script = textwrap.dedent(
        """
        import sys, time
        from tmeasy_sym.cli import main as cli

        def slow(args):
            from tmeasy_sym.files import atomic_path
            with atomic_path(args.csv) as temp:
                temp.write_text("t\\n")
            print("staged", flush=True)
            time.sleep(60)

        cli.check_outputs = lambda args: None
        import argparse
        args = argparse.Namespace(csv=sys.argv[1], func=slow, note=print)
        with cli._termination_unwinds():
            try:
                cli._run(args)
            except KeyboardInterrupt as err:
                sys.exit(cli._status("t", err))
        """
    )
    target = tmp_path / "out.csv"
    run = subprocess.Popen(
        [sys.executable, "-c", script, str(target)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert run.stdout.readline() == "staged\n"
    run.terminate()
    _, err = run.communicate(30)
    assert run.returncode == 143, err
    assert err == "t: terminated (SIGTERM)\n"
    assert list(tmp_path.iterdir()) == []


def test_input_files_are_bounded_and_read_as_text(tmp_path: Path) -> None:
    big = tmp_path / "big.json"
    big.write_bytes(b" " * 11)
    with pytest.raises(ParameterFileError, match="11 bytes, more than the limit of 10 bytes"):
        read_text_file(big, "tire file", limit=10)
    fifo = tmp_path / "endless.toml"
    os.mkfifo(fifo)
    writer = threading.Thread(target=lambda: fifo.write_bytes(b"a" * 100))
    writer.start()
    with pytest.raises(ParameterFileError, match="more than 10 bytes"):
        read_text_file(fifo, "tire file", limit=10)
    writer.join(10)
    crlf = tmp_path / "crlf.toml"
    crlf.write_bytes(b"a = 1\r\nb = 2\r\n")
    assert read_text_file(crlf) == "a = 1\nb = 2\n"
