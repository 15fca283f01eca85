"""An SX Function emitted as one straight-line C loop over structure-of-arrays inputs.

The batch kernel of :mod:`tmeasy_sym.codegen.batch` calls CasADi's generated
function once per point through a work vector, so the compiler cannot
vectorize across points.  :func:`soa_batch` instead walks the Function's
algorithm (``instruction_id``, ``instruction_input``, ``instruction_output``,
``instruction_constant``) and writes each instruction as a local ``double``
of the body of one loop,

.. code-block:: c

    const double v28 = shared0[16] / shared0[15];     /* the tire's algebra, once */
    #pragma omp simd
    for (i = start; i < stop; ++i) {
      const double v1 = in0[i]; ...; out0[i] = v72;   /* one point */
    }

where every component of a *varying* input and of an output is an array of
its own (``restrict`` pointers) and a *shared* input (the tire vector ``p``)
is read once.  Instructions that depend only on shared inputs and constants
(the tire's parameter algebra) are computed before the loop, as
loop-invariant scalars, so one kernel per tire structure serves every set of
tire values.  The body has no branches: ``fmin``, ``fmax``, ``sign``, the
comparisons and ``if_else_zero`` are conditional expressions on doubles,
which the compiler turns into blends, with CasADi's semantics for NaN and
signed zeros (``fmin``/``fmax`` return the other argument of a NaN, as
``std::fmin`` does; ``if_else(c, a, b)``, SX's ``if_else_zero(c, a) +
if_else_zero(!c, b)``, is one blend plus ``0.0``).  Repeated subexpressions
are shared by SX itself (CSE); divisions by one denominator share its
reciprocal, and a loop-invariant denominator is inverted before the loop.
The divisions in the loop are deferred (:class:`~.soa_emit._Fractions`:
values kept as numerator and denominator through sums, products and blends,
divided out only where a comparison, a square root or an output needs
them), and the quotients left share reciprocals where that saves a
division or takes one off the body's longest chain
(:func:`~.soa_emit._shared_reciprocals`): the hmmwv tire's steady forces
divide 5 times a point instead of 11, about 15 % faster, its dynamic tire
7 times instead of 15, 10 % faster (the loop's time is that of its chain of
divisions and square roots more than their number).  A chain of sums and
products of one varying value with loop-invariant ones (the load-dependent
characteristic values, of the load ratio) is one multiplication and one
addition, its coefficients made before the loop (:func:`~.soa_emit._affine`;
about 4 % faster).  Each of these costs a rounding or two (relative 1.1e-16
each); ``reciprocals=False`` keeps every division and step as it is.  The
loop also makes the entry checks of the batch API as it reads the inputs
(each varying input finite, the ones with a rule >= 0;
:meth:`SoaBatch.checked`), so they cost no second pass over memory.
``tmeasy_soa(n, in, out, threads, lows)`` splits the points into one
contiguous slice per OpenMP thread (without OpenMP, :class:`SoaBatch` runs
Python threads over slices: the call releases the GIL).

Compilation: ``-O3 -fno-math-errno`` (:mod:`tmeasy_sym.codegen.kernel_cache`:
compiled once per machine into the verified, locked cache, with a note
before the compile; OpenMP where the compiler has it) and GCC's
``no-trapping-math`` (value-safe: without it GCC does not if-convert the
blends and vectorizes nothing).  The loop is compiled twice,
``target_clones("avx2", "default")``, and the loader picks the AVX2 one where
the CPU has AVX2: one cached library serves any x86-64.  AVX2 without FMA,
and no fast-math, so the results are those of single calls of the Function
to rounding (the tests hold them to 1e-12 of each output's scale;
bit-identical with ``reciprocals=False``).  Two opt-ins, off by default,
each an argument of :func:`soa_batch` and an environment variable:

- ``native=True`` / ``TMEASY_NATIVE=1``: the SIMD extensions
  ``cc -march=native`` enables on this machine (FMA and AVX-512 included),
  written into the source as ``#pragma GCC target``, so they are part of the
  cache entry's name.  Off by default because a kernel cache may be shared
  by machines; fused multiply-adds change the last bits.
- ``fast_math=True`` / ``TMEASY_FAST_MATH=1``: ``#pragma GCC optimize
  ("fast-math")``: reassociation and no NaN/Inf semantics; the results then
  differ from single calls beyond rounding (not held to 1e-12 by the tests).

Functions with operations the emitter does not write (calls of other
Functions, ...) raise :class:`SoaUnsupported`; :func:`batch_kernel` then
gives the kernel of :mod:`tmeasy_sym.codegen.batch`.
"""

