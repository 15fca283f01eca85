"""Fuzz: every generated bad command line (tests/fuzz/cases.py) of every
subcommand exits 2 with one line, no traceback, nothing on stdout, before any
computation, and changes no file (its own folder, the inputs' folder and the
working folder are watched).

``pytest --collect-only -q tests/fuzz`` lists the cases; the counts per
subcommand are in the test ids (``hill-...``).
"""

from __future__ import annotations

import pytest

from tests.fuzz.cases import cases, fill, make_inputs
from tests.fuzz.harness import run_bad

CASES = [
    pytest.param(command, argv, words, id=f"{command}-{cid}")
    for command, cid, argv, words in cases()
]


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    return make_inputs(tmp_path_factory.mktemp("inputs"))


@pytest.fixture(scope="module")
def one_parser():
    """``tmeasy``'s parser built once for the module's 1,780 command lines (building it
    takes some 20 ms; parsing does not change it), instead of once per line."""
    import tmeasy_sym.cli.main as cli_main

    parser = cli_main.build_parser()
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(cli_main, "build_parser", lambda: parser)
        yield parser


def test_there_are_enough_cases_for_every_subcommand():
    from tests.fuzz.cases import BASE

    per_command = {c: sum(1 for p in CASES if p.values[0] == c) for c in BASE}
    assert len(CASES) >= 300 and min(per_command.values()) >= 20, per_command


@pytest.mark.parametrize(("command", "argv", "words"), CASES)
def test_a_bad_command_line_is_one_line_and_exit_2(
    capsys, monkeypatch, tmp_path, inputs, one_parser, command, argv, words
):
    run = tmp_path / "run"
    run.mkdir()
    monkeypatch.chdir(run)
    full = [command, *fill(argv, inputs, run)]
    run_bad(capsys, full, 2, watch=[tmp_path, inputs], words=words)
