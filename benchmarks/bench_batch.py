"""Benchmark: batched tire evaluations per second (tm.steady_forces, tm.tire_forces).

Baseline: a Python loop of single calls of the CasADi Function (over the
physical slips for the steady-state forces; what a fitting loop does
without batching), on fewer points and scaled to a rate.  Contenders through
the public calls (input checks included), one process, one run:
``Function.map`` serial and with 2 threads, the C loop of single calls of
CasADi's generated function (``backend="c-calls"``, the kernel before issue
29) and the vectorized straight-line C loop (``backend="c"``,
:mod:`tmeasy_sym.codegen.soa`), each on 1 and 2 threads.  Each rate is the
best of k calls (k = 5, 2 with ``--quick``; three times as many for the
compiled rows); the ratio is against the loop.

Targets (issue 29): on one thread, the vectorized kernel at >= 150 M/s for
the paper tire's steady forces (physical slips), >= 80 M/s for the hmmwv
tire's, >= 50 M/s for the dynamic hmmwv tire; two threads >= 1.7x one; and
>= 2x a JAX ``jit(vmap)`` float64 transcription of the same Function (the
steady forces, one thread: every thread of the process pinned to one CPU
while it runs, as XLA's runtime spreads a call over the cores whatever its
flags say; a row when jax is installed, a line saying so when not).  The
transcription walks the Function's instructions (:func:`jax_transcription`),
so it computes what the kernel computes.

Run: ``python benchmarks/bench_batch.py`` (``--quick``: fewer points;
``--only-c``: no loop, map or JAX rows; ``--clock cpu``: the one-thread rows
timed by this process's CPU time, for a machine shared with other work).
The load of the machine (``os.getloadavg``) is printed with the table: on a
loaded machine the figures (the thread rows above all) are indicative only.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import time
from pathlib import Path

import casadi as ca
import numpy as np
from table import print_table, row

import tmeasy_sym as tm
from tmeasy_sym.codegen.generate import find_compiler
from tmeasy_sym.model.batch import physical_steady_force_function
from tmeasy_sym.model.functions import tire_function, tire_vector

#: One-thread targets of the vectorized kernel [1/s] by case.
TARGETS = {
    "steady forces, paper": 150e6,
    "steady forces, hmmwv": 80e6,
    "dynamic tire, hmmwv": 50e6,
}
THREAD_GAIN = 1.7
JAX_GAIN = 2.0
#: Repetitions and points of the loop, the maps and the C loops (full run).
SIZES = (5, 10_000, 200_000, 1_000_000)
#: The compiled rows repeat this many times more: their calls take milliseconds, and
#: on two threads a call needs both cores (the dynamic tire's two-thread row, the best
#: of 5 calls, was 1.63x to 1.98x one thread in two runs minutes apart on an idle host).
COMPILED_REPEATS = 3


def steady_points(tire, n: int) -> list[np.ndarray]:
    rng = np.random.default_rng(1)
    return [rng.normal(0, 0.3, n), rng.normal(0, 0.3, n), rng.uniform(0.2, 2, n) * tire.FzN]


def tire_points(tire, n: int) -> list[np.ndarray]:
    rng = np.random.default_rng(2)
    return [
        rng.normal(0, 8, n),
        rng.normal(0, 1, n),
        rng.normal(0, 25, n),
        rng.uniform(0.2, 2, n) * tire.FzN,
        rng.normal(0, 2e-3, n),
        rng.normal(0, 2e-3, n),
        np.full(n, 0.45),
    ]


#: The clock of the one-thread rows: wall time, or with ``--clock cpu`` this
#: process's CPU time (what a loaded machine's waits for a core leave out).
CLOCK = {"clock": time.perf_counter}


def rate(k: int, n: int, fn, threads: int = 1) -> float:
    """Evaluations per second: n over the fastest of k calls of ``fn`` (wall time
    for more than one thread)."""
    clock = CLOCK["clock"] if threads == 1 else time.perf_counter
    best = np.inf
    for _ in range(k):
        start = clock()
        fn()
        best = min(best, clock() - start)
    return n / best


def loop_rate(F, points, p, n: int) -> float:
    """Single calls of ``F`` from Python, one per point (the baseline)."""
    clock = CLOCK["clock"]
    start = clock()
    for i in range(n):
        F(*(a[i] for a in points), p)
    return n / (clock() - start)


def jax_transcription(F: ca.Function):
    """``F`` (SX, scalar inputs but the last, a shared vector) as a JAX function of
    its inputs, one ``jnp`` operation per instruction; None without jax."""
    try:
        import jax
        import jax.numpy as jnp
    except ImportError:
        return None
    jax.config.update("jax_enable_x64", True)
    unary = {
        ca.OP_ASSIGN: lambda x: x,
        ca.OP_NEG: jnp.negative,
        ca.OP_SQRT: jnp.sqrt,
        ca.OP_SQ: jnp.square,
        ca.OP_TWICE: lambda x: x + x,
        ca.OP_FABS: jnp.abs,
        ca.OP_NOT: lambda x: jnp.where(x == 0, 1.0, 0.0),
        ca.OP_INV: lambda x: 1.0 / x,
        ca.OP_EXP: jnp.exp,
        ca.OP_LOG: jnp.log,
        ca.OP_SIGN: jnp.sign,
    }
    binary = {
        ca.OP_ADD: jnp.add,
        ca.OP_SUB: jnp.subtract,
        ca.OP_MUL: jnp.multiply,
        ca.OP_DIV: jnp.divide,
        ca.OP_FMIN: jnp.fmin,
        ca.OP_FMAX: jnp.fmax,
        ca.OP_LE: lambda x, y: jnp.where(x <= y, 1.0, 0.0),
        ca.OP_LT: lambda x, y: jnp.where(x < y, 1.0, 0.0),
        ca.OP_IF_ELSE_ZERO: lambda c, y: jnp.where(c != 0, y, 0.0),
        ca.OP_POW: jnp.power,
        ca.OP_CONSTPOW: jnp.power,
    }
    program = [
        (F.instruction_id(k), F.instruction_input(k), F.instruction_output(k), k)
        for k in range(F.n_instructions())
    ]

    def point(*args):
        work, outs = {}, [None] * F.n_out()
        for op, ins, res, k in program:
            if op == ca.OP_INPUT:
                a = args[ins[0]]
                work[res[0]] = a[ins[1]] if a.ndim else a
            elif op == ca.OP_OUTPUT:
                outs[res[0]] = work[ins[0]]
            elif op == ca.OP_CONST:
                work[res[0]] = F.instruction_constant(k)
            elif op in unary:
                work[res[0]] = unary[op](work[ins[0]])
            else:
                work[res[0]] = binary[op](work[ins[0]], work[ins[1]])
        return tuple(outs)

    batched = jax.vmap(point, in_axes=(*([0] * (F.n_in() - 1)), None))
    return jax.jit(batched)


@contextlib.contextmanager
def one_cpu():
    """Every thread of this process on one CPU (Linux), restored after; yields
    whether it could be done."""
    tasks = Path("/proc/self/task")
    if not (hasattr(os, "sched_setaffinity") and tasks.is_dir()):
        yield False
        return
    before = os.sched_getaffinity(0)
    cpu = {min(before)}

    def pin(mask) -> None:
        for tid in tasks.iterdir():
            with contextlib.suppress(OSError):  # a thread that has ended
                os.sched_setaffinity(int(tid.name), mask)

    pin(cpu)
    try:
        yield True
    finally:
        pin(before)


def jax_row(name, F, points, p, c_rate, k: int) -> dict | None:
    """The JAX jit(vmap) rate of ``F`` on one thread, and the kernel's gain over it."""
    os.environ.setdefault(
        "XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"
    )
    f = jax_transcription(F)
    if f is None:
        print("[batch: jax is not installed: no JAX jit(vmap) row]")
        return None
    import jax

    # XLA's CPU runtime (jax 0.10) runs a call on several threads whatever
    # XLA_FLAGS say (CPU time 1.95x the wall time here): every thread of the
    # process on one CPU holds it to one core.
    with one_cpu() as pinned:
        args = [jax.device_put(a) for a in points] + [jax.device_put(p)]
        jax.block_until_ready(f(*args))
        value = rate(k, points[0].size, lambda: jax.block_until_ready(f(*args)))
    if not pinned:
        print("[batch: cannot pin the process to one CPU: the JAX row may use more cores]")
    target = f">= {JAX_GAIN:g}x JAX"
    label = f"{name}: JAX jit(vmap) float64 (ratio: C vectorized/JAX)"
    return row(label, value, "1/s", value, c_rate / value, target, c_rate / value >= JAX_GAIN)


