"""SUNDIALS' own messages: kept off stderr and folded into the error that reports them.

When IDAS fails, SUNDIALS prints its reason ("At t = 0.066 and h = 2.8e-09,
the error test failed repeatedly or with |h| = hmin.") through CasADi to
Python's ``sys.stderr``, and CasADi raises a RuntimeError that names only the
return flag (``IDASolve returned "IDA_ERR_FAIL"``) among source paths.  Where
the library handles the failure (a replay that tries another start, a
simulation that reports it), that line is noise on a successful run, or a
second line beside the command's one-line error.

:func:`captured` collects what the calling thread writes to ``sys.stderr``
inside it (other threads still write through); :func:`failure` makes one
line of the flag and SUNDIALS' reason.  While any thread is inside
:func:`captured`, ``sys.stderr`` is a thin filter over the stream it was; the
last one out puts the stream back.
"""

from __future__ import annotations

import re
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager

_local = threading.local()
_lock = threading.Lock()
_active = 0


class _ThreadFilter:
    """``sys.stderr`` while a thread captures: its writes are kept, others pass."""

    def __init__(self, stream) -> None:
        self.stream = stream

    def write(self, text: str) -> int:
        lines = getattr(_local, "lines", None)
        if lines is None:
            return self.stream.write(text)
        lines.append(text)
        return len(text)

    def flush(self) -> None:
        self.stream.flush()

    def __getattr__(self, name: str):
        return getattr(self.stream, name)


@contextmanager
def captured() -> Iterator[list[str]]:
    """Keep this thread's writes to ``sys.stderr`` in the yielded list.

    Nested use shares the outer list.
    """
    global _active
    outer = getattr(_local, "lines", None)
    if outer is not None:
        yield outer
        return
    with _lock:
        if _active == 0 and not isinstance(sys.stderr, _ThreadFilter):
            sys.stderr = _ThreadFilter(sys.stderr)
        _active += 1
    _local.lines = lines = []
    try:
        yield lines
    finally:
        _local.lines = None
        with _lock:
            _active -= 1
            if _active == 0 and isinstance(sys.stderr, _ThreadFilter):
                sys.stderr = sys.stderr.stream


_FLAG = re.compile(r'(\w+) returned "(\w+)"')


def failure(err: BaseException, lines: list[str]) -> str:
    """One line: SUNDIALS' reason (if it gave one) and the return flag of ``err``.

    E.g. "At t = 0.537, mxstep steps taken before reaching tout (IDASolve:
    IDA_TOO_MUCH_WORK)";
    without either, ``err``'s text on one line.
    """
    reason = " ".join(" ".join(lines).split()).replace(", ,", ",").rstrip(".")
    flag = _FLAG.search(str(err))
    flag = flag and f"{flag.group(1)}: {flag.group(2)}"
    if reason and flag:
        return f"{reason} ({flag})"
    if reason or flag:
        return reason or flag
    return " ".join(str(err).split())
