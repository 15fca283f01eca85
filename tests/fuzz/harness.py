"""The fuzz tests' harness: a bad input must give its exit code (or exception
type), one line on stderr, no traceback, and leave every file that is not a
declared output of the run as it was.

Each ``test_fuzz_*.py`` file generates its cases as ``pytest.param(argv, code,
id=...)`` lists and runs them through :func:`run_bad` (a command line) or
:func:`raises_one_line` (a Python entry point).  ``pytest --collect-only -q
tests/fuzz`` counts them.
"""

from __future__ import annotations

import hashlib
import os
import stat
from collections.abc import Callable, Iterable
from pathlib import Path

import pytest

from tmeasy_sym.cli.main import main

#: SHA-256 of regular files by (path, device, inode, size, mtime, ctime): a file whose
#: status is unchanged has the same bytes (any write sets its ctime, which no call can
#: set back), so the inputs' 12 MB are read once per process, not twice per case.
_DIGESTS: dict[tuple, str] = {}


def _digest(path: str, info: os.stat_result) -> str:
    key = (path, info.st_dev, info.st_ino, info.st_size, info.st_mtime_ns, info.st_ctime_ns)
    if key not in _DIGESTS:
        _DIGESTS[key] = hashlib.sha256(Path(path).read_bytes()).hexdigest()
    return _DIGESTS[key]


def snapshot(*folders: str | os.PathLike) -> dict[str, tuple]:
    """Kind, mode, size and SHA-256 of every entry below ``folders`` (links not followed)."""
    state: dict[str, tuple] = {}
    for folder in folders:
        for root, dirs, files in os.walk(folder):
            for name in [*dirs, *files]:
                path = os.path.join(root, name)
                info = os.lstat(path)
                digest = None
                if stat.S_ISREG(info.st_mode):
                    digest = _digest(path, info)
                elif stat.S_ISLNK(info.st_mode):
                    digest = os.readlink(path)
                state[path] = (stat.S_IFMT(info.st_mode), info.st_mode & 0o7777, digest)
    return state


def changed(before: dict[str, tuple], after: dict[str, tuple], outputs: Iterable) -> list[str]:
    """Paths created, removed or changed between two snapshots, less ``outputs``."""
    allowed = {os.path.abspath(p) for p in outputs}
    paths = set(before) | set(after)
    return sorted(
        p for p in paths if before.get(p) != after.get(p) and os.path.abspath(p) not in allowed
    )


def run_bad(
    capsys,
    argv: list[str],
    code: int = 2,
    *,
    watch: Iterable[str | os.PathLike] = (),
    outputs: Iterable[str | os.PathLike] = (),
    words: str | None = None,
) -> str:
    """Run ``tmeasy argv`` in this process on a bad input.

    Asserts the exit ``code``, exactly one line on stderr (holding ``words``
    where given, compared as :func:`_plain` text), no traceback, nothing on
    stdout, and that no entry below the ``watch`` folders changed except the
    ``outputs``.  Returns the line.
    """
    before = snapshot(*watch)
    try:
        status = main(argv)
    except SystemExit as exit_:  # argparse
        status = exit_.code
    captured = capsys.readouterr()
    assert status == code, (argv, status, captured.err)
    assert captured.err.count("\n") == 1 and captured.err.endswith("\n"), (argv, captured.err)
    assert "Traceback" not in captured.err, (argv, captured.err)
    assert captured.out == "", (argv, captured.out)
    if words is not None:
        assert _plain(words) in _plain(captured.err), (argv, captured.err)
    assert changed(before, snapshot(*watch), outputs) == [], argv
    return captured.err


def _plain(text: str) -> str:
    """``text`` for a loose match: an option ``--slope-deg`` matches its field
    ``slope_deg``, ``--tbmax`` matches ``TBmax``."""
    return text.lstrip("-").lower().replace("-", "_")


def raises_one_line(
    call: Callable[[], object],
    error: type[BaseException] | tuple[type[BaseException], ...],
    words: str | None = None,
) -> BaseException:
    """``call()`` raises ``error`` whose message is one line (holding ``words``)."""
    with pytest.raises(error) as info:
        call()
    message = str(info.value)
    assert "\n" not in message.strip(), message
    if words is not None:
        assert words in message, message
    return info.value
