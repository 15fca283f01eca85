"""The C of an SX Function as one straight-line loop over structure-of-arrays inputs.

:func:`soa_source` writes the loop :mod:`tmeasy_sym.codegen.soa` compiles
and calls (that module's docstring has the whole story): one local double
per instruction of the Function's algorithm, the instructions of the shared
inputs alone before the loop, branch-free forms of the comparisons and
selections (``_Blends``), deferred divisions (:class:`_Fractions`),
shared reciprocals (:func:`_shared_reciprocals`) and folded chains of
loop-invariant coefficients (:func:`_affine`).  :func:`straight_lines`,
the same forms for any array layout, can also defer the divisions
(``fractions``: the lane kernel's tire,
:mod:`tmeasy_sym.codegen.vehicle_lanes`), and :func:`scaled_lines` carries
the multiplications by powers of two of such lines as exact scales and
:func:`paired_quotients` makes ``a / b`` and ``b / a`` by one division.
Nothing here compiles.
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


#: The most factors of a deferred denominator in :func:`soa_source`'s loop (:class:`_Fractions`).
FRACTIONS = 8
#: Cycles by which a denominator is known before its numerator for its reciprocal
#: to be made at once (:func:`_shared_reciprocals`).
EARLY = 6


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


_FRACTION_OPS = {
    ca.OP_ADD, ca.OP_SUB, ca.OP_MUL, ca.OP_DIV, ca.OP_NEG, ca.OP_TWICE, ca.OP_SQ, ca.OP_INV,
}  # fmt: skip


def _division_plan(steps: list[tuple], invariant: set[str]) -> set[str]:
    """The values :class:`_Fractions` divides out: a minimum vertex cut.

    A division (by a value that varies) starts a fraction; sums, products,
    quotients and ``if_else_zero``'s value carry it on; any other reader, or
    an output, needs the value, so some value on each path from a division
    to such a reader is divided out.  The fewest such values are a minimum
    cut between the divisions and those readers (unit capacity on each
    value, Edmonds-Karp: the flow is at most the number of divisions); of
    the minimum cuts, the one nearest the divisions (the fewest values kept
    as fractions).
    """
    arithmetic: dict[str, list[str]] = {}  # value -> its readers that carry a fraction on
    sinks: set[str] = set()
    sources: list[str] = []
    for name, op, names, _, fixed in steps:
        if name is None:
            sinks.update(names)
            continue
        if fixed:
            continue
        carried = set()
        if op in _FRACTION_OPS:
            carried = set(names)
        elif op == ca.OP_IF_ELSE_ZERO:
            carried = {names[1]}
        for n in names:
            if n in invariant:
                continue
            if n in carried:
                arithmetic.setdefault(n, []).append(name)
            else:
                sinks.add(n)
        if (op == ca.OP_DIV and names[1] not in invariant) or op == ca.OP_INV:
            sources.append(name)
    # residual capacities: ("in", v) -> ("out", v) is 1, the rest unbounded
    graph: dict[tuple, dict[tuple, float]] = {}

    def edge(a: tuple, b: tuple, capacity: float) -> None:
        graph.setdefault(a, {})[b] = graph.get(a, {}).get(b, 0) + capacity
        graph.setdefault(b, {}).setdefault(a, 0)

    seen, stack = set(), list(sources)
    while stack:
        v = stack.pop()
        if v in seen:
            continue
        seen.add(v)
        edge(("in", v), ("out", v), 1)
        if v in sinks:
            edge(("out", v), ("t",), math.inf)
        for w in arithmetic.get(v, ()):
            edge(("out", v), ("in", w), math.inf)
            stack.append(w)
    for v in sources:
        edge(("s",), ("in", v), math.inf)
    if ("t",) not in graph:
        return set()

    def reachable() -> dict[tuple, tuple | None]:
        parent = {("s",): None}
        queue = [("s",)]
        for a in queue:
            for b, capacity in graph[a].items():
                if capacity > 0 and b not in parent:
                    parent[b] = a
                    queue.append(b)
        return parent

    while ("t",) in (parent := reachable()):
        b = ("t",)
        while parent[b] is not None:  # every augmenting path carries 1 (a unit value on it)
            a = parent[b]
            graph[a][b] -= 1
            graph[b][a] += 1
            b = a
    return {v for v in seen if ("in", v) in parent and ("out", v) not in parent}


def _through(steps: list[tuple], invariant: set[str], cut: set[str]) -> set[str]:
    """The values whose every path to a reader that needs a value (a comparison,
    a square root, any other operation, an output) passes through a value of
    ``cut`` by sums, products and quotients: those may read a divided-out value
    as its numerator and denominator (no wait for its division) and add no
    division (:class:`_Fractions` with ``parts``)."""
    readers: dict[str, list[str]] = {}
    bad: set[str] = set()
    for name, op, names, _, fixed in steps:
        if name is None:
            bad.update(names)
            continue
        if fixed:
            continue
        for n in names:
            if n in invariant:
                continue
            if op in _FRACTION_OPS:
                readers.setdefault(n, []).append(name)
            else:
                bad.add(n)
    good: dict[str, bool] = {}
    order = [s[0] for s in steps if s[0] is not None and not s[4]]
    for name in reversed(order):  # readers come after what they read
        good[name] = name in cut or (
            name not in bad and all(good.get(r, False) for r in readers.get(name, ()))
        )
    return {n for n, g in good.items() if g}


class _Fractions:
    """Divisions deferred: a value kept as numerator / denominator while only
    sums, products, quotients and blends read it.

    ``a/b + c/d`` is ``(a*d + c*b) / (b*d)``, ``(a/b) / (c/d)`` is ``(a*d) /
    (b*c)``, a blend of two values blends their numerators and their
    denominators; the division is written only for the values of
    :func:`_division_plan` (the fewest that every comparison, square root,
    other operation and output needs), where they are computed.  The tire
    divides many times in chains (weights of weights of load-dependent
    ratios); the divider, whose throughput and latency bound it, then has
    fewer divisions to make, for a few more multiplications.  Each step adds
    a rounding or two (relative 1.1e-16 each); a denominator of more than
    ``cap`` factors (their magnitudes multiply) is divided out where it is
    made.  With ``parts``, the values of :func:`_through` read a divided-out
    value as its numerator and denominator: their divisions (there is one on
    each of their paths anyway) then do not wait for its division, the longest
    chain is shorter for a few more multiplications.
    """

    def __init__(
        self, steps, blends: _Blends, body: list, invariant: set, cap: int, parts: bool = False
    ) -> None:
        self.cut = _division_plan(steps, invariant)
        self.parts = _through(steps, invariant, self.cut) if parts else set()
        self.divided: dict[str, tuple[str, str, int]] = {}  # a divided-out value's parts
        self.invariant = invariant
        self.frac: dict[str, tuple[str, str, int, bool]] = {}  # num, den, factors, + 0.0
        self.choice: dict[str, tuple[str, str]] = {}  # if_else_zero of a deferred value
        self.blends, self.body, self.cap = blends, body, cap
        self.products: dict[tuple[str, str], str] = {}

    def value(self, name: str) -> None:
        """Write the value of ``name`` if it is deferred."""
        if name in self.frac:
            num, den, factors, zero = self.frac.pop(name)
            self.body.append(f"const double {name} = {num} / {den}{' + 0.0' * zero};")
            if not zero:
                self.divided[name] = (num, den, factors)
        elif name in self.choice:
            cond, a = self.choice.pop(name)
            self.value(a)
            self.body.append(f"const double {name} = {self.blends.test(cond)} ? {a} : 0.0;")

    def _operand(self, name: str, reader: str = "") -> tuple[str, str | None, int]:
        if name in self.frac:
            return self.frac[name][:3]
        self.value(name)
        if reader in self.parts and name in self.divided and self.divided[name][2] < self.cap:
            return self.divided[name]
        return name, None, 0

    def _product(self, name: str, a: str | None, b: str | None) -> str | None:
        """The name of a * b (one name per pair: equal denominators are seen as equal)."""
        if a is None or b is None:
            return a if b is None else b
        key = (a, b) if a <= b else (b, a)
        if key not in self.products:
            self.body.append(f"const double {name} = {a} * {b};")
            self.products[key] = name
        return self.products[key]

    def _keep(self, name: str, num: str, den: str | None, factors: int, zero=False) -> None:
        if den is None:
            self.body.append(f"const double {name} = {num}{' + 0.0' * zero};")
        elif name in self.cut or factors > self.cap:
            self.body.append(f"const double {name} = {num} / {den}{' + 0.0' * zero};")
            if not zero:
                self.divided[name] = (num, den, factors)
        else:
            self.frac[name] = (num, den, factors, zero)

    def defer(self, name: str, op: int, names: list[str]) -> bool:
        """Write ``name``'s step if it is a fraction's (True), else nothing (False)."""
        if op == ca.OP_IF_ELSE_ZERO and names[1] in self.frac:
            if name in self.cut:
                return False  # the value, then the blend, as without fractions
            self.choice[name] = (names[0], names[1])
            self.blends.choice[name] = (names[0], names[1])
            return True
        if op == ca.OP_ADD and self._select(name, names):
            return True
        if op not in _FRACTION_OPS:
            return False
        if not any(n in self.frac or (name in self.parts and n in self.divided) for n in names):
            if op == ca.OP_DIV and names[1] in self.invariant:
                return False  # a multiplication by the reciprocal made before the loop
            if op not in (ca.OP_DIV, ca.OP_INV) or name in self.cut:
                return False  # no fraction, or a division of plain values as it is
        (na, da, fa), *rest = (self._operand(n, name) for n in names)
        if op == ca.OP_INV:
            self._keep(name, da or "1.0", na, max(1, fa))
            return True
        if op in (ca.OP_NEG, ca.OP_TWICE, ca.OP_SQ):
            form = {ca.OP_NEG: "-{0}", ca.OP_TWICE: "{0} + {0}", ca.OP_SQ: "{0} * {0}"}[op]
            self.body.append(f"const double {name}_n = {form.format(na)};")
            if op == ca.OP_SQ:
                self._keep(name, f"{name}_n", self._product(f"{name}_d", da, da), 2 * fa)
            else:
                self._keep(name, f"{name}_n", da, fa)
            return True
        nb, db, fb = rest[0]
        if op == ca.OP_MUL:
            self.body.append(f"const double {name}_n = {na} * {nb};")
            self._keep(name, f"{name}_n", self._product(f"{name}_d", da, db), fa + fb)
        elif op == ca.OP_DIV and da is not None and da == db:  # (a/d) / (b/d) = a/b
            self._keep(name, na, nb, max(fb, 1))
        elif op == ca.OP_DIV:
            self.body.append(f"const double {name}_n = {na if db is None else f'{na} * {db}'};")
            self._keep(name, f"{name}_n", self._product(f"{name}_d", da, nb), fa + max(fb, 1))
        else:
            sym = "+" if op == ca.OP_ADD else "-"
            if da == db:
                num, den, factors = f"{na} {sym} {nb}", da, fa
            elif db is None:
                num, den, factors = f"{na} {sym} {nb} * {da}", da, fa
            elif da is None:
                num, den, factors = f"{na} * {db} {sym} {nb}", db, fb
            else:
                num = f"{na} * {db} {sym} {nb} * {da}"
                den, factors = self._product(f"{name}_d", da, db), fa + fb
            self.body.append(f"const double {name}_n = {num};")
            self._keep(name, f"{name}_n", den, factors)
        return True

    def _select(self, name: str, names: list[str]) -> bool:
        """``if_else(c, a, b)`` (``_Blends``) of a deferred value: blends of both parts."""
        choice = self.blends.choice
        if not (names[0] in choice and names[1] in choice):
            return False
        (c1, a), (c2, b) = choice[names[0]], choice[names[1]]
        if self.blends.negation.get(c1) == c2:
            c1, a, b = c2, b, a
        elif self.blends.negation.get(c2) != c1:
            return False
        if a not in self.frac and b not in self.frac:
            return False
        test = self.blends.test(c1)
        (na, da, fa), (nb, db, fb) = self._operand(a), self._operand(b)
        self.body.append(f"const double {name}_n = {test} ? {na} : {nb};")
        self.body.append(f"const double {name}_d = {test} ? {da or '1.0'} : {db or '1.0'};")
        self._keep(name, f"{name}_n", f"{name}_d", max(fa, fb, 1), zero=True)
        return True


_LINE = re.compile(r"^const double (\w+) = (.*);$")
_QUOTIENT = re.compile(r"^(\w+|1\.0) / ([A-Za-z_]\w*)( \+ 0\.0)?$")
_PRODUCT = re.compile(r"^([A-Za-z_]\w*) \* ([A-Za-z_]\w*)$")
_NAME = re.compile(r"\b[A-Za-z_]\w*\b")
#: Cycles of a division and of a square root (AVX2 on current x86-64: about 13 and
#: 20), and of any other line (3 for each multiplication and addition level, 2 for a
#: blend): the estimate of when each value of the loop body is known.
_LATENCY = {"/": 13, "sqrt(": 20}


def _latency(expr: str) -> int:
    for token, cycles in _LATENCY.items():
        if token in expr:
            return cycles
    if "?" in expr:
        return 2
    return 3 * ((" * " in expr) + (" + " in expr or " - " in expr)) or 1


def _shared_reciprocals(body: list[str], early: int = EARLY) -> list[str]:
    """The body's quotients as multiplications by shared reciprocals where that
    saves a division or takes one off the longest chain.

    Each quotient ``n / d`` (a line of its own) has a denominator that is a
    product of factors (``a * b`` lines followed through: the denominators of
    :class:`_Fractions`).  Where each factor is the whole denominator of
    another quotient, ``n / d`` is ``n`` times the product of their
    reciprocals, no division of its own (the square roots' arguments of the
    combined characteristic, over the squared normalizing factors).  A
    denominator is inverted (``1.0 / d`` right after ``d``) where more than
    one quotient needs its reciprocal that way, or where it is known at least
    ``early`` cycles before a numerator it divides (by the estimate of
    :data:`_LATENCY`): its division then runs beside the numerator's chain
    instead of after it, the loop being bound by its longest chain as much
    as by its divisions.  Each rewritten quotient is within a few roundings
    of the division (relative 1.1e-16 each); the other divisions stay.
    """
    defined: dict[str, int] = {}
    exprs: list[tuple[str | None, str]] = []
    known: dict[str, int] = {}
    quotients = []  # (line, numerator, denominator, + 0.0)
    for k, line in enumerate(body):
        m = _LINE.match(line)
        name, expr = m.groups() if m else (None, line)
        exprs.append((name, expr))
        if name is None:
            continue
        defined[name] = k
        reads = [known[n] for n in _NAME.findall(expr) if n in known]
        known[name] = max(reads, default=0) + _latency(expr)
        q = _QUOTIENT.match(expr)
        if q:
            quotients.append((k, q.group(1), q.group(2), bool(q.group(3))))

    def factors(name: str) -> tuple[str, ...]:
        p = _PRODUCT.match(exprs[defined[name]][1]) if name in defined else None
        return factors(p.group(1)) + factors(p.group(2)) if p else (name,)

    whole = {d for _, _, d, _ in quotients}
    monomial = {d: tuple(sorted(factors(d))) for d in whole}
    through = {d for d in whole if len(monomial[d]) > 1 and set(monomial[d]) <= whole - {d}}
    users: dict[str, int] = {}
    for _, num, d, _ in quotients:
        soon = num != "1.0" and known.get(d, 0) + early <= known.get(num, 0)
        for f in monomial[d] if d in through else (d,):
            users[f] = users.get(f, 0) + (2 if soon else 1)
    after: dict[int, list[str]] = {}  # line -> the lines that follow it
    inverse: dict[str, str] = {}

    def put(name: str, expr: str, reads: list[str]) -> str:
        at = max((defined.get(n, -1) for n in reads), default=-1)  # after its last input
        after.setdefault(at, []).append(f"const double {name} = {expr};")
        defined[name] = at
        return name

    for d in sorted(users, key=lambda d: defined.get(d, -1)):
        if users[d] > 1:
            inverse[d] = put(f"r_{d}", f"1.0 / {d}", [d])
    products: dict[tuple[str, ...], str] = {}

    def product(mono: tuple[str, ...]) -> str:
        """The name of the product of the reciprocals of ``mono``'s factors."""
        if len(mono) == 1:
            return inverse[mono[0]]
        if mono not in products:
            half = mono[::2]
            if len(mono) % 2 == 0 and mono[1::2] == half:  # a square
                a = b = product(half)
            else:
                a, b = product(mono[:-1]), inverse[mono[-1]]
            products[mono] = put(f"rp{len(products)}_{mono[0]}", f"{a} * {b}", [a, b])
        return products[mono]

    out = list(body)
    for k, num, den, zero in quotients:
        if den in through:
            r = product(monomial[den])
        elif den in inverse:
            r = inverse[den]
        else:
            continue  # its division as it is
        value = r if num == "1.0" else f"{num} * {r}"
        out[k] = f"const double {exprs[k][0]} = {value}{' + 0.0' * zero};"
    return [
        *after.get(-1, []),
        *(x for k, line in enumerate(out) for x in (line, *after.get(k, []))),
    ]


