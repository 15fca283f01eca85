"""The C of an SX Function as one straight-line loop over structure-of-arrays inputs.

:func:`soa_source` writes the loop :mod:`tmeasy_sym.codegen.soa` compiles
and calls (that module's docstring has the whole story): one local double
per instruction of the Function's algorithm, the instructions of the shared
inputs alone before the loop, branch-free forms of the comparisons and
selections (``_Blends``), shared reciprocals.  Nothing here compiles.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import casadi as ca

from ..errors import TMeasyError
from .batch import dense_kernel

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
#include <float.h>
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

/* Points [start, stop): in = the columns, then the shared inputs; out = the output
   columns.  Returns 0 where a column holds a NaN or an infinity, or an entry below
   its lower bound (lows[c]: 0 for a column that must be >= 0, else -DBL_MAX): the
   entry checks of the batch API, made as the inputs are read. */
TMEASY_CLONES
static int tmeasy_soa_range(long start, long stop, const double *const *in, double *const *out,
                            const double *lows) {{
{pointers}
  {lows}
  long i;
  double ok = 1.0; /* a blend and a min reduction: GCC vectorizes it for SSE2 too */
  {before}
#ifdef _OPENMP
  #pragma omp simd reduction(min:ok)
#else
  #pragma GCC ivdep
#endif
  for (i = start; i < stop; ++i) {{
    {body}
    ok = ({check}) ? ok : 0.0;
  }}
  return ok == 1.0;
}}

/* The n points on up to `threads` threads, each a contiguous slice; 1 where every
   entry passed the checks. */
int tmeasy_soa(long n, const double *const *in, double *const *out, int threads,
               const double *lows) {{
  int ok = 1;
#ifdef _OPENMP
  if (threads > 1) {{
    #pragma omp parallel num_threads(threads) reduction(&:ok)
    {{
      long t = omp_get_thread_num(), m = omp_get_num_threads();
      long chunk = ((n + m - 1) / m + 7) / 8 * 8;
      long start = t * chunk, stop = start + chunk < n ? start + chunk : n;
      if (start < stop) ok &= tmeasy_soa_range(start, stop, in, out, lows);
    }}
    return ok;
  }}
#endif
  (void)threads;
  ok = tmeasy_soa_range(0, n, in, out, lows);
  return ok;
}}
"""


class SoaUnsupported(TMeasyError, ValueError):
    """The Function has an operation (or a layout) the straight-line emitter does not write."""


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

    def read(k: int, j: int) -> tuple[str, bool]:
        if k in shared:
            return f"shared{shared[k]}[{j}]", True
        return f"in{column[(k, j)]}[i]", False

    return _instruction_steps(kernel, read, lambda k, j: output[(k, j)])


def _instruction_steps(kernel: ca.Function, read, target, given=None) -> list[tuple]:
    """:func:`_steps` with ``read(input, component) -> (C expression, invariant)``
    and ``target(output, component) -> key`` of the output writes; ``given`` maps
    ``(op, input, component)`` of a unary operation on an input to the C
    expression of its value (computed by the caller)."""
    work: dict[int, str] = {}  # work-vector slot -> the C name of its current value
    invariant: set[str] = set()
    inputs: dict[str, tuple[int, int]] = {}  # C name -> the input entry it holds
    given = given or {}
    steps = []
    for k in range(kernel.n_instructions()):
        op = kernel.instruction_id(k)
        args, res = kernel.instruction_input(k), kernel.instruction_output(k)
        if op == ca.OP_OUTPUT:
            steps.append((None, target(res[0], res[1]), [work[args[0]]], "", False))
            continue
        names = []
        if op == ca.OP_CONST:
            expr, fixed = _literal(kernel.instruction_constant(k)), True
        elif op == ca.OP_INPUT:
            expr, fixed = read(args[0], args[1])
            inputs[f"v{k}"] = (args[0], args[1])
        elif len(args) == 1 and (op, *inputs.get(work[args[0]], (-1, -1))) in given:
            expr = given[(op, *inputs[work[args[0]]])]
            fixed = work[args[0]] in invariant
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
    return _lines(
        _steps(kernel, layout),
        lambda o, value: f"out{o}[i] = {value};",
        range(len(layout.outputs)),
        reciprocals,
    )


def straight_lines(
    kernel: ca.Function,
    read,
    write,
    outputs,
    *,
    reciprocals: bool = True,
    prefix: str = "",
    given: dict | None = None,
) -> tuple[list[str], list[str]]:
    """C lines of ``kernel``'s algorithm for any array layout: (invariant lines, the rest).

    ``read(input, component)`` gives the C expression of an input's entry and
    whether it is loop-invariant; ``write(key, value)`` the C statement that
    stores a value, where ``key`` is ``(output, component)``; ``outputs`` are
    the keys every call writes (those no instruction writes get ``0.0``).
    The names of the locals start with ``prefix`` (``v`` after it), so that
    several kernels share one C function.  ``given`` maps ``(op, input,
    component)`` of a unary operation on an input entry (``ca.OP_COS`` of
    the yaw angle) to the C expression of a value the caller computes once.
    The forms of :func:`soa_source`: branch-free blends and, with
    ``reciprocals``, shared reciprocals.
    """
    steps = _instruction_steps(kernel, read, lambda k, j: (k, j), given)
    if prefix:
        steps = [_renamed(step, prefix) for step in steps]
    return _lines(steps, write, list(outputs), reciprocals)


def _renamed(step: tuple, prefix: str) -> tuple:
    def sub(text: str) -> str:
        return re.sub(r"\bv(\d+)\b", rf"{prefix}v\1", text)

    name, op, names, expr, fixed = step
    if name is None:
        return (None, op, [sub(n) for n in names], expr, fixed)
    return (sub(name), op, [sub(n) for n in names], sub(expr), fixed)


def _lines(steps: list[tuple], write, outputs, reciprocals: bool) -> tuple[list[str], list[str]]:
    """Lines of :func:`_body` from the steps; ``write(key, value)`` stores an output."""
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
            body.append(write(step[1], step[2][0]))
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
    for o in outputs:
        if o not in written:
            body.append(write(o, "0.0"))
    return before, body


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
        lows=" ".join(f"const double low{c} = lows[{c}];" for c in range(len(layout.columns))),
        check=" & ".join(
            f"(in{c}[i] >= low{c}) & (in{c}[i] <= DBL_MAX)" for c in range(len(layout.columns))
        )
        or "1",
    )
    return source, layout