def case_rows(name, F, call, points_of, tire, quick: bool, only_c: bool) -> list[dict]:
    k, n_loop, n_map, n_c = (2, 2_000, 50_000, 200_000) if quick else SIZES
    if only_c:
        base = None
        rows = []
    else:
        base = loop_rate(F, points_of(tire, n_loop), tire_vector(tire), n_loop)
        rows = [row(f"{name}: Python loop of single calls", base, "1/s", base, 1.0)]
    contenders = [] if only_c else [("map", "Function.map, serial", 1, n_map)]
    contenders += [] if only_c else [("thread", "Function.map, 2 threads", 2, n_map)]
    if find_compiler() is None:
        print(f"[batch: no C compiler, {name}: the compiled rows are skipped]")
    else:
        contenders += [("c-calls", "C, one call per point, 1 thread", 1, n_c)]
        contenders += [("c-calls", "C, one call per point, 2 threads", 2, n_c)]
        contenders += [("c", "C vectorized, 1 thread", 1, n_c)]
        contenders += [("c", "C vectorized, 2 threads", 2, n_c)]
    rates = {}
    for backend, label, threads, n in contenders:
        points = points_of(tire, n)
        call(*points, tire=tire, backend=backend, threads=threads)  # builds (compiles) and warms
        value = rate(
            COMPILED_REPEATS * k if backend in ("c", "c-calls") else k,
            n,
            lambda p=points, b=backend, t=threads: call(*p, tire=tire, backend=b, threads=t),
            threads,
        )
        rates[backend, threads] = value
        target = met = None
        if backend == "c" and threads == 1:
            target, met = f">= {TARGETS[name]:.3g} /s", value >= TARGETS[name]
        if backend == "c" and threads == 2:
            gain = value / rates["c", 1]
            target, met = f">= {THREAD_GAIN:g}x 1 thread", gain >= THREAD_GAIN
        ratio = None if base is None else value / base
        rows.append(row(f"{name}: {label}", value, "1/s", base, ratio, target, met))
    if ("c", 1) in rates:
        gain = rates["c", 1] / rates["c-calls", 1]
        rows.append(row(f"{name}: vectorized / one call per point, 1 thread", gain, "x"))
        if name.startswith("steady forces") and not only_c:
            points = points_of(tire, n_c)
            jax = jax_row(name, F, points, tire_vector(tire), rates["c", 1], k)
            rows += [jax] if jax else []
    return rows