from __future__ import annotations

import ctypes
import os
import subprocess
import threading
import weakref
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from ..errors import ParameterError
from . import compiler as compilers
from .batch import compiled_batch
from .kernel_cache import KernelBuildError, fallback_note, load_compiled
from .soa_emit import SoaLayout, SoaUnsupported, soa_layout, soa_source

__all__ = [
    "FAST_MATH_ENV",
    "NATIVE_ENV",
    "OutputBlocks",
    "SoaBatch",
    "SoaLayout",
    "SoaUnsupported",
    "batch_kernel",
    "native_pragma",
    "soa_batch",
    "soa_layout",
    "soa_source",
]


#: Environment variables of the two opt-ins (any value but empty or ``0`` turns one on).
NATIVE_ENV = "TMEASY_NATIVE"
FAST_MATH_ENV = "TMEASY_FAST_MATH"
#: Optimization level of the kernels (:data:`~tmeasy_sym.codegen.kernel_cache.LEVELS`).
LEVEL = "O3"
#: Fewer points per thread than this: fewer threads (read at each call).
MIN_POINTS_PER_THREAD = 4096
#: SIMD extensions taken from ``-march=native`` when ``native`` is on.
_NATIVE_FEATURES = (
    *("sse3", "ssse3", "sse4.1", "sse4.2", "avx", "avx2", "fma", "f16c"),
    *("avx512f", "avx512dq", "avx512vl", "avx512bw", "avx512cd"),
)


def _flag(value: bool | None, env: str, name: str) -> bool:
    if value is None:
        return os.environ.get(env, "") not in ("", "0")
    if not isinstance(value, bool):
        raise ParameterError(name, value, "must be True, False or None (then $" + env + ")")
    return value


def native_pragma(compiler: str) -> str:
    """``#pragma GCC target(...)`` of the SIMD extensions ``compiler -march=native`` enables."""
    try:
        done = subprocess.run(
            [compiler, "-march=native", "-Q", "--help=target"],
            capture_output=True,
            text=True,
            timeout=60,
            check=False,
        )
    except (OSError, subprocess.SubprocessError) as err:
        raise ParameterError("native", True, f"{compiler} -march=native failed: {err}") from None
    enabled, tune = [], None
    for line in done.stdout.splitlines():
        parts = line.split()
        if len(parts) == 2 and parts[1] == "[enabled]" and parts[0][2:] in _NATIVE_FEATURES:
            enabled.append(parts[0][2:])
        if parts and parts[0] == "-mtune=" and len(parts) == 2:
            tune = parts[1]
    if done.returncode or not enabled:
        rule = f"{compiler} -march=native -Q --help=target names no SIMD extension"
        raise ParameterError("native", True, rule)
    features = ",".join([*enabled, *([f"tune={tune}"] if tune else [])])
    return f'#pragma GCC target("{features}")'


class OutputBlocks:
    """Recycled memory for the output blocks of one kernel.

    A fresh block of many megabytes costs the operating system's page faults
    and zeroing at its first write (for the dynamic tire's seven outputs at a
    million points, about 10 ms, half the kernel's own time), and the C
    library hands such blocks back at each free.  So a block of at least
    ``min_size`` doubles goes back here when the last array that views it
    is gone (a ``weakref.finalize`` on the block, which every result array
    views), and the next call of the same size takes it; at most
    ``keep`` free blocks are held (bounded; ``clear()`` empties them).
    Callers see ordinary arrays that stay valid as long as they are held.
    """

    def __init__(self, keep: int = 2, min_size: int = 1 << 17) -> None:
        self.keep, self.min_size = keep, min_size
        self._free: list[np.ndarray] = []
        self._lock = threading.Lock()

    def take(self, rows: int, n: int) -> np.ndarray:
        """An uninitialized (rows, n) block."""
        size = rows * n
        if size < self.min_size:
            return np.empty((rows, n))
        with self._lock:
            match = next((k for k, b in enumerate(self._free) if b.size == size), None)
            memory = self._free.pop(match) if match is not None else np.empty(size)
        # Every view of the block (results, their slices) has `flat` as its base.
        flat = np.frombuffer(memory.data, dtype=np.float64)
        finalizer = weakref.finalize(flat, self._give_back, memory)
        finalizer.atexit = False
        return flat.reshape(rows, n)

    def _give_back(self, memory: np.ndarray) -> None:
        with self._lock:
            self._free.append(memory)
            del self._free[: -self.keep]

    def clear(self) -> None:
        """Drop the free blocks (their memory goes back to the system)."""
        with self._lock:
            self._free.clear()


