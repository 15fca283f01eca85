"""The ``tmeasy`` command line.

Commands of this package: ``hill``, ``forces``, ``curves``, ``parking``, ``tires``,
``vehicle``.
Other packages add commands through the entry-point group
``tmeasy.commands``: each entry is a function ``register(subparsers,
common)`` that adds a sub-parser (with ``parents=[common]``) and sets
``func`` on it; ``func(args)`` returns the JSON-able summary dict (printed
by ``--json``) or ``None``.  ``args.note(text)`` prints a one-line note on
stderr unless ``--quiet``; so do the warnings of a command and the notes of
the package (a C compile announces itself and its time,
:mod:`tmeasy_sym.notes`).

Exit status: 0 success; 2 a user error (one line on stderr: bad option,
file, value or output path, all checked before the computation) or an
impossible case; 3 a solver or an integrator (IDAS) that failed; 1 an output
or the standard output that could not be written, or an unexpected error
(also one line; ``TMEASY_DEBUG=1`` shows the traceback); 130 and 143 an
interrupt (SIGINT) or SIGTERM, after which no output of the run is left
half-written (:func:`tmeasy_sym.files.output_transaction`).

The outputs of a run (``--csv``, ``--plot``, ...) are put in place together
after the computation, all of them or none; the JSON object of ``--json``
holds the whole command's ``wall_time_s``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import re
import signal
import sys
import textwrap
import threading
import time
import warnings
from functools import partial
from importlib.metadata import PackageNotFoundError, version

from ..errors import IntegratorError, SolverError, TMeasyError
from ..extras import installed_entry_points
from ..files import OutputError, output_transaction
from ..notes import QUIET_ENV, notes_to
from .options import common_parser
from .paths import check_outputs

#: Kept here by its former home (plugins build their parsers with it).
__all__ = ["PROG", "Parser", "build_parser", "common_parser", "main", "print_json"]

PROG = "tmeasy"


def package_version() -> str:
    """The installed version of tmeasy-sym (``"unknown"`` when not installed)."""
    try:
        return version("tmeasy-sym")
    except PackageNotFoundError:
        return "unknown"


def plain(text: str | None) -> str | None:
    """Text without reStructuredText markup: ``x`` and :role:`~a.b.x` become x."""
    if not text:
        return text
    text = re.sub(r":[a-z:]+:`~?([^`<]*?)\s*(?:<[^`]*>)?`", lambda m: m[1].split(".")[-1], text)
    return text.replace("``", "")


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Defaults shown in the help of every option that has one; the description and
    the epilog are filled per paragraph, and a paragraph with indented lines (a list
    of outputs, an example, :mod:`tmeasy_sym.cli.helptext`) is kept as written."""

    def _fill_text(self, text, width, indent):
        paragraphs = []
        for paragraph in text.strip("\n").split("\n\n"):
            lines = paragraph.splitlines()
            if any(line[:1].isspace() for line in lines[1:]):
                paragraphs.append("\n".join(indent + line for line in lines))
            else:  # argparse's filling, without breaking words at hyphens (hill-bump)
                text = " ".join(paragraph.split())
                paragraphs.append(
                    textwrap.fill(
                        text,
                        width,
                        initial_indent=indent,
                        subsequent_indent=indent,
                        break_on_hyphens=False,
                    )
                )
        return "\n\n".join(paragraphs)

    def _get_help_string(self, action):
        help_text = action.help or ""
        default = action.default
        if "default" in help_text.lower() or default is None or default is False or default == []:
            return help_text
        return super()._get_help_string(action)


class Parser(argparse.ArgumentParser):
    """The parser of ``tmeasy`` and of every command (plugins included)."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", HelpFormatter)
        kwargs["description"] = plain(kwargs.get("description"))
        kwargs["epilog"] = plain(kwargs.get("epilog"))
        super().__init__(*args, **kwargs)

    def error(self, message: str):
        """One line on stderr and exit status 2 (argparse prints the usage too)."""
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())}\n")


def build_parser() -> argparse.ArgumentParser:
    """The full parser, with plugin commands.

    The commands are imported here, not at the top: importing them imports
    the package, and an error there (a bad ``TMEASY_CACHE_SIZE``) is then
    one of :func:`main`'s, reported as a user error.
    """
    from . import commands, fit, forces, helptext, parking, tires, vehicle

    parser = Parser(
        prog=PROG,
        description="TMeasy tire model with first-order dynamics, as a symbolic CasADi model",
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {package_version()}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    common = common_parser()
    commands.register(sub, common)
    fit.register(sub, common)
    forces.register(sub, common)
    parking.register(sub, common)
    tires.register(sub, common)
    vehicle.register(sub, common)
    for entry in installed_entry_points("tmeasy.commands"):
        entry.load()(sub, common)
    helptext.complete(sub)
    return parser


def _jsonable(value):
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if hasattr(value, "item"):
        return _jsonable(value.item())
    return value


def one_line(text: object) -> str:
    """``text`` with its line breaks and runs of blanks folded into single spaces."""
    return " ".join(str(text).split())


def note(command: str, quiet: bool, text: str) -> None:
    """A one-line note on stderr, unless ``--quiet``."""
    if not quiet:
        print(f"{PROG} {command}: note: {one_line(text)}", file=sys.stderr)


class Terminated(KeyboardInterrupt):
    """SIGTERM (or SIGHUP) received: unwinds like an interrupt, so temporaries go."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _terminate(signum, _frame):
    raise Terminated(signum)


