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
reciprocal, and a loop-invariant denominator is inverted before the loop
(one more rounding each, relative 1.1e-16; ``reciprocals=False`` keeps every
division).  ``tmeasy_soa(n, in, out, threads)`` splits the points into one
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
import math
import os
import subprocess
import threading
import weakref
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from ..errors import ParameterError, TMeasyError
from . import generate
from .batch import dense_kernel
from .kernel_cache import load_compiled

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

_BINARY_COMPARE = {
    ca.OP_LT: "<",
    ca.OP_LE: "<=",
    ca.OP_EQ: "==",
    ca.OP_NE: "!=",
}
#: C of each operation over its arguments {0}, {1} (all doubles).
_TEMPLATES = {
    ca.OP_ASSIGN: "{0}",
    ca.OP_ADD: "{0} + {1}",
    ca.OP_SUB: "{0} - {1}",
    ca.OP_MUL: "{0} * {1}",
    ca.OP_DIV: "{0} / {1}",
    ca.OP_NEG: "-{0}",
    ca.OP_TWICE: "{0} + {0}",
    ca.OP_SQ: "{0} * {0}",
    ca.OP_INV: "1.0 / {0}",
    ca.OP_SQRT: "sqrt({0})",
    ca.OP_FABS: "fabs({0})",
    ca.OP_EXP: "exp({0})",
    ca.OP_LOG: "log({0})",
    ca.OP_POW: "pow({0}, {1})",
    ca.OP_CONSTPOW: "pow({0}, {1})",
    ca.OP_SIN: "sin({0})",
    ca.OP_COS: "cos({0})",
    ca.OP_TAN: "tan({0})",
    ca.OP_ASIN: "asin({0})",
    ca.OP_ACOS: "acos({0})",
    ca.OP_ATAN: "atan({0})",
    ca.OP_ATAN2: "atan2({0}, {1})",
    ca.OP_SINH: "sinh({0})",
    ca.OP_COSH: "cosh({0})",
    ca.OP_TANH: "tanh({0})",
    ca.OP_ASINH: "asinh({0})",
    ca.OP_ACOSH: "acosh({0})",
    ca.OP_ATANH: "atanh({0})",
    ca.OP_ERF: "erf({0})",
    ca.OP_FLOOR: "floor({0})",
    ca.OP_CEIL: "ceil({0})",
    ca.OP_FMOD: "fmod({0}, {1})",
    ca.OP_COPYSIGN: "copysign({0}, {1})",
    ca.OP_HYPOT: "hypot({0}, {1})",
    ca.OP_LOG1P: "log1p({0})",
    ca.OP_EXPM1: "expm1({0})",
    # Branch-free forms (blends) with CasADi's semantics:
    **{op: f"({{0}} {sym} {{1}}) ? 1.0 : 0.0" for op, sym in _BINARY_COMPARE.items()},
    ca.OP_NOT: "({0} == 0.0) ? 1.0 : 0.0",
    ca.OP_AND: "(({0} != 0.0) & ({1} != 0.0)) ? 1.0 : 0.0",
    ca.OP_OR: "(({0} != 0.0) | ({1} != 0.0)) ? 1.0 : 0.0",
    ca.OP_IF_ELSE_ZERO: "({0} != 0.0) ? {1} : 0.0",
    # std::fmin/fmax: a NaN argument yields the other one.
    ca.OP_FMIN: "(({0} <= {1}) | ({1} != {1})) ? {0} : {1}",
    ca.OP_FMAX: "(({0} >= {1}) | ({1} != {1})) ? {0} : {1}",
    ca.OP_SIGN: "({0} < 0.0) ? -1.0 : (({0} > 0.0) ? 1.0 : {0})",
}

