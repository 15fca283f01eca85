"""Every user error of ``tmeasy``: exit status 2, one line on stderr, no traceback,
found before any computation."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from tmeasy_sym.cli import commands as hill_commands
from tmeasy_sym.cli.main import main
from tmeasy_sym.errors import SolverError

#: Each command with the least arguments it needs.
COMMANDS = {
    "hill": [],
    "forces": ["--sx", "0.1"],
    "curves": [],
    "contact": ["--road", "flat", "--points", "11"],
    "ride": [],
    "codegen": ["--out", "{tmp}/code"],
    "sweep": ["--param", "cx", "--values", "1e5", "--no-braking"],
    "sensitivity": ["--no-braking"],
    "study": ["--out", "{tmp}/study", "--quick"],
    "braking": ["--v0", "10"],
}
FILE_OPTIONS = {
    "--csv": ("hill", "contact", "ride", "sweep"),
    "--plot": ("hill", "curves", "contact", "ride", "sweep", "braking"),
}


def unwritable_folder(tmp_path: Path) -> Path:
    """A folder this process cannot create files in (root ignores permissions)."""
    if os.geteuid() == 0:
        return Path("/proc")  # not writable even by root
    folder = tmp_path / "locked"
    folder.mkdir()
    folder.chmod(0o500)
    return folder


def argv_of(command: str, tmp_path: Path, *extra: str) -> list[str]:
    args = [a.replace("{tmp}", str(tmp_path)) for a in COMMANDS[command]]
    return [command, *args, *extra]


def one_error(capsys, argv, words: str) -> str:
    """Run ``argv``; assert exit 2, one stderr line holding ``words``, no traceback."""
    code = main(argv)
    captured = capsys.readouterr()
    assert code == 2, captured.err
    assert captured.err.count("\n") == 1, captured.err
    assert "Traceback" not in captured.err
    assert words in captured.err, captured.err
    assert captured.out == ""
    return captured.err


@pytest.fixture
def no_computation(monkeypatch):
    """Fail loudly if a command starts computing (hill's simulation, codegen)."""

    def refuse(*args, **kwargs):
        raise AssertionError("the computation started before the input was checked")

    monkeypatch.setattr(hill_commands, "simulate", refuse)
    monkeypatch.setattr("tmeasy_sym.cli.codegen.generate", refuse)


# -- tire files ----------------------------------------------------------------


def bad_tires(tmp_path: Path) -> list[tuple[str, str]]:
    binary = tmp_path / "tire.json"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe")
    folder = tmp_path / "folder.toml"
    folder.mkdir()
    nul = tmp_path / "nul.json"
    nul.write_bytes(b"\x00\x01 not JSON")  # valid UTF-8, not JSON: escaped in the message
    return [
        (str(tmp_path / "missing.json"), "tire file not found"),
        (str(nul), 'not a valid JSON file: <string>:1 Unexpected "\\x00"'),
        (str(tmp_path / "missing.toml"), "tire file not found"),
        (str(binary), "not a text tire file"),
        (str(folder), "is a folder, not a tire file"),
        (str(tmp_path), "not a built-in tire (paper, hmmwv, hmmwv-converted, suv-converted)"),
        ("nonsense", "not a built-in tire"),
    ]


@pytest.mark.parametrize("command", list(COMMANDS))
def test_unreadable_tire(capsys, tmp_path, command, no_computation):
    for tire, words in bad_tires(tmp_path):
        one_error(capsys, argv_of(command, tmp_path, "--tire", tire), words)


# -- output paths ----------------------------------------------------------------


@pytest.mark.parametrize(
    ("option", "command"),
    [(option, command) for option, commands in FILE_OPTIONS.items() for command in commands],
)
def test_unwritable_output_file(capsys, tmp_path, option, command, no_computation):
    cases = [
        (tmp_path / "missing" / "out.x", "does not exist"),
        (tmp_path, "is a folder, not a file"),
        (unwritable_folder(tmp_path) / "out.x", "is not writable"),
    ]
    for path, words in cases:
        err = one_error(capsys, argv_of(command, tmp_path, option, str(path)), words)
        assert err.startswith(f"tmeasy {command}: {option} = ")


@pytest.mark.parametrize("command", ["codegen", "study"])
def test_unwritable_output_folder(capsys, tmp_path, command, no_computation):
    (tmp_path / "file").write_text("x")
    cases = [
        (tmp_path / "a" / "b", "does not exist"),
        (tmp_path / "file", "is a file, not a folder"),
        (unwritable_folder(tmp_path) / "out", "is not writable"),
    ]
    for path, words in cases:
        argv = [command, "--out", str(path), *COMMANDS[command][2:]]
        err = one_error(capsys, argv, words)
        assert err.startswith(f"tmeasy {command}: --out = ")


# -- values ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("fz", "words"),
    [
        ("nan", "--fz = nan: must be a finite load >= 0 N"),
        ("inf", "--fz = inf: must be a finite load >= 0 N"),
        ("-100", "--fz = -100.0: must be a finite load >= 0 N"),
        # the paper tire's validated range is [FzN/4, 2*FzN], FzN = 3790.29 N
        ("1e30", "is above the validated load range [947.573, 7580.59] N of tire 'paper'"),
    ],
)
def test_bad_load(capsys, fz, words):
    one_error(capsys, ["forces", "--sx", "0.1", "--fz", fz], words)