@contextlib.contextmanager
def _termination_unwinds():
    """SIGTERM and SIGHUP raise :class:`Terminated` in the block (main thread only)."""
    names = ("SIGTERM", "SIGHUP")
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    saved = {}
    for name in names:
        number = getattr(signal, name, None)
        if number is not None and signal.getsignal(number) is signal.SIG_DFL:
            saved[number] = signal.signal(number, _terminate)
    try:
        yield
    finally:
        for number, handler in saved.items():
            signal.signal(number, handler)


@contextlib.contextmanager
def _quiet_environment(quiet: bool):
    """``$TMEASY_QUIET`` set in the block when ``quiet`` (the processes a command
    starts, e.g. Dask workers, print no notes either); restored after it."""
    saved = os.environ.get(QUIET_ENV)
    if quiet:
        os.environ[QUIET_ENV] = "1"
    try:
        yield
    finally:
        if quiet and saved is None:
            os.environ.pop(QUIET_ENV, None)
        elif quiet:
            os.environ[QUIET_ENV] = saved


def _run(args) -> object:
    """Check the outputs, run the command; warnings and the package's notes (a
    compile, :mod:`tmeasy_sym.notes`) become one-line notes."""
    check_outputs(args)
    with (
        warnings.catch_warnings(),
        output_transaction(),
        notes_to(args.note),
        _quiet_environment(getattr(args, "quiet", False)),
    ):
        warnings.simplefilter("default")
        warnings.showwarning = lambda message, *_a, **_k: args.note(str(message))
        return args.func(args)


def _status(label: str, err: BaseException) -> int:
    """Print the one line of ``err`` and return the exit status (see the module docstring)."""
    if isinstance(err, SolverError):
        print(f"{label}: solver failed: {one_line(err)}", file=sys.stderr)
        return 3
    if isinstance(err, OutputError):
        print(f"{label}: {one_line(err)}", file=sys.stderr)
        return 1
    if isinstance(err, TMeasyError):
        print(f"{label}: {one_line(err)}", file=sys.stderr)
        return 3 if isinstance(err, IntegratorError) else 2
    if isinstance(err, Terminated):
        print(f"{label}: terminated ({err})", file=sys.stderr)
        return 128 + err.signum
    if isinstance(err, KeyboardInterrupt):
        print(f"{label}: interrupted", file=sys.stderr)
        return 130
    print(f"{label}: unexpected error {type(err).__name__}: {one_line(err)}", file=sys.stderr)
    return 1


class StdoutError(OSError):
    """Writing the standard output failed (a full disk, a closed pipe)."""


class _GuardedStdout:
    """``sys.stdout`` whose write failures raise :class:`StdoutError`, so that the
    handler can tell them from any other OSError of the command."""

    def __init__(self, stream) -> None:
        self._stream = stream

    def write(self, text: str) -> int:
        try:
            return self._stream.write(text)
        except OSError as err:
            raise StdoutError(err.errno, err.strerror) from None

    def flush(self) -> None:
        try:
            self._stream.flush()
        except OSError as err:
            raise StdoutError(err.errno, err.strerror) from None

    def __getattr__(self, name: str):
        return getattr(self._stream, name)


@contextlib.contextmanager
def _guarded_stdout():
    stream = sys.stdout
    sys.stdout = _GuardedStdout(stream)
    try:
        yield
    finally:
        sys.stdout = stream


def _stdout_failed(label: str, err: OSError) -> int:
    """One line for a standard output that cannot be written; stdout goes to
    /dev/null so that Python's flush at exit does not fail a second time."""
    print(f"{label}: cannot write the standard output: {err.strerror or err}", file=sys.stderr)
    with contextlib.suppress(OSError, ValueError, AttributeError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    return 1


def print_json(args, summary) -> None:
    """Print the JSON object of ``--json``: ``summary`` with ``version`` and the
    command's ``wall_time_s`` (since ``args.started``).

    Every JSON output goes through here (a command that prints its object
    before it fails, e.g. ``braking`` whose solver failed, calls it itself),
    except a command whose object is a map of names: it sets
    ``json_version=False`` and records them elsewhere.
    """
    if isinstance(summary, dict) and getattr(args, "json_version", True):
        wall = time.perf_counter() - getattr(args, "started", time.perf_counter())
        summary = {**summary, "version": package_version(), "wall_time_s": wall}
    print(json.dumps(_jsonable(summary)))


def solver_outcome(args, summary: dict, result, human: str) -> dict:
    """The end of a solver command: ``summary`` where ``result`` succeeded, else exit 3.

    With ``--json`` a failed result's object is printed before the failure
    (:func:`print_json`), without it the ``human`` text is printed; a failed
    result raises :class:`SolverError` with its message, led by its status
    where the message does not start with it.  ``result`` has ``success``,
    ``status`` and ``message``.
    """
    if args.json and not result.success:
        print_json(args, summary)  # then exit 3
    elif not args.json:
        print(human)
    if not result.success:
        message = result.message
        if not message.startswith(result.status):  # a message that names its status
            message = f"{result.status}: {message}"
        raise SolverError(message)
    return summary


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    started = time.perf_counter()
    try:
        parser = build_parser()  # imports the package: TMEASY_CACHE_SIZE is read here
    except TMeasyError as err:
        return _status(PROG, err)
    args = parser.parse_args(argv)
    args.note = partial(note, args.command, args.quiet)
    args.started = started
    label = f"{PROG} {args.command}"
    try:
        with _termination_unwinds(), _guarded_stdout():
            summary = _run(args)
            if args.json:
                print_json(args, summary)
            sys.stdout.flush()
    except StdoutError as err:
        return _stdout_failed(label, err)
    except (Exception, KeyboardInterrupt) as err:
        if os.environ.get("TMEASY_DEBUG") and not isinstance(
            err, (TMeasyError, KeyboardInterrupt)
        ):
            raise
        return _status(label, err)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