_OPERAND = r"([A-Za-z_]\w*|-?\d[\w.+-]*)"
_BINARY = re.compile(rf"^{_OPERAND} ([*+-]) {_OPERAND}$")
_UNARY = re.compile(r"^(-?)([A-Za-z_]\w*)$")


def _affine(before: list[str], body: list[str]) -> tuple[list[str], list[str]]:
    """``before`` and ``body`` with each chain of sums and products of one varying
    value ``x`` and loop-invariant ones written as ``a + b * x``, ``a`` and ``b``
    computed before the loop.

    The load-dependent characteristic values are such chains of the load ratio
    (``k * (y1 + (y2 - y1) * (Fz/FzN - 1))``: four operations a value, and two
    of them on the body's longest chain), and so are their sums; each is one
    multiplication and one addition.  A value of the chain is written where a
    line that is no such step reads it (as it was, where it is one step from
    ``x``).  The values are within a few roundings of the steps' (the same
    sums, in another order).
    """
    invariant = {m.group(1) for m in map(_LINE.match, before) if m}
    before = list(before)
    made: dict[str, str] = {}

    def constant(expr: str) -> str:
        if expr not in made:
            made[expr] = f"aff{len(made)}"
            before.append(f"const double {made[expr]} = {expr};")
        return made[expr]

    def fixed(a: str) -> bool:
        return a in invariant or a[0].isdigit() or a[0] == "-"

    def plus(a: str | None, b: str | None, sign: str = "+") -> str | None:
        if b is None:
            return a
        if a is None:
            return b if sign == "+" else constant(f"-({b})")
        return constant(f"{a} {sign} {b}")

    def times(a: str | None, c: str) -> str | None:
        return None if a is None else (c if a == "1.0" else constant(f"{a} * {c}"))

    chains: dict[str, tuple] = {}  # name -> (x, a or None, b, steps, expression)
    out: list[str] = []
    written: set[str] = set()

    def of(a: str) -> tuple:
        return chains.get(a, (a, None, "1.0", 0, None))

    def write(name: str) -> None:
        if name not in chains or name in written:
            return
        written.add(name)
        x, a, b, steps, expr = chains[name]
        if steps > 1 and not _NAME.fullmatch(expr):  # (a copy stays one)
            term = x if b == "1.0" else f"{b} * {x}"
            expr = term if a is None else f"{a} + {term}"
        for n in _NAME.findall(expr):
            if n != name:
                write(n)
        out.append(f"const double {name} = {expr};")

    for line in body:
        m = _LINE.match(line)
        name, expr = m.groups() if m else (None, line)
        chain = None
        binary, unary = _BINARY.match(expr), _UNARY.match(expr)
        if name is not None and binary:
            u, op, v = binary.groups()
            if fixed(u) and not fixed(v) and op != "-":
                u, v = v, u  # c * x, c + x
            (x, a, b, n, _), (y, c, d, k, _) = of(u), of(v)
            if op == "*" and fixed(v) and not fixed(u):
                chain = (x, times(a, v), times(b, v), n + 1)
            elif op in "+-" and fixed(v) and not fixed(u):
                chain = (x, plus(a, v, op), b, n + 1)
            elif op == "-" and fixed(u) and not fixed(v):
                chain = (y, plus(u, c, "-"), constant(f"-({d})"), k + 1)
            elif op in "+-" and not fixed(u) and not fixed(v) and x == y and max(n, k) > 0:
                chain = (x, plus(a, c, op), constant(f"{b} {op} {d}"), max(n, k) + 1)
        elif name is not None and unary and not fixed(unary.group(2)):
            x, a, b, n, _ = of(unary.group(2))
            if unary.group(1):
                chain = (x, None if a is None else constant(f"-({a})"), constant(f"-({b})"), n + 1)
            else:
                chain = (x, a, b, n)
        if chain is not None:
            chains[name] = (*chain, expr)
            continue
        for n in _NAME.findall(expr):
            write(n)
        out.append(line)
    return before, out