#: Where the compiler has ``target_clones`` (GCC, clang on x86-64): the loop is
#: compiled for AVX2 and for the baseline, chosen when the library loads.
_CLONES = """\
#if defined(__x86_64__) && defined(__has_attribute)
#if __has_attribute(target_clones)
#define TMEASY_CLONES __attribute__((target_clones("avx2", "default")))
#endif
#endif"""

_TEMPLATE = """\
/* {name}: {instructions} instructions, {hoisted} of them before the loop. */
#if defined(__GNUC__) && !defined(__clang__)
/* No floating-point traps are observed: GCC then if-converts the blends. */
#pragma GCC optimize("no-trapping-math")
#endif
{pragmas}
#include <math.h>
#ifdef _OPENMP
#include <omp.h>
#endif
{clones}
#ifndef TMEASY_CLONES
#define TMEASY_CLONES
#endif

int tmeasy_soa_openmp(void) {{
#ifdef _OPENMP
  return 1;
#else
  return 0;
#endif
}}

/* Points [start, stop): in = the columns, then the shared inputs; out = the output columns. */
TMEASY_CLONES
static void tmeasy_soa_range(long start, long stop, const double *const *in, double *const *out) {{
{pointers}
  long i;
  {before}
#ifdef _OPENMP
  #pragma omp simd
#else
  #pragma GCC ivdep
#endif
  for (i = start; i < stop; ++i) {{
    {body}
  }}
}}

/* The n points on up to `threads` threads, each a contiguous slice. */
void tmeasy_soa(long n, const double *const *in, double *const *out, int threads) {{
#ifdef _OPENMP
  if (threads > 1) {{
    #pragma omp parallel num_threads(threads)
    {{
      long t = omp_get_thread_num(), m = omp_get_num_threads();
      long chunk = ((n + m - 1) / m + 7) / 8 * 8;
      long start = t * chunk, stop = start + chunk < n ? start + chunk : n;
      if (start < stop) tmeasy_soa_range(start, stop, in, out);
    }}
    return;
  }}
#endif
  (void)threads;
  tmeasy_soa_range(0, n, in, out);
}}
"""


class SoaUnsupported(TMeasyError, ValueError):
    """The Function has an operation (or a layout) the straight-line emitter does not write."""


def _flag(value: bool | None, env: str, name: str) -> bool:
    if value is None:
        return os.environ.get(env, "") not in ("", "0")
    if not isinstance(value, bool):
        raise ParameterError(name, value, "must be True, False or None (then $" + env + ")")
    return value


def _literal(x: float) -> str:
    if math.isnan(x):
        return "NAN"
    if math.isinf(x):
        return "INFINITY" if x > 0 else "-INFINITY"
    return repr(float(x))  # the shortest repr that reads back as the same double


@dataclass(frozen=True, slots=True)
class SoaLayout:
    """Where each array of the kernel comes from.

    Attributes
    ----------
    columns : tuple of (input, component)
        The per-point arrays, in the order of the kernel's ``in`` pointers.
    shared : tuple of int
        The inputs shared by every point, after the columns.
    outputs : tuple of (output, component)
        The per-point output arrays, in the order of ``out``.
    """

    columns: tuple[tuple[int, int], ...]
    shared: tuple[int, ...]
    outputs: tuple[tuple[int, int], ...]


def soa_layout(kernel: ca.Function, varying: tuple[int, ...]) -> SoaLayout:
    """The arrays of the kernel of ``kernel`` (dense column inputs and outputs)."""
    columns = tuple(
        (k, j) for k in range(kernel.n_in()) if k in varying for j in range(kernel.nnz_in(k))
    )
    shared = tuple(k for k in range(kernel.n_in()) if k not in varying)
    outputs = tuple((k, j) for k in range(kernel.n_out()) for j in range(kernel.nnz_out(k)))
    return SoaLayout(columns, shared, outputs)


