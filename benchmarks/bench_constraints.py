"""Benchmark: the braking NLP's constraints through the compiled interval residual.

Run: ``python benchmarks/bench_constraints.py [--nodes 60,100,200] [--repeat 5]``.

Per N, two :class:`~ocp.problems.braking.solve.BrakingSolver` of the paper
tire at 20 m/s on a flat road, alike but for ``SolverOptions.jit_constraints``:
True (the default: IPOPT's constraint callback g goes through the compiled
residual of the interval block) against False (the baseline: g in CasADi's
virtual machine, as before), both with the compiled structured derivatives.
Their solves alternate from the same start (the slip controller's guess),
the best of ``--repeat`` each; printed: IPOPT's wall time and its g callback,
the ratio baseline/ours, and whether both give the same iterations and the
same distance bit for bit (they must: g has the same values).
"""

from __future__ import annotations

import argparse
import math

from table import print_table, row

from ocp.core.options import SolverOptions, TranscriptionOptions
from ocp.problems.braking.problem import BrakingProblem, parameter_vector
from ocp.problems.braking.solve import BrakingSolver
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire


def bench(nodes: int, repeat: int) -> list[dict]:
    tire, car, problem = paper_tire(), paper_quarter_car(), BrakingProblem(v0=20.0)
    t = TranscriptionOptions(nodes=nodes)
    solvers = [
        BrakingSolver(tire, transcription=t, solver=SolverOptions(jit_constraints=flag))
        for flag in (True, False)
    ]
    P = parameter_vector(problem, tire, car)
    w0 = solvers[0].guess(problem, tire=tire, car=car, sc=solvers[0].numeric_scales(P))
    best, g_time, results = [math.inf] * 2, [math.inf] * 2, [None] * 2
    for _ in range(repeat):
        for i, bs in enumerate(solvers):
            results[i] = bs.solve(problem, tire=tire, car=car, initial=w0)
            if results[i].solve_time_s < best[i]:
                best[i] = results[i].solve_time_s
                g_time[i] = bs.solver.stats()["t_wall_nlp_g"]
    ours, base = results
    same = ours.iterations == base.iterations and (
        ours.stopping_distance_m == base.stopping_distance_m
    )
    label = f"N = {nodes}, {ours.iterations} it{'' if same else ' (DIFFERENT RESULT)'}"
    return [
        row(f"{label}: IPOPT s, g compiled vs VM", best[0], "s", best[1], met=same),
        row(f"{label}: g callback s, compiled vs VM", g_time[0], "s", g_time[1]),
    ]


def run(quick: bool = False) -> list[dict]:
    """Rows for ``run_all.py`` (quick: N = 100, best of 3)."""
    return [r for n in ((100,) if quick else (60, 100, 200)) for r in bench(n, 3 if quick else 5)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nodes", default="60,100,200")
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    nodes = [int(n) for n in args.nodes.split(",") if n.strip()]
    print_table([r for n in nodes for r in bench(n, args.repeat)], title="constraints")


if __name__ == "__main__":
    main()