def test_load_above_the_range_of_a_chrono_set(capsys):
    # hmmwv: FzN = 8562.8266 N (Chrono's HMMWV_TMeasyTire.json), range up to 2*FzN.
    one_error(
        capsys,
        ["forces", "--tire", "hmmwv", "--sx", "0.1", "--fz", "17200"],
        "[2140.71, 17125.7] N of tire 'hmmwv'",
    )


@pytest.mark.parametrize("command", [c for c in COMMANDS if c != "forces"] + ["forces"])
def test_unknown_set_name(capsys, tmp_path, command, no_computation):
    one_error(capsys, argv_of(command, tmp_path, "--set", "wings=2"), "wings = '2'")
    one_error(capsys, argv_of(command, tmp_path, "--set", "cx=abc"), "cx = 'abc'")
    one_error(capsys, argv_of(command, tmp_path, "--set", "novalue"), "NAME=VALUE")


def test_tires_takes_no_set(capsys):
    one_error(capsys, ["tires", "--set", "cx=1"], "no --set")


# -- argparse, solver and unexpected errors ---------------------------------------


def test_argparse_errors_are_one_line_with_status_2(capsys):
    for argv in (["forces"], ["nonsense"], ["forces", "--sx", "abc"], ["hill", "--bogus"]):
        with pytest.raises(SystemExit) as stop:
            main(argv)
        assert stop.value.code == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "error:" in err and "Traceback" not in err


def test_solver_error_is_status_3_and_other_errors_one_line(capsys, monkeypatch):
    def fail(*args, **kwargs):
        raise SolverError("IPOPT: Maximum_Iterations_Exceeded\nafter 3000 iterations")

    monkeypatch.setattr(hill_commands, "simulate", fail)
    assert main(["hill"]) == 3
    err = capsys.readouterr().err
    assert err == (
        "tmeasy hill: solver failed: IPOPT: Maximum_Iterations_Exceeded after 3000 iterations\n"
    )

    def crash(*args, **kwargs):
        raise ZeroDivisionError("float division by zero")

    monkeypatch.setattr(hill_commands, "simulate", crash)
    assert main(["hill"]) == 1
    err = capsys.readouterr().err
    assert err == "tmeasy hill: unexpected error ZeroDivisionError: float division by zero\n"


def test_errors_through_the_console_script(tmp_path):
    script = Path(sys.executable).parent / "tmeasy"
    for argv in (
        ["forces", "--sx", "0.1", "--tire", str(tmp_path / "nope.json")],
        ["forces", "--sx", "0.1", "--fz", "nan"],
        ["hill", "--csv", str(tmp_path / "no" / "x.csv")],
        ["codegen", "--out", str(unwritable_folder(tmp_path) / "c")],
    ):
        done = subprocess.run([str(script), *argv], capture_output=True, text=True)
        assert done.returncode == 2, done.stderr
        assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr
        assert done.stdout == ""