def _steps(kernel: ca.Function, layout: SoaLayout) -> list[tuple]:
    """The algorithm as ``(name, op, argument names, C expression, invariant)``
    steps, and ``(None, output index, [value name], "", False)`` for the output writes."""
    column = {key: c for c, key in enumerate(layout.columns)}
    shared = {k: s for s, k in enumerate(layout.shared)}
    output = {key: o for o, key in enumerate(layout.outputs)}
    work: dict[int, str] = {}  # work-vector slot -> the C name of its current value
    invariant: set[str] = set()
    steps = []
    for k in range(kernel.n_instructions()):
        op = kernel.instruction_id(k)
        args, res = kernel.instruction_input(k), kernel.instruction_output(k)
        if op == ca.OP_OUTPUT:
            steps.append((None, output[(res[0], res[1])], [work[args[0]]], "", False))
            continue
        names = []
        if op == ca.OP_CONST:
            expr, fixed = _literal(kernel.instruction_constant(k)), True
        elif op == ca.OP_INPUT and args[0] in shared:
            expr, fixed = f"shared{shared[args[0]]}[{args[1]}]", True
        elif op == ca.OP_INPUT:
            expr, fixed = f"in{column[(args[0], args[1])]}[i]", False
        elif op in _TEMPLATES:
            names = [work[a] for a in args]
            expr = _TEMPLATES[op].format(*names)
            fixed = all(n in invariant for n in names)
        else:
            opname = next((n for n, v in vars(ca).items() if n.startswith("OP_") and v == op), op)
            raise SoaUnsupported(f"{kernel.name()}: operation {opname} has no straight-line form")
        name = f"v{k}"
        if fixed:
            invariant.add(name)
        steps.append((name, op, names, expr, fixed))
        work[res[0]] = name
    return steps


class _Blends:
    """Conditions kept as C conditions, not as doubles 0/1 tested again.

    A comparison, ``not``, ``and`` and ``or`` is still a double (for any
    arithmetic use; the compiler drops the unused ones), but ``if_else_zero``
    and the logic ops read the condition itself; and ``if_else_zero(c, a) +
    if_else_zero(!c, b)``, CasADi's ``if_else(c, a, b)``, becomes one blend
    ``(c ? a : b) + 0.0`` (the ``+ 0.0`` keeps the sign of a zero as the sum did);
    where a and b are both divisions (the branches of TMeasy's curve, F/s
    over three ranges of s), the operands are chosen and divided once,
    ``(c ? na : nb) / (c ? da : db) + 0.0``: the active branch's division
    exactly, and the inactive ones (discarded by ``if_else_zero`` anyway) not
    at all.
    """

    def __init__(self) -> None:
        self.cond: dict[str, str] = {}
        self.negation: dict[str, str] = {}  # name of not(x) -> x
        self.choice: dict[str, tuple[str, str]] = {}  # if_else_zero -> (condition, value)
        self.quotient: dict[str, tuple[str, str]] = {}  # a division -> (numerator, denominator)

    def test(self, name: str) -> str:
        return self.cond.get(name, f"({name} != 0.0)")

    def rewrite(self, name: str, op: int, names: list[str], expr: str) -> str:
        if op in _BINARY_COMPARE:
            self.cond[name] = f"({names[0]} {_BINARY_COMPARE[op]} {names[1]})"
        elif op == ca.OP_NOT:
            self.cond[name] = f"(!{self.test(names[0])})"
            self.negation[name] = names[0]
        elif op in (ca.OP_AND, ca.OP_OR):
            sym = "&" if op == ca.OP_AND else "|"
            self.cond[name] = f"({self.test(names[0])} {sym} {self.test(names[1])})"
        else:
            return self._select(name, op, names, expr)
        return f"{self.cond[name]} ? 1.0 : 0.0"

    def _select(self, name: str, op: int, names: list[str], expr: str) -> str:
        if op == ca.OP_IF_ELSE_ZERO:
            self.choice[name] = (names[0], names[1])
            return f"{self.test(names[0])} ? {names[1]} : 0.0"
        if op == ca.OP_ADD and names[0] in self.choice and names[1] in self.choice:
            (c1, a), (c2, b) = self.choice[names[0]], self.choice[names[1]]
            if self.negation.get(c1) == c2:
                c1, a, b = c2, b, a
            elif self.negation.get(c2) != c1:
                return expr
            test = self.test(c1)
            if a in self.quotient and b in self.quotient:  # one division of the chosen operands
                (na, da), (nb, db) = self.quotient[a], self.quotient[b]
                num, den = f"({test} ? {na} : {nb})", f"({test} ? {da} : {db})"
                self.quotient[name] = (num, den)
                return f"({num} / {den}) + 0.0"
            return f"({test} ? {a} : {b}) + 0.0"
        return expr