def _body(
    kernel: ca.Function, layout: SoaLayout, reciprocals: bool
) -> tuple[list[str], list[str]]:
    """C lines before the loop (loop-invariant) and of the loop body.

    With ``reciprocals``, the divisions in the loop by one denominator share
    its reciprocal (computed once per point), and a loop-invariant
    denominator is inverted once before the loop: a multiplication in
    place of a division, one more rounding (relative 1.1e-16) each; the
    divisions are deferred (:class:`_Fractions`, at most :data:`FRACTIONS`
    factors a denominator) and the quotients left share reciprocals
    (:func:`_shared_reciprocals`), and chains of one varying value with
    loop-invariant ones are ``a + b * x`` (:func:`_affine`).  Without, every
    division and step as CasADi makes it.
    """
    before, body = _lines(
        _steps(kernel, layout),
        lambda o, value: f"out{o}[i] = {value};",
        range(len(layout.outputs)),
        reciprocals,
        FRACTIONS if reciprocals else 0,
    )
    if not reciprocals:
        return before, body
    return _affine(before, _shared_reciprocals(body, EARLY))


def straight_lines(
    kernel: ca.Function,
    read,
    write,
    outputs,
    *,
    reciprocals: bool = True,
    prefix: str = "",
    given: dict | None = None,
    fractions: int = 0,
    parts: bool = False,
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
    ``reciprocals``, shared reciprocals.  ``fractions`` > 0 defers the
    divisions (:class:`_Fractions`; the number is the most factors a
    deferred denominator may have); ``parts`` lets the divisions after a
    divided-out value read its numerator and denominator (:class:`_Fractions`).
    """
    steps = _instruction_steps(kernel, read, lambda k, j: (k, j), given)
    if prefix:
        steps = [_renamed(step, prefix) for step in steps]
    return _lines(steps, write, list(outputs), reciprocals, fractions, parts)


def _renamed(step: tuple, prefix: str) -> tuple:
    def sub(text: str) -> str:
        return re.sub(r"\bv(\d+)\b", rf"{prefix}v\1", text)

    name, op, names, expr, fixed = step
    if name is None:
        return (None, op, [sub(n) for n in names], expr, fixed)
    return (sub(name), op, [sub(n) for n in names], sub(expr), fixed)


def _lines(
    steps: list[tuple], write, outputs, reciprocals: bool, fractions: int = 0, parts: bool = False
) -> tuple[list[str], list[str]]:
    """Lines of :func:`_body` from the steps; ``write(key, value)`` stores an output."""
    invariant = {s[0] for s in steps if s[0] is not None and s[4]}
    uses: dict[str, int] = {}
    for name, op, names, _, fixed in steps:
        if name is not None and op == ca.OP_DIV and not fixed:
            uses[names[1]] = uses.get(names[1], 0) + 1
    shared = {d for d, count in uses.items() if reciprocals and (count > 1 or d in invariant)}
    before, body, written, inverted = [], [], set(), set()
    blends = _Blends()
    deferred = _Fractions(steps, blends, body, invariant, fractions, parts) if fractions else None
    for step in steps:
        if step[0] is None:
            if deferred is not None:
                deferred.value(step[2][0])
            body.append(write(step[1], step[2][0]))
            written.add(step[1])
            continue
        name, op, names, expr, fixed = step
        if deferred is not None and not fixed:
            if deferred.defer(name, op, names):
                continue
            for n in names:
                deferred.value(n)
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


_FACTOR = r"(?:[A-Za-z_]\w*|\d[\d.]*(?:e[+-]?\d+)?)"
_ARITHMETIC = re.compile(rf"^-?{_FACTOR}(?: [*/+-] {_FACTOR})*$")


def _power_of_two(text: str) -> float | None:
    try:
        x = float(text)
    except ValueError:
        return None
    return x if x > 0 and math.isfinite(x) and math.frexp(x)[0] == 0.5 else None


def scaled_lines(before: list[str], body: list[str]) -> list[str]:
    """``body`` with its multiplications by powers of two carried as exact scales.

    The tire doubles and halves its values (``0.5 * (2 * x)``, ``2 / d`` then
    ``0.5 * ...``); a value is kept as a base times a power of two through
    products, quotients and sums of terms, and multiplied out once where
    another line (a comparison, a blend, a square root, an output) reads it.
    Scaling by a power of two is exact (away from overflow and underflow), so
    the values are those of the lines as written, bit for bit (where the
    compiler contracts a product and a sum into one FMA, the contractions
    may differ: the lane kernel's Heun steps were the same bit for bit at
    200 perturbed states of the benchmark); only the multiplications that
    cancel are not made.
    """
    const: dict[str, float] = {}
    for line in before:
        m = _LINE.match(line)
        if m and (c := _power_of_two(m.group(2))) is not None:
            const[m.group(1)] = c
    scaled: dict[str, tuple[str, float]] = {}  # name -> (base expression name, scale)
    made: set[str] = set()
    out: list[str] = []

    def need(name: str) -> None:
        """Write ``name``'s value (its base times its scale) if it is scaled."""
        if name in scaled and name not in made:
            base, s = scaled[name]
            made.add(name)
            value = base if s == 1.0 else f"{base} * {_literal(s)}"
            out.append(f"const double {name} = {value};")

    def factor(token: str) -> tuple[str | None, float]:
        if token in const:
            return None, const[token]
        if (c := _power_of_two(token)) is not None:
            return None, c
        if token in scaled:
            return scaled[token]
        return token, 1.0

    for line in body:
        m = _LINE.match(line)
        expr = m.group(2) if m else ""
        if not m or not _ARITHMETIC.match(expr):
            for n in _NAME.findall(line.split(" = ", 1)[-1] if m else line):
                need(n)
            out.append(line)
            continue
        name = m.group(1)
        neg = expr.startswith("-")
        tokens = (expr[1:] if neg else expr).split(" ")
        terms: list[tuple[str, list[tuple[str, str]], float]] = []  # sign, [(op, base)], scale
        for k in range(0, len(tokens), 2):
            op = tokens[k - 1] if k else "*"
            if op in "+-" and k:
                terms.append((op, [], 1.0))
                op = "*"
            elif not terms:
                terms.append(("+", [], 1.0))
            base, s = factor(tokens[k])
            tsign, tfactors, ts = terms[-1]
            if base is not None:
                tfactors.append((op, base))
            ts = ts * s if op == "*" else ts / s
            terms[-1] = (tsign, tfactors, ts)
        if neg:
            terms[0] = ("-", *terms[0][1:])
        counts: dict[float, int] = {}
        for _, _, ts in terms:
            counts[ts] = counts.get(ts, 0) + 1
        scale = max(counts, key=lambda s: (counts[s], s == terms[0][2]))
        parts = []
        for k, (tsign, tfactors, ts) in enumerate(terms):
            text = ""
            for j, (op, base) in enumerate(tfactors):
                text = base if j == 0 and op == "*" else f"{text or '1.0'} {op} {base}"
            ratio = ts / scale
            if not text:
                text = _literal(ratio)
            elif ratio != 1.0:
                text = f"{text} * {_literal(ratio)}"
            parts.append(text if k == 0 and tsign == "+" else f"{'-' if k == 0 else tsign} {text}")
        value = (
            " ".join(parts).replace("- ", "-", 1) if parts[0].startswith("- ") else " ".join(parts)
        )
        plain = _NAME.fullmatch(value) or _power_of_two(value) is not None
        if scale == 1.0 and not plain:
            out.append(f"const double {name} = {value};")
        elif plain and _power_of_two(value) is not None:
            const[name] = _power_of_two(value) * scale
        elif plain:
            scaled[name] = (value, scale)
        else:
            out.append(f"const double {name}_b = {value};")
            scaled[name] = (f"{name}_b", scale)
    return out


def paired_quotients(body: list[str]) -> list[str]:
    """``body`` with each pair of quotients ``x = a / b`` and ``y = b / a`` made by
    one division: ``r = 1.0 / (a * b)``, ``x = (a * a) * r``, ``y = (b * b) * r``
    (a few roundings of relative 1.1e-16 each)."""
    where: dict[tuple[str, str], int] = {}
    pairs: dict[int, int] = {}
    for k, line in enumerate(body):
        m = _LINE.match(line)
        q = _QUOTIENT.match(m.group(2)) if m else None
        if q and not q.group(3) and q.group(1) != "1.0":
            a, b = q.group(1), q.group(2)
            if (b, a) in where and where[(b, a)] not in pairs:
                pairs[where.pop((b, a))] = k
            else:
                where[(a, b)] = k
    out: list[list[str]] = [[line] for line in body]
    for first, second in pairs.items():
        x, expr = _LINE.match(body[first]).groups()
        a, b = expr.split(" / ")
        y = _LINE.match(body[second]).group(1)
        out[first] = [
            f"const double {x}_p = {a} * {b};",
            f"const double {x}_r = 1.0 / {x}_p;",
            f"const double {x} = ({a} * {a}) * {x}_r;",
        ]
        out[second] = [f"const double {y} = ({b} * {b}) * {x}_r;"]
    return [line for lines in out for line in lines]
