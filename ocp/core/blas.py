"""The thread count of CasADi's bundled OpenBLAS, which MUMPS uses inside IPOPT.

CasADi ships its own OpenBLAS (``libcasadi-tp-openblas``; numpy's is another
library and is not touched).  MUMPS calls it for the dense kernels of its
fronts, which are small for a collocation NLP; OpenBLAS's worker threads
then spin on ``sched_yield`` between the calls.  Measured on the braking NLP
at 20 m/s (N = 100, 400, 800, best of 3, one process, two cores): the same
wall time with 1 thread as with 2, and the process's CPU time 5.75 s user +
0.15 s system against 6.71 s + 3.15 s, so that a loaded machine (CI, a
parameter study on every core) loses less to the spinning.

:func:`limit_threads` sets the count once per process, when a solver is
built (:class:`ocp.core.options.SolverOptions` ``blas_threads``); it is not
changed around each solve, because setting it while another thread is
inside OpenBLAS is not safe.
"""

from __future__ import annotations

import ctypes
import threading
from functools import cache
from pathlib import Path

import casadi as ca

_LOCK = threading.Lock()
_DONE: set[int] = set()


@cache
def _library() -> ctypes.CDLL | None:
    """CasADi's OpenBLAS, or None where this CasADi build has none."""
    for path in sorted(Path(ca.__file__).parent.glob("libcasadi-tp-openblas.so*")):
        try:
            lib = ctypes.CDLL(str(path))
            lib.openblas_set_num_threads.argtypes = [ctypes.c_int]
            lib.openblas_get_num_threads.restype = ctypes.c_int
            return lib
        except (OSError, AttributeError):
            continue
    return None


def threads() -> int | None:
    """The bundled OpenBLAS's thread count (None without one)."""
    lib = _library()
    return None if lib is None else int(lib.openblas_get_num_threads())


def limit_threads(count: int | None) -> None:
    """Set the bundled OpenBLAS to ``count`` threads, once per process and count.

    ``None`` leaves it as it is.  Without the library (another CasADi build)
    nothing happens.
    """
    if count is None:
        return
    with _LOCK:
        if count in _DONE:
            return
        lib = _library()
        if lib is not None and lib.openblas_get_num_threads() != count:
            lib.openblas_set_num_threads(count)
        _DONE.add(count)