def _body(
    kernel: ca.Function, layout: SoaLayout, reciprocals: bool
) -> tuple[list[str], list[str]]:
    """C lines before the loop (loop-invariant) and of the loop body.

    With ``reciprocals``, the divisions in the loop by one denominator share
    its reciprocal (computed once per point), and a loop-invariant
    denominator is inverted once before the loop: a multiplication in
    place of a division, one more rounding (relative 1.1e-16) each.
    """
    steps = _steps(kernel, layout)
    invariant = {s[0] for s in steps if s[0] is not None and s[4]}
    uses: dict[str, int] = {}
    for name, op, names, _, fixed in steps:
        if name is not None and op == ca.OP_DIV and not fixed:
            uses[names[1]] = uses.get(names[1], 0) + 1
    shared = {d for d, count in uses.items() if reciprocals and (count > 1 or d in invariant)}
    before, body, written, inverted = [], [], set(), set()
    blends = _Blends()
    for step in steps:
        if step[0] is None:
            body.append(f"out{step[1]}[i] = {step[2][0]};")
            written.add(step[1])
            continue
        name, op, names, expr, fixed = step
        if op == ca.OP_DIV and not fixed and names[1] in shared:
            den = names[1]
            if den not in inverted:
                (before if den in invariant else body).append(
                    f"const double r{den} = 1.0 / {den};"
                )
                inverted.add(den)
            expr = f"{names[0]} * r{den}"
        elif op == ca.OP_DIV and not fixed:
            blends.quotient[name] = (names[0], names[1])
        expr = blends.rewrite(name, op, names, expr)
        (before if fixed else body).append(f"const double {name} = {expr};")
    for o in range(len(layout.outputs)):
        if o not in written:
            body.append(f"out{o}[i] = 0.0;")
    return before, body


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


def soa_source(
    F: ca.Function,
    varying: tuple[int, ...],
    *,
    pragmas: tuple[str, ...] = (),
    native: bool = False,
    reciprocals: bool = True,
) -> tuple[str, SoaLayout]:
    """C of ``tmeasy_soa`` (the loop of the module docstring) and its array layout.

    Raises
    ------
    SoaUnsupported
        ``F`` is not an SX Function or has an operation without a C form here.
    """
    if not F.is_a("SXFunction"):
        raise SoaUnsupported(f"{F.name()}: not an SX Function")
    kernel = dense_kernel(F, F.name())
    layout = soa_layout(kernel, tuple(varying))
    before, body = _body(kernel, layout, reciprocals)
    pointers = [f"  const double *restrict in{c} = in[{c}];" for c in range(len(layout.columns))]
    pointers += [
        f"  const double *restrict shared{s} = in[{len(layout.columns) + s}];"
        for s in range(len(layout.shared))
    ]
    pointers += [f"  double *restrict out{o} = out[{o}];" for o in range(len(layout.outputs))]
    clones = "" if native else _CLONES
    source = _TEMPLATE.format(
        name=F.name(),
        instructions=F.n_instructions(),
        hoisted=len(before),
        pragmas="\n".join(pragmas),
        clones=clones,
        pointers="\n".join(pointers),
        before="\n  ".join(before),
        body="\n    ".join(body),
    )
    return source, layout


