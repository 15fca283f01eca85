"""Every command's --help says what it computes, lists its outputs and shows an
example command line (tmeasy_sym.cli.helptext); the CLI page is generated from it."""

from __future__ import annotations

import argparse
import os
import re
import runpy
import sys
import types

import pytest

from tmeasy_sym.cli.helptext import command_help
from tmeasy_sym.cli.main import Parser, build_parser


def subcommands() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


COMMANDS = subcommands()


def test_every_entry_point_command_is_checked():
    expected = {"hill", "fit", "forces", "curves", "parking", "tires", "vehicle", "braking", "gsa"}
    expected |= {"launch", "lane-change", "abs"}
    assert expected | {"codegen", "contact", "ride", "fmu", "sensitivity", "study", "sweep"} == (
        set(COMMANDS)
    )


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_help_has_a_summary_outputs_and_an_example(name, monkeypatch):
    monkeypatch.setenv("COLUMNS", "90")
    text = COMMANDS[name].format_help()
    lines = [line.strip() for line in text.splitlines()]
    examples = [line for line in lines if line.startswith(f"tmeasy {name} ")]
    assert examples, f"tmeasy {name} --help shows no example"
    assert "example:" in lines or "examples:" in lines
    assert any(line.startswith("outputs") for line in lines)
    description = COMMANDS[name].description
    assert not description.startswith("The tmeasy")  # says what it computes, not its name
    first = description.split("\n\n")[0]
    assert first.endswith(".") and not re.search(r"\.\s+[A-Z]", first), first  # one sentence


def test_gsa_help_lists_its_outputs_and_parameters(monkeypatch):
    monkeypatch.setenv("COLUMNS", "90")
    text = " ".join(COMMANDS["gsa"].format_help().split())
    for name in ("stopping_distance_m", "creep_velocity_mm_s", "vN", "FxM", "v0", "alpha_deg"):
        assert f" {name}," in text or f" {name} " in text, name
    assert 'pip install "tmeasy-sym[gsa]"' in text


def test_example_lists_are_kept_as_written():
    # a block with indented lines is not refilled: one example per line
    help_parts = command_help(
        "Compute it.", outputs=("a", "b"), examples=("tmeasy x --one", "tmeasy x --two")
    )
    parser = Parser(prog="tmeasy x", add_help=False, **help_parts)
    text = parser.format_help()
    assert "\n  tmeasy x --one\n  tmeasy x --two\n" in text
    assert "outputs (the keys of --json):\n  a, b\n" in text
    with pytest.raises(ValueError, match="tmeasy "):
        command_help("Compute it.", examples=("x --one",))


def test_the_cli_page_is_generated_from_the_help(monkeypatch):
    # docs/gen_cli.py under mkdocs-gen-files: its page holds every command's example
    written = {}

    class Page:
        def __init__(self, name):
            self.name = name

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def write(self, text):
            written[self.name] = written.get(self.name, "") + text

    fake = types.SimpleNamespace(open=lambda name, mode: Page(name), set_edit_path=lambda *a: None)
    monkeypatch.setitem(sys.modules, "mkdocs_gen_files", fake)
    monkeypatch.setenv("COLUMNS", "90")  # the script sets both; restored after the test
    monkeypatch.setenv("NO_COLOR", "1")
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    runpy.run_path(os.path.join(root, "docs", "gen_cli.py"))
    page = written["cli.md"]
    for name in COMMANDS:
        assert f"## tmeasy {name} {{#{name}}}" in page
        assert f"\n  tmeasy {name} " in page


def test_common_options_come_from_one_registry():
    """Every command's common options are the registry's; vehicle's --tire has its own help."""
    from tmeasy_sym.cli.options import COMMON_OPTIONS, common_parser
    from tmeasy_sym.errors import ParameterError

    for name, command in COMMANDS.items():
        dests = {a.dest for a in command._actions}
        assert set(COMMON_OPTIONS) <= dests, name
    tire = {c: next(a for a in p._actions if a.dest == "tire") for c, p in COMMANDS.items()}
    assert "vehicle's own" in tire["vehicle"].help
    assert tire["hill"].help == COMMON_OPTIONS["tire"].settings["help"]
    assert common_parser().parse_args([]).tire == "paper"
    with pytest.raises(ParameterError, match="names no common option"):
        common_parser({"tyre": {"help": "?"}})