@dataclass(frozen=True, slots=True)
class SoaBatch:
    """A loaded structure-of-arrays kernel (:func:`soa_batch`); called like
    :class:`~tmeasy_sym.codegen.batch.CompiledBatch`.

    Attributes
    ----------
    path : Path
        The shared library.
    openmp : bool
        Whether the loop was compiled with OpenMP (else Python threads split it).
    native, fast_math, reciprocals : bool
        The options it was compiled with (:func:`soa_batch`).
    varying : tuple of int
        Inputs given per point.
    nnz_in, nnz_out : tuple of int
        Sizes of each input and output of one point.
    layout : SoaLayout
    blocks : OutputBlocks
        The recycled memory of the results.
    """

    path: Path
    openmp: bool
    native: bool
    fast_math: bool
    reciprocals: bool
    varying: tuple[int, ...]
    nnz_in: tuple[int, ...]
    nnz_out: tuple[int, ...]
    layout: SoaLayout
    _call: object = field(repr=False)
    blocks: OutputBlocks = field(default_factory=OutputBlocks, repr=False)

    def __call__(self, inputs, n: int, threads: int = 1) -> list[np.ndarray]:
        """Evaluate at ``n`` points.

        Parameters
        ----------
        inputs : sequence of array
            One per input: a varying one of shape (n, size) (or (n,) for a
            scalar), a shared one of shape (size,).
        n : int
            Number of points (>= 0).
        threads : int
            Threads (OpenMP, else Python threads over slices).

        Returns
        -------
        list of ndarray, one (n, size) array per output (views of one block,
        from ``blocks``).
        """
        return self.checked(inputs, n, threads)[0]

    def checked(
        self, inputs, n: int, threads: int = 1, nonnegative: tuple[int, ...] = ()
    ) -> tuple[list[np.ndarray], bool]:
        """:meth:`__call__` and whether a varying input holds a NaN or an infinity,
        or an input of ``nonnegative`` (indices) a negative entry, as the kernel
        found while reading them (the outputs are then not to be used)."""
        if len(inputs) != len(self.nnz_in):
            raise ParameterError("inputs", len(inputs), f"must be {len(self.nnz_in)} arrays")
        arrays = []
        for k, value in enumerate(inputs):
            rows = n if k in self.varying else 1
            a = np.asarray(value, dtype=np.float64)
            if a.size != rows * self.nnz_in[k]:
                raise ParameterError(f"input {k}", a.shape, f"needs {rows} x {self.nnz_in[k]}")
            arrays.append(a.reshape(rows, self.nnz_in[k]) if k in self.varying else a.ravel())
        columns = [np.ascontiguousarray(arrays[k][:, j]) for k, j in self.layout.columns]
        shared = [np.ascontiguousarray(arrays[k]) for k in self.layout.shared]
        lowest = np.finfo(np.float64).min  # a column without a rule: any finite value
        lows = np.array([0.0 if k in nonnegative else lowest for k, _ in self.layout.columns])
        block = self.blocks.take(len(self.layout.outputs), n)
        bad = bool(n) and not self._run([*columns, *shared], block, n, max(1, int(threads)), lows)
        outs, row = [], 0
        for m in self.nnz_out:
            outs.append(block[row : row + m].T)
            row += m
        return outs, bad

    def _run(
        self, ins: list[np.ndarray], block: np.ndarray, n: int, threads: int, lows: np.ndarray
    ) -> bool:
        """Run the kernel; True where every entry passed its checks."""
        ncol = len(self.layout.columns)
        pointer = ctypes.POINTER(ctypes.c_double)
        low_pointer = lows.ctypes.data_as(pointer)

        def call(start: int, stop: int) -> int:
            views = [a[start:stop] if c < ncol else a for c, a in enumerate(ins)]
            arg = (pointer * max(len(ins), 1))(*(a.ctypes.data_as(pointer) for a in views))
            rows = [r[start:stop].ctypes.data_as(pointer) for r in block]
            res = (pointer * max(len(block), 1))(*rows)
            return self._call(stop - start, arg, res, pieces if self.openmp else 1, low_pointer)

        pieces = min(threads, max(1, n // MIN_POINTS_PER_THREAD))
        if pieces == 1 or self.openmp:
            return bool(call(0, n))
        bounds = np.linspace(0, n, pieces + 1).astype(int)
        with ThreadPoolExecutor(pieces) as pool:
            return all(pool.map(call, bounds[:-1], bounds[1:]))


def soa_batch(
    F: ca.Function,
    varying: tuple[int, ...],
    compiler: str | None = None,
    *,
    native: bool | None = None,
    fast_math: bool | None = None,
    reciprocals: bool = True,
) -> SoaBatch:
    """``F`` as a structure-of-arrays C loop (the module docstring), from the cache.

    Parameters
    ----------
    F : casadi.Function
        An SX Function with dense column inputs.
    varying : tuple of int
        Indices of the inputs given per point; the others are shared.
    compiler : str, optional
        C compiler (default :func:`~tmeasy_sym.codegen.compiler.find_compiler`).
    native : bool, optional
        The SIMD extensions of this machine (default ``$TMEASY_NATIVE``, off).
    fast_math : bool, optional
        ``fast-math`` (default ``$TMEASY_FAST_MATH``, off): results then
        differ from single calls beyond rounding.
    reciprocals : bool
        Divisions by one denominator share its reciprocal, and loop-invariant
        denominators are inverted before the loop (default); False: every
        division as CasADi does it, results bit-identical to single calls
        (without ``native`` and ``fast_math``).

    Raises
    ------
    SoaUnsupported
        An operation without a straight-line form (use the kernel of
        :mod:`tmeasy_sym.codegen.batch`).
    ParameterError
        No C compiler (field ``CC``); ``native`` where the compiler cannot say
        what this machine has.
    KernelBuildError
        The compiler failed, or the cache folder cannot be written.
    """
    native = _flag(native, NATIVE_ENV, "native")
    fast_math = _flag(fast_math, FAST_MATH_ENV, "fast_math")
    compiler = compilers.required_compiler(compiler)
    pragmas = (native_pragma(compiler),) if native else ()
    if fast_math:
        pragmas += ('#pragma GCC optimize("fast-math")',)
    source, layout = soa_source(
        F, tuple(varying), pragmas=pragmas, native=native, reciprocals=reciprocals
    )

    def load(path: Path) -> ctypes.CDLL:
        library = ctypes.CDLL(str(path))
        library.tmeasy_soa_openmp.restype = ctypes.c_int
        library.tmeasy_soa.restype = ctypes.c_int
        library.tmeasy_soa.argtypes = [
            *(ctypes.c_long, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int, ctypes.c_void_p)
        ]
        return library

    what = f"the batch kernel of {F.name()}"
    lib = load_compiled(f"{F.name()}_soa", source, load, compiler, what=what, level=LEVEL)
    return SoaBatch(
        path=Path(lib._name),
        openmp=bool(lib.tmeasy_soa_openmp()),
        native=native,
        fast_math=fast_math,
        reciprocals=reciprocals,
        varying=tuple(varying),
        nnz_in=tuple(F.nnz_in(k) for k in range(F.n_in())),
        nnz_out=tuple(sum(o == k for o, _ in layout.outputs) for k in range(F.n_out())),
        layout=layout,
        _call=lib.tmeasy_soa,
    )


def batch_kernel(F: ca.Function, varying: tuple[int, ...], reciprocals: bool = True):
    """The fastest compiled batch kernel of ``F``: :func:`soa_batch` (with
    ``reciprocals`` as there), else (an operation without a straight-line form,
    or a source the compiler refuses) the per-point loop of
    :func:`~tmeasy_sym.codegen.batch.compiled_batch`.

    A vectorized kernel that fails to build while the per-point one builds is
    noted once (:func:`~tmeasy_sym.codegen.kernel_cache.fallback_note`).
    """
    try:
        return soa_batch(F, varying, reciprocals=reciprocals)
    except SoaUnsupported:
        return compiled_batch(F, varying)
    except KernelBuildError as err:
        if isinstance(err.fault, tuple) and err.fault[0] == "folder":
            raise  # the cache folder stops every kernel
        kernel = compiled_batch(F, varying)
        fallback_note(err, "evaluating with the per-point C kernel, not the vectorized one")
        return kernel
