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
3 when a solver fails; 1 when an output or the standard output cannot be
written (a full disk), or on an unexpected error, again with one line; 130
after an interrupt and 143 after SIGTERM, which leave no output of the run
half-written and no temporary behind.  With `--json` a command prints
exactly one JSON object on stdout, with the command's `wall_time_s`.

Outputs: the files of one run are put in place together after the
computation (all or none).  A regular file is replaced atomically, keeping
its mode (a new one follows the umask); a device or FIFO is written to
directly; a symbolic link is followed and stays; a folder, a socket, a name
longer than the file system allows, two outputs on one path, or an output
that is one of the run's input files (`--tire`, `--vehicle`, `--road
points:FILE`, `--ranges`, a `--plugin` module) are refused before any
computation, and so is a `--plot` whose suffix is not a figure format.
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