class OutputBlocks:
    """Recycled memory for the output blocks of one kernel.

    A fresh block of many megabytes costs the operating system's page faults
    and zeroing at its first write (for the dynamic tire's seven outputs at a
    million points, about 10 ms, half the kernel's own time), and the C
    library hands such blocks back at each free.  So a block of at least
    :attr:`min_size` doubles goes back here when the last array that views it
    is gone (a ``weakref.finalize`` on the block, which every result array
    views), and the next call of the same size takes it; at most
    :attr:`keep` free blocks are held (bounded; :func:`clear` empties them).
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
        from :attr:`blocks`).
        """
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
        block = self.blocks.take(len(self.layout.outputs), n)
        if n:
            self._run([*columns, *shared], block, n, max(1, int(threads)))
        outs, row = [], 0
        for m in self.nnz_out:
            outs.append(block[row : row + m].T)
            row += m
        return outs

    def _run(self, ins: list[np.ndarray], block: np.ndarray, n: int, threads: int) -> None:
        ncol = len(self.layout.columns)
        pointer = ctypes.POINTER(ctypes.c_double)

        def call(start: int, stop: int) -> None:
            views = [a[start:stop] if c < ncol else a for c, a in enumerate(ins)]
            arg = (pointer * max(len(ins), 1))(*(a.ctypes.data_as(pointer) for a in views))
            rows = [r[start:stop].ctypes.data_as(pointer) for r in block]
            res = (pointer * max(len(block), 1))(*rows)
            self._call(stop - start, arg, res, pieces if self.openmp else 1)

        pieces = min(threads, max(1, n // MIN_POINTS_PER_THREAD))
        if pieces == 1 or self.openmp:
            call(0, n)
            return
        bounds = np.linspace(0, n, pieces + 1).astype(int)
        with ThreadPoolExecutor(pieces) as pool:
            list(pool.map(call, bounds[:-1], bounds[1:]))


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
        C compiler (default :func:`~tmeasy_sym.codegen.generate.find_compiler`).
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
    compiler = compiler or generate.find_compiler()
    if compiler is None:
        raise ParameterError("CC", os.environ.get("CC"), "no C compiler found (cc, gcc, clang)")
    pragmas = (native_pragma(compiler),) if native else ()
    if fast_math:
        pragmas += ('#pragma GCC optimize("fast-math")',)
    source, layout = soa_source(
        F, tuple(varying), pragmas=pragmas, native=native, reciprocals=reciprocals
    )

    def load(path: Path) -> ctypes.CDLL:
        library = ctypes.CDLL(str(path))
        library.tmeasy_soa_openmp.restype = ctypes.c_int
        library.tmeasy_soa.restype = None
        library.tmeasy_soa.argtypes = [
            ctypes.c_long,
            ctypes.c_void_p,
            ctypes.c_void_p,
            ctypes.c_int,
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


def batch_kernel(F: ca.Function, varying: tuple[int, ...]):
    """The fastest compiled batch kernel of ``F``: :func:`soa_batch`, else (an
    operation without a straight-line form, or a source the compiler refuses)
    the per-point loop of :func:`~tmeasy_sym.codegen.batch.compiled_batch`.

    A vectorized kernel that fails to build while the per-point one builds is
    noted once (:func:`~tmeasy_sym.codegen.kernel_cache.fallback_note`).
    """
    from .batch import compiled_batch
    from .kernel_cache import KernelBuildError, fallback_note

    try:
        return soa_batch(F, varying)
    except SoaUnsupported:
        return compiled_batch(F, varying)
    except KernelBuildError as err:
        if isinstance(err.fault, tuple) and err.fault[0] == "folder":
            raise  # the cache folder stops every kernel
        kernel = compiled_batch(F, varying)
        fallback_note(err, "evaluating with the per-point C kernel, not the vectorized one")
        return kernel
