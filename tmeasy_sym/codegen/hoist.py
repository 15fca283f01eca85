"""Work on fixed values done once: a Function split into ``prepare`` and ``prepared``.

A real-time loop calls its step with the same parameters (the tire and car
values, the slope, the step size) a hundred thousand times.  Whatever the
step computes from those alone (sin(alpha), quotients of tire values, the
reciprocals of the values it divides by) is the same at every step.
:func:`hoist` rewrites an SX Function ``F(inputs)`` into

- ``NAME_prepare(fixed inputs) -> q``, called once (and again whenever a
  fixed value changes), and
- ``NAME_prepared(other inputs, q) -> outputs``, called at every step,

such that ``NAME_prepared(other, NAME_prepare(fixed))`` is ``F(other, fixed)``
to round-off.  Two rewrites, in this order:

1. **Reciprocals.**  A division ``a/b`` whose divisor ``b`` depends on fixed
   inputs only becomes ``a*r`` with ``r = 1/b`` computed in ``prepare``
   (a constant divisor too: its reciprocal is an entry of q).  A
   division costs about 15 cycles of latency where a multiplication costs 4;
   the quarter car's step divides 53 times, 20 of them by fixed values.
   ``a*(1/b)`` can differ from ``a/b`` in the last bit: this is the rounding
   of ``-freciprocal-math``, done in the expression graph rather than by the
   compiler, so that CasADi's virtual machine and the compiled C evaluate the
   same operations.
2. **Fixed subexpressions** (:func:`casadi.extract_parametric`): every other
   maximal subexpression of fixed inputs alone (sin(alpha), products of tire
   values) becomes an entry of q.
3. **Shared divisors.**  Divisions of ``prepared`` by one varying value
   (the quarter car's step divides nine times by one slip denominator) share
   one division: a/b and c/b become 0.5*(a*r) and 0.5*(c*r) with r = 2/b.
   The quarter car's step then divides 12 times per call instead of 53.

q holds the fixed inputs themselves first (``prepared`` still reads some of
them directly), then the extracted subexpressions, then the reciprocals.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import accumulate

import casadi as ca

from ..errors import ParameterError


@dataclass(frozen=True, slots=True)
class Hoisted:
    """The two halves of a hoisted Function (:func:`hoist`).

    Attributes
    ----------
    prepare : casadi.Function
        ``(fixed inputs) -> q``.
    prepared : casadi.Function
        ``(other inputs, q) -> outputs`` of the original Function.
    size : int
        Number of entries of q.
    """

    prepare: ca.Function
    prepared: ca.Function
    size: int


def _rebuild(F: ca.Function, symbols: list, rule) -> list:
    """F's outputs rebuilt from its algorithm, each operation through ``rule``.

    ``rule(op, args, producers, k)`` returns the SX value of the operation
    ``op`` (instruction ``k``) on ``args``; ``producers`` are the indices of
    the instructions that wrote the operands (the same value has the same
    producer, a register reused does not).
    """
    work, producer = {}, {}
    outputs = [ca.SX.zeros(F.sparsity_out(i)) for i in range(F.n_out())]
    for k in range(F.n_instructions()):
        op, out, ins = F.instruction_id(k), F.instruction_output(k), F.instruction_input(k)
        if op == ca.OP_OUTPUT:
            outputs[out[0]].nz[out[1]] = work[ins[0]]
            continue
        if op == ca.OP_INPUT:
            work[out[0]] = symbols[ins[0]][ins[1]]
        elif op == ca.OP_CONST:
            work[out[0]] = ca.SX(F.instruction_constant(k))
        else:
            ins = [j for j in ins if j >= 0]
            if len(ins) > 2:
                raise ParameterError("F", F.name(), f"operation {op} has {len(ins)} operands")
            # operands are read before the result overwrites a register they share
            work[out[0]] = rule(op, [work[j] for j in ins], [producer[j] for j in ins], k)
        producer[out[0]] = k
    return outputs


def _operation(op: int, args: list) -> ca.SX:
    return ca.SX.binary(op, *args) if len(args) == 2 else ca.SX.unary(op, *args)


def _reciprocal_form(F: ca.Function, symbols: list, fixed: set[int]):
    """F's outputs with divisions by fixed values replaced (rewrite 1).

    Returns ``(outputs, reciprocals)``: ``reciprocals`` is a list of
    ``(symbol, expression)``, the expression in the fixed inputs only.
    """
    varying = {}  # by instruction: does its value depend on a non-fixed input?
    reciprocals: list[tuple[ca.SX, ca.SX]] = []
    for k in range(F.n_instructions()):
        op = F.instruction_id(k)
        if op in (ca.OP_INPUT, ca.OP_CONST):
            varying[k] = op == ca.OP_INPUT and F.instruction_input(k)[0] not in fixed

    def rule(op, args, producers, k):
        flags = [varying[p] for p in producers]
        varying[k] = any(flags)
        if op == ca.OP_DIV and not flags[1]:
            return args[0] * _reciprocal(args[1], reciprocals)
        return _operation(op, args)

    return _rebuild(F, symbols, rule), reciprocals


def _shared_divisors(F: ca.Function) -> ca.Function:
    """F with one division per divisor used more than once (rewrite 3).

    a/b and c/b become 0.5*(a*r) and 0.5*(c*r) with r = 2/b computed once:
    exactly a*(1/b), since the factors 2 and 0.5 scale without rounding
    (CasADi folds a*(1/b) back into a/b, but not a*(2/b)).
    """
    symbols = [ca.SX.sym(n, F.sparsity_in(i)) for i, n in enumerate(F.name_in())]
    uses: dict[int, int] = {}

    def count(op, args, producers, k):
        if op == ca.OP_DIV:
            uses[producers[1]] = uses.get(producers[1], 0) + 1
        return _operation(op, args)

    _rebuild(F, symbols, count)
    twice: dict[int, ca.SX] = {}

    def share(op, args, producers, k):
        if op != ca.OP_DIV or uses[producers[1]] < 2:
            return _operation(op, args)
        if producers[1] not in twice:
            twice[producers[1]] = ca.SX.binary(ca.OP_DIV, ca.SX(2.0), args[1])
        return 0.5 * (args[0] * twice[producers[1]])

    outputs = _rebuild(F, symbols, share)
    return ca.Function(F.name(), symbols, outputs, F.name_in(), F.name_out(), {"cse": True})


def _reciprocal(b: ca.SX, reciprocals: list) -> ca.SX:
    """1/b as a new symbol recorded in ``reciprocals``.

    A symbol, not the expression 1/b: CasADi folds a*(1/b) back into a/b,
    and a*c into a/(1/c) for a constant c whose reciprocal is an integer.
    Earlier reciprocal symbols inside b are replaced by their expressions,
    so that every recorded expression is in the fixed inputs alone.
    """
    value = 1 / b
    if reciprocals:
        names = ca.vertcat(*(s for s, _ in reciprocals))
        value = ca.substitute(value, names, ca.vertcat(*(e for _, e in reciprocals)))
    symbol = ca.SX.sym(f"r{len(reciprocals)}")
    reciprocals.append((symbol, value))
    return symbol


def hoist(F: ca.Function, fixed: tuple[str, ...], name: str | None = None) -> Hoisted:
    """Split ``F`` into ``NAME_prepare`` and ``NAME_prepared`` (module docstring).

    Parameters
    ----------
    F : casadi.Function
        An SX Function (or one that expands to SX) with dense vector inputs.
    fixed : tuple of str
        Names of the inputs that stay fixed over many calls (parameters).
    name : str, optional
        Base name of the two Functions; ``F.name()`` by default.
    """
    name = name or F.name()
    unknown = [n for n in fixed if n not in F.name_in()]
    if unknown:
        raise ParameterError("fixed", unknown, f"must name inputs of {F.name()}: {F.name_in()}")
    F = F if F.is_a("SXFunction") else F.expand()
    symbols = [ca.SX.sym(n, F.sparsity_in(i)) for i, n in enumerate(F.name_in())]
    index = {F.index_in(n) for n in fixed}
    outputs, reciprocals = _reciprocal_form(F, symbols, index)
    raw = ca.vertcat(*(ca.vec(symbols[i]) for i in sorted(index)))
    nonzeros = ca.vertcat(*(o.nz[:] for o in outputs))
    exprs, extracted, values = ca.extract_parametric(nonzeros, raw)
    q_symbols = ca.vertcat(*extracted, *(s for s, _ in reciprocals))
    q_values = ca.vertcat(*values, *(e for _, e in reciprocals))
    q = ca.SX.sym("q", raw.numel() + q_symbols.numel())
    head, tail = q[: raw.numel()], q[raw.numel() :]
    # Nothing extracted, or no fixed value read directly: an empty part of q
    # (CasADi's substitute wants matching shapes, and 0 x 1 is not 1 x 0).
    if q_symbols.numel():
        exprs = ca.substitute(exprs, q_symbols, tail)
    if raw.numel():
        exprs = ca.substitute(exprs, raw, head)
    parts = ca.vertsplit(exprs, [0, *accumulate(o.nnz() for o in outputs)])
    outs = [ca.SX(o.sparsity(), p) for o, p in zip(outputs, parts, strict=True)]
    others = [i for i in range(F.n_in()) if i not in index]
    prepare = ca.Function(
        f"{name}_prepare",
        [symbols[i] for i in sorted(index)],
        [ca.vertcat(raw, q_values)],
        [F.name_in(i) for i in sorted(index)],
        ["q"],
        {"cse": True},
    )
    prepared = ca.Function(
        f"{name}_prepared",
        [*(symbols[i] for i in others), q],
        outs,
        [*(F.name_in(i) for i in others), "q"],
        F.name_out(),
        {"cse": True},
    )
    return Hoisted(prepare, _shared_divisors(prepared), q.numel())
