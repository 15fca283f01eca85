"""Write the command-line reference from the argparse parsers (run by mkdocs-gen-files).

The page is the ``--help`` text of ``tmeasy`` and of each sub-command, taken
from :func:`tmeasy_sym.cli.main.build_parser` at build time, so it cannot
drift from the code.  Commands added by other packages through the
``tmeasy.commands`` entry points appear when those packages are installed.
"""

from __future__ import annotations

import argparse
import os

import mkdocs_gen_files

from tmeasy_sym.cli.main import build_parser

INTRO = """\
# Command line

The `tmeasy` command and its sub-commands.  This page is generated from the
argument parsers when the documentation is built (`docs/gen_cli.py`), so it
shows exactly what `tmeasy COMMAND --help` prints.

Every command accepts `--tire`, `--set` and `--json`.  Exit status: 0 on
success; 2 for a user error or an impossible case, with one line on stderr;
3 when a solver fails.  With `--json` a command prints exactly one JSON
object on stdout.
"""


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(sorted(action.choices.items()))
    return {}


def _block(text: str) -> str:
    return "```text\n" + text.rstrip() + "\n```\n"


def render() -> str:
    """The Markdown of the command-line page."""
    # A fixed width and no colour (argparse reads them when it formats the
    # help), so the page does not depend on the terminal of the build.
    os.environ["COLUMNS"] = "90"
    os.environ["NO_COLOR"] = "1"
    parser = build_parser()
    parts = [INTRO, "## tmeasy {#tmeasy}\n", _block(parser.format_help())]
    for name, sub in _subcommands(parser).items():
        parts.append(f"## tmeasy {name} {{#{name}}}\n")
        parts.append(_block(sub.format_help()))
    return "\n".join(parts)


with mkdocs_gen_files.open("cli.md", "w") as page:
    page.write(render())
mkdocs_gen_files.set_edit_path("cli.md", "gen_cli.py")
