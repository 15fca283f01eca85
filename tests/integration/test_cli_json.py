"""Every subcommand's ``--json`` object records the version and the wall time.

Each command of the parser (the package's and the plugins') runs its cheapest
valid command line (``tests/fuzz/cases.BASE``) with ``--json``; the study's
figures and report (30 s) are replaced by a stand-in, the rest of its command
(the parser, the setup, the JSON) runs as it is.
"""

from __future__ import annotations

import argparse
import json

import pytest

import tmeasy_sym as tm
from tests.fuzz.cases import BASE, fill, make_inputs
from tmeasy_sym.cli.main import build_parser, main


def subcommands() -> list[str]:
    parser = build_parser()
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return sorted(sub.choices)


COMMANDS = subcommands()

#: Commands whose own tests already run their command line with ``--json`` and
#: check this test's two keys (the version and the wall time) on the answer;
#: running them here too would solve the same problem again (the lane change
#: is the slowest command of the suite, the fit the second; the NMPC's command
#: would compile or wait for its per-sample kernel).
CHECKED_ELSEWHERE = {
    "abs": "tests/integration/test_abs.py (test_command_json_on_a_slope_holds)",
    "lane-change": "tests/integration/test_lane_change.py (the module fixture `maximum`)",
    "fit": "tests/unit/test_fit.py (the module fixture `hmmwv_fit`)",
}


def test_every_subcommand_has_a_base_command_line():
    assert len(COMMANDS) >= 15 and set(COMMANDS) == set(BASE)  # BASE names every one


def test_the_commands_checked_elsewhere_are_commands():
    assert set(CHECKED_ELSEWHERE) <= set(COMMANDS)


@pytest.mark.parametrize("command", [c for c in COMMANDS if c not in CHECKED_ELSEWHERE])
def test_every_subcommand_json_has_the_version(command, capsys, tmp_path, monkeypatch):
    """One test per command, so that the commands run side by side under pytest -n."""
    import studies.report

    monkeypatch.setattr(
        studies.report, "write_study", lambda out, **_: {"report": f"{out}/report.md"}
    )
    inputs = make_inputs(tmp_path / "inputs")  # the files BASE's {in} names (fit's good.tir)
    run = tmp_path / command
    run.mkdir()
    argv = [command, *fill(BASE[command], inputs, run), "--json", "--quiet"]
    assert main(argv) == 0, argv
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert summary["version"] == tm.__version__, command
    assert 0 < summary["wall_time_s"] < 600, command
