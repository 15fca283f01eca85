"""Notes: one-line messages on stderr: a wait the user did not ask for, or what a reader skipped.

Besides the note of :func:`~tmeasy_sym.params.io_tir.read_tir` (the keys of
a ``.tir`` file the Magic Formula model does not use, in one line), the
notes are those of a C compile (:func:`compiling`): every
compile into the kernel cache (:mod:`tmeasy_sym.codegen.kernel_cache`; once
per machine and kernel) and every explicit build (``tmeasy fmu``, ``tmeasy
codegen --build``) says what it compiles in one line before it starts and
its time in one line after it ends::

    tmeasy_sym: note: compiling the two-track interval block (4.5 MB of C, minutes), ...
    tmeasy_sym: note: compiled the two-track interval block in 151.2 s

A warm cache compiles nothing and prints nothing.  Progress is not a
warning, so notes do not go through :mod:`warnings` (``-W error`` would make
a compile fail): the Python API prints them as above on ``sys.stderr``;
``TMEASY_QUIET=1`` (any value but empty or ``0``) silences them.  The
command line prints them as ``tmeasy COMMAND: note: ...`` with its other
notes, and ``--quiet`` silences them (and sets ``TMEASY_QUIET`` for the
processes it starts).  :func:`notes_to` sends them elsewhere.
"""

from __future__ import annotations

import contextlib
import os
import sys
import threading
import time
from collections.abc import Callable, Iterator

#: Environment variable that silences the notes of the Python API.
QUIET_ENV = "TMEASY_QUIET"
_PREFIX = "tmeasy_sym: note: "
_LOCK = threading.Lock()
_sinks: list[Callable[[str], None]] = []


def quiet() -> bool:
    """Whether ``$TMEASY_QUIET`` silences the notes (set, and neither empty nor ``0``)."""
    return os.environ.get(QUIET_ENV, "") not in ("", "0")


def note(text: str) -> None:
    """One line ``text`` for the user: to the innermost :func:`notes_to` sink,
    else on ``sys.stderr`` unless :func:`quiet`."""
    line = " ".join(str(text).split())
    with _LOCK:
        sink = _sinks[-1] if _sinks else None
    if sink is not None:
        sink(line)
    elif not quiet():
        print(_PREFIX + line, file=sys.stderr, flush=True)


@contextlib.contextmanager
def notes_to(sink: Callable[[str], None]) -> Iterator[None]:
    """Send the notes of every thread to ``sink(line)`` in the block."""
    with _LOCK:
        _sinks.append(sink)
    try:
        yield
    finally:
        with _LOCK:
            _sinks.remove(sink)


def size_text(nbytes: int) -> str:
    """``nbytes`` as ``"6 kB"`` or ``"4.5 MB"``."""
    if nbytes >= 1_000_000:
        return f"{nbytes / 1e6:.1f} MB"
    return f"{max(1, round(nbytes / 1e3))} kB"


#: C source per second of ``cc -O2`` on one loaded core: the estimate of a compile's
#: time in its first note (measured: 6 kB in 0.3 s, 105 kB in 1.3 s, 4.5 MB in 150 s).
SOURCE_BYTES_PER_S = 30_000.0


def duration_text(nbytes: int) -> str:
    """A rough time for compiling ``nbytes`` of C: ``"seconds"`` or ``"minutes"``."""
    return "minutes" if nbytes / SOURCE_BYTES_PER_S >= 60 else "seconds"


@contextlib.contextmanager
def compiling(what: str, detail: str = "") -> Iterator[None]:
    """Note ``compiling WHAT (DETAIL)`` before the block and ``compiled WHAT in T s``
    after it; a block that raises has no second note (its error says why)."""
    note(f"compiling {what}" + (f" ({detail})" if detail else ""))
    started = time.perf_counter()
    yield
    note(f"compiled {what} in {time.perf_counter() - started:.1f} s")