def run(quick: bool = False, only_c: bool = False) -> list[dict]:
    """Rows {benchmark, value, unit, baseline, ratio, target, met}."""
    paper, hmmwv = tm.load_tire("paper"), tm.load_tire("hmmwv")
    rows = []
    for label, tire in (("paper", paper), ("hmmwv", hmmwv)):
        F, name = physical_steady_force_function(tire), f"steady forces, {label}"
        rows += case_rows(name, F, tm.steady_forces, steady_points, tire, quick, only_c)
    F = tire_function(hmmwv)
    rows += case_rows("dynamic tire, hmmwv", F, tm.tire_forces, tire_points, hmmwv, quick, only_c)
    return rows


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--only-c", action="store_true", help="only the compiled rows")
    parser.add_argument(
        "--clock",
        choices=("wall", "cpu"),
        default="wall",
        help="clock of the one-thread rows (cpu: this process's CPU time; 2 threads: wall)",
    )
    args = parser.parse_args()
    if args.clock == "cpu":
        CLOCK["clock"] = time.process_time
    rows = run(args.quick, args.only_c)
    load = " ".join(f"{x:.2f}" for x in os.getloadavg())
    print(f"[batch: load average {load} on {os.cpu_count()} cores; clock {args.clock}]")
    print_table(rows)
