"""Benchmark: the braking OCP (ocp package) against a plain Opti collocation.

Run: ``python benchmarks/bench_ocp.py [--speed 20] [--slope 0]
[--nodes 50,100,200,400,800] [--repeat 3] [--rss 200] [--derivatives structured]
[--jit] [--no-opti] [--no-expanded] [--no-solvers] [--no-rockit]``.

Both solve minimum-distance braking of the paper's quarter car from v0 to
rest with IPOPT in the same process, at the same ``tol`` (1e-8) and
iteration limit (500), with MUMPS:

- ours: :class:`ocp.problems.braking.solve.BrakingSolver` (Radau IIA degree 3, graded mesh,
  scaled slip-variable states, per-interval time copies, free-rolling
  start, guess from the slip controller; built once per N);
- plain: what a competent CasADi user writes with ``casadi.Opti``: Radau
  degree 3 direct collocation on a uniform mesh, the physical states
  (x, v, Omega, xe) and the control TB [N m], free tf, the model Function of
  tmeasy_sym with the numbers fixed, ``expand`` to SX, Omega >= 0 at every
  collocation point but the stop (LICQ), v(tf) = Omega(tf) = 0, and a linear
  guess (v falls linearly over the point-mass stopping time, r*Omega = v,
  xe = 0, TB = -r*FxM); one Opti solve stops after OPTI_MAX_WALL_S (its
  status then says so).

Ours is also timed with CasADi's own derivatives of the expanded NLP
(``SolverOptions(derivatives="expanded")``, the path before the structured
derivatives of :mod:`ocp.core.structured`) in the same process: the column
"exp/ours" is that time over ours (skip it with ``--no-expanded``).

Both sides are timed alike: the best of ``--repeat`` solves from the same
start (the guess excluded), after one untimed solve on each side (Opti
builds its solver in its first solve; its build column holds set-up plus
that first solve); ``--opti-repeat`` may set a smaller k for the slow
side.  Wall time of the solve call, and process CPU time, which a loaded
machine disturbs less (IPOPT with MUMPS runs on one thread).  Printed per
N: iterations, solve time, distance and status of both, the ratio
plain/ours and our growth t(N)/t(first N).  Then the memory figure: our
RSS growth over ``--rss`` solves of one built solver (N = 100).

Then the solver comparison of :mod:`ocp_solvers` at N = 100 (skip it with
``--no-solvers``): ours against fatrop and IPOPT on our NLP laid out stage
by stage (:mod:`ocp.problems.braking.stagewise`), and rockit's multiple shooting with IPOPT
and with fatrop (the ``rockit`` extra; without it one line says so; skip
rockit with ``--no-rockit``).
"""

from __future__ import annotations

import argparse
import math
import os
import time

import casadi as ca
import numpy as np
import ocp_solvers
from table import print_table, row

from ocp.core.options import SolverOptions, TranscriptionOptions
from ocp.problems.braking.model import torque_function
from ocp.problems.braking.problem import (
    BrakingProblem,
    check_can_stop,
    free_rolling_state,
    lower_bound,
    parameter_vector,
)
from ocp.problems.braking.solve import BrakingSolver
from tmeasy_sym.model.functions import car_vector, tire_vector
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire

#: Same tolerance and iteration limit on both sides.
TOL, MAX_ITER = 1e-8, 500
#: Wall-time limit of one Opti solve [s] (IPOPT's max_wall_time; ours needs none).
OPTI_MAX_WALL_S = 60.0
#: Distance at v0 = 20 m/s on a flat road before the linear-cost transcription [m].
REFERENCE_DISTANCE_M = 25.1588


def opti_collocation(tire, car, problem: BrakingProblem, nodes: int, degree: int = 3):
    """The plain Opti NLP (module docstring): ``(opti, x_end, tf)``, guess set."""
    F = torque_function(tire)
    pt, pc = tire_vector(tire), car_vector(car)
    tau = ca.collocation_points(degree, "radau")
    C, _, _ = ca.collocation_coeff(tau)
    opti = ca.Opti()
    X = opti.variable(4, nodes * degree + 1)  # start, then the collocation points
    U = opti.variable(1, nodes)
    tf = opti.variable()
    h = tf / nodes
    x0 = free_rolling_state(problem, tire, car)
    opti.subject_to(X[:, 0] == x0)
    ends = X[:, degree : nodes * degree + 1 : degree]
    starts = ca.horzcat(X[:, :1], ends[:, :-1])
    Xc = X[:, 1:]
    Uc = ca.repmat(U, degree, 1)
    ode = F.map(nodes * degree)(Xc, 0.0, ca.vec(Uc).T, problem.alpha, pt, pc)[0]
    for k in range(nodes):
        block = ca.horzcat(starts[:, k], Xc[:, k * degree : (k + 1) * degree])
        opti.subject_to(block @ C == h * ode[:, k * degree : (k + 1) * degree])
    opti.subject_to(opti.bounded(-problem.TBmax, U, 0.0))
    opti.subject_to(X[1, 1:] >= 0)
    opti.subject_to(X[2, 1:-1] >= 0)
    opti.subject_to(X[1:3, -1] == 0)
    opti.subject_to(opti.bounded(0.1, tf, 20.0))
    opti.minimize(X[0, -1])
    _linear_guess(opti, X, U, tf, tire, car, problem, x0, nodes, degree)
    ipopt = {"tol": TOL, "max_iter": MAX_ITER, "print_level": 0, "sb": "yes"}
    ipopt["max_wall_time"] = OPTI_MAX_WALL_S
    opti.solver("ipopt", {"expand": True, "print_time": False}, ipopt)
    return opti, X[0, -1], tf


def _linear_guess(opti, X, U, tf, tire, car, problem, x0, nodes, degree) -> None:
    a = check_can_stop(problem, tire, car)
    T = problem.v0 / a
    c = np.array(ca.collocation_points(degree, "radau"))
    t = np.concatenate([[0.0], ((np.arange(nodes)[:, None] + c[None, :]) / nodes).ravel()]) * T
    v = problem.v0 * (1 - t / T)
    FxM = tire.characteristic_at("x", car.m * car.g * math.cos(problem.alpha))[1]
    opti.set_initial(X, np.vstack([problem.v0 * (t - t**2 / (2 * T)), v, v / car.r, 0 * t]))
    opti.set_initial(X[:, 0], x0)
    opti.set_initial(U, np.full(nodes, -car.r * FxM))
    opti.set_initial(tf, T)


def time_opti(tire, car, problem, nodes, repeat) -> dict:
    """Best-of-``repeat`` IPOPT wall time of the plain Opti collocation."""
    start = time.perf_counter()
    opti, x_end, _ = opti_collocation(tire, car, problem, nodes)
    opti.solve_limited()  # builds the solver (untimed, as ours is built beforehand)
    build, best, cpu = time.perf_counter() - start, math.inf, math.inf
    for _ in range(repeat):
        begin, begin_cpu = time.perf_counter(), time.process_time()
        sol = opti.solve_limited()
        best = min(best, time.perf_counter() - begin)
        cpu = min(cpu, time.process_time() - begin_cpu)
    stats = sol.stats()
    return {
        "iterations": int(stats["iter_count"]),
        "solve_s": best,
        "cpu_s": cpu,
        "build_s": build,
        "distance_m": float(sol.value(x_end)),
        "status": str(stats["return_status"]),
    }


#: Solver options of ours (``--derivatives``, ``--jit``), set by :func:`main`.
OURS: dict = {}


def _solver(tire, nodes, **options) -> BrakingSolver:
    options = SolverOptions(tol=TOL, max_iter=MAX_ITER, throw=False, **{**OURS, **options})
    return BrakingSolver(tire, transcription=TranscriptionOptions(nodes=nodes), solver=options)


def time_ours(tire, car, problem, nodes, repeat, *variants: dict) -> list[dict]:
    """Best-of-``repeat`` IPOPT wall time of ours, from the slip-controller guess.

    One solver per entry of ``variants`` (solver options over :data:`OURS`),
    their solves alternating, so that a burst of load on the machine hits
    every variant alike.
    """
    solvers = [_solver(tire, nodes, **options) for options in variants or ({},)]
    P = parameter_vector(problem, tire, car)
    w0 = solvers[0].guess(problem, tire=tire, car=car, sc=solvers[0].numeric_scales(P))
    best, cpu = [math.inf] * len(solvers), [math.inf] * len(solvers)
    results = [None] * len(solvers)
    for _ in range(repeat):
        for i, bs in enumerate(solvers):
            begin_cpu = time.process_time()
            results[i] = bs.solve(problem, tire=tire, car=car, initial=w0)
            cpu[i] = min(cpu[i], time.process_time() - begin_cpu)
            best[i] = min(best[i], results[i].solve_time_s)
    return [
        {
            "iterations": result.iterations,
            "solve_s": best[i],
            "cpu_s": cpu[i],
            "build_s": bs.build_time_s,
            "distance_m": result.stopping_distance_m,
            "status": result.status,
        }
        for i, (bs, result) in enumerate(zip(solvers, results, strict=True))
    ]


def rss_growth(tire, car, problem, solves: int, nodes: int = 100) -> tuple[float, float]:
    """(RSS after the first solve [MB], growth over ``solves`` more [MB]) of one solver."""
    bs = _solver(tire, nodes)
    w0 = bs.guess(
        problem, tire=tire, car=car, sc=bs.numeric_scales(parameter_vector(problem, tire, car))
    )
    first = _rss_mb()
    for _ in range(solves):
        bs.solve(problem, tire=tire, car=car, initial=w0)
    return first, _rss_mb() - first


def _rss_mb() -> float:
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


def measure(problem, nodes, repeat, opti_repeat=None, *, opti=True, expanded=True) -> list[dict]:
    """Per N: ours, ours with the expanded derivatives and plain side by side (printed)."""
    tire, car = paper_tire(), paper_quarter_car()
    rows = []
    for n in nodes:
        variants = ({}, {"derivatives": "expanded"}) if expanded else ({},)
        ours, exp = (*time_ours(tire, car, problem, n, repeat, *variants), None)[:2]
        plain = time_opti(tire, car, problem, n, opti_repeat or repeat) if opti else None
        rows.append({"N": n, "ours": ours, "expanded": exp, "plain": plain})
        print_row(rows[-1], rows[0]["ours"]["solve_s"], rows[0]["expanded"])
    return rows


def table_rows(rows: list[dict], rss: tuple[float, float, int] | None) -> list[dict]:
    """benchmarks/table.py rows: per N, growth, iterations, distance, memory."""
    out = []
    t = {r["N"]: r["ours"]["solve_s"] for r in rows}
    for r in rows:
        o, p, e, n = r["ours"], r["plain"], r["expanded"], r["N"]
        target = "< 0.15 s, <= 40 it" if n == 100 else None
        met = (o["solve_s"] < 0.15 and o["iterations"] <= 40) if n == 100 else None
        if p is not None:
            name = (
                f"N = {n}: {o['iterations']} it vs Opti {p['iterations']} it ({p['status'][:14]})"
            )
            out.append(row(name, o["solve_s"], "s", p["solve_s"], target=target, met=met))
        if e is not None:
            name = f"N = {n}: {o['iterations']} it vs expanded derivatives {e['iterations']} it"
            if p is not None:  # the target sits on the Opti row
                target = met = None
            out.append(row(name, o["solve_s"], "s", e["solve_s"], target=target, met=met))
    if 100 in t and rows[0]["expanded"] is not None:
        e = {r["N"]: r["expanded"]["solve_s"] for r in rows}
        for n in (400, 800):
            if n in e:
                out.append(row(f"growth t({n})/t(100), expanded derivatives", e[n] / e[100], "-"))
    cpu = {r["N"]: r["ours"]["cpu_s"] for r in rows}
    for n, limit in ((400, 4.4), (800, 9.0)):
        if n in t and 100 in t:
            growth = t[n] / t[100]
            out.append(row(f"growth t({n})/t(100), wall", growth, "-", target=f"<= {limit:g}",
                           met=growth <= limit))  # fmt: skip
            growth = cpu[n] / cpu[100]
            out.append(row(f"growth t({n})/t(100), process CPU", growth, "-",
                           target=f"<= {limit:g}", met=growth <= limit))  # fmt: skip
    its = [r["ours"]["iterations"] for r in rows]
    out.append(row(f"iterations over N = {rows[0]['N']}..{rows[-1]['N']}: {its}", max(its),
                   "it", target="<= 40 at every N", met=max(its) <= 40))  # fmt: skip
    d100 = next((r["ours"]["distance_m"] for r in rows if r["N"] == 100), None)
    if d100 is not None:
        rel = abs(d100 / REFERENCE_DISTANCE_M - 1)
        out.append(row("distance N = 100 vs 25.1588 m (relative)", rel, "-",
                       target="<= 2e-4", met=rel <= 2e-4))  # fmt: skip
    if rss is not None:
        first, growth, solves = rss
        out.append(row(f"RSS growth over {solves} solves (N = 100; {first:.0f} MB)", growth,
                       "MB", target="< 20 MB", met=growth < 20))  # fmt: skip
    return out


def run(quick: bool = False) -> list[dict]:
    """Rows {benchmark, value, unit, baseline, ratio, target, met} for run_all.py.

    ``quick``: N = 50, 100, 400, one solve each side and 20 solves for RSS;
    otherwise N = 50 ... 800, best of 3 and 200 solves.
    """
    tire, car = paper_tire(), paper_quarter_car()
    problem = BrakingProblem(v0=20.0, slope_deg=0.0)
    nodes = (50, 100, 400) if quick else (50, 100, 200, 400, 800)
    print_head()
    rows = measure(problem, nodes, 1 if quick else 3, 1)
    solves = 20 if quick else 200
    first, growth = rss_growth(tire, car, problem, solves)
    return table_rows(rows, (first, growth, solves))


def main(argv=None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--speed", type=float, default=20.0, help="v0 [m/s] (default 20)")
    parser.add_argument("--slope", type=float, default=0.0, help="slope [deg] (default 0)")
    parser.add_argument("--nodes", default="50,100,200,400,800", help="comma-separated N")
    parser.add_argument("--repeat", type=int, default=3, help="solves per timing (default 3)")
    parser.add_argument(
        "--opti-repeat", type=int, default=None, help="Opti's k (default --repeat)"
    )
    parser.add_argument("--rss", type=int, default=200, help="solves for RSS (0: skip)")
    parser.add_argument(
        "--derivatives", choices=("structured", "expanded"), default=None,
        help="ours' SolverOptions.derivatives (default: SolverOptions' default)",
    )  # fmt: skip
    parser.add_argument("--jit", action="store_true", help="ours with SolverOptions(jit=True)")
    parser.add_argument("--opti", action=argparse.BooleanOptionalAction, default=True,
                        help="time the plain Opti collocation (default yes)")  # fmt: skip
    parser.add_argument("--expanded", action=argparse.BooleanOptionalAction, default=True,
                        help="also time ours with the expanded derivatives")  # fmt: skip
    parser.add_argument("--solvers", action=argparse.BooleanOptionalAction, default=True,
                        help="fatrop and rockit at N = 100 (default yes)")  # fmt: skip
    parser.add_argument("--rockit", action=argparse.BooleanOptionalAction, default=True,
                        help="rockit rows, if installed (default yes)")  # fmt: skip
    args = parser.parse_args(argv)
    OURS.clear()
    OURS.update({"jit": args.jit} if args.jit else {})
    if args.derivatives is not None:
        OURS["derivatives"] = args.derivatives
    tire, car = paper_tire(), paper_quarter_car()
    problem = BrakingProblem(v0=args.speed, slope_deg=args.slope)
    print(
        f"v0 = {args.speed:g} m/s, slope = {args.slope:g} deg, point-mass bound "
        f"{lower_bound(problem, tire, car):.4f} m"
    )
    print_head()
    nodes = [int(s) for s in args.nodes.split(",")]
    rows = measure(problem, nodes, args.repeat, args.opti_repeat, opti=args.opti,
                   expanded=args.expanded)  # fmt: skip
    rss = None
    if args.rss:
        first, growth = rss_growth(tire, car, problem, args.rss)
        rss = (first, growth, args.rss)
    extra = []
    if args.solvers:
        results = ocp_solvers.compare(tire, car, problem, 100, args.repeat, rockit=args.rockit)
        extra = ocp_solvers.table_rows(results, problem)
    print_table(table_rows(rows, rss) + extra, title="ocp")
    return rows


def print_head() -> None:
    head = (
        f"{'N':>5} | {'ours: it':>8} {'solve s':>8} {'build s':>8} {'distance m':>11}"
        f" {'status':<16} | {'exp: it':>7} {'solve s':>8} {'build s':>8} {'exp/ours':>8}"
        f" | {'Opti: it':>8} {'solve s':>8} {'build s':>8} {'distance m':>11}"
        f" {'status':<24} | {'Opti/ours':>9} | {'ours t(N)/t(N0)':>15} {'exp t(N)/t(N0)':>14}"
    )
    print(head)
    print("-" * len(head), flush=True)


def print_row(r, first: float, first_expanded: dict | None = None) -> None:
    o, p, e = r["ours"], r["plain"], r["expanded"]
    line = (
        f"{r['N']:>5} | {o['iterations']:>8} {o['solve_s']:>8.3f} {o['build_s']:>8.2f}"
        f" {o['distance_m']:>11.4f} {o['status']:<16} cpu {o['cpu_s']:.3f} | "
    )
    if e is not None:
        line += (f"{e['iterations']:>7} {e['solve_s']:>8.3f} {e['build_s']:>8.2f}"
                 f" {e['solve_s'] / o['solve_s']:>8.2f} | ")  # fmt: skip
    else:
        line += f"{'-':>7} {'':>8} {'':>8} {'':>8} | "
    if p is not None:
        line += (f"{p['iterations']:>8} {p['solve_s']:>8.3f} {p['build_s']:>8.2f}"
                 f" {p['distance_m']:>11.4f} {p['status'][:24]:<24} |"
                 f" {p['solve_s'] / o['solve_s']:>9.1f} |")  # fmt: skip
    else:
        line += f"{'-':>8} {'':>8} {'':>8} {'':>11} {'':<24} | {'':>9} |"
    line += f" {o['solve_s'] / first:>15.2f}"
    if e is not None and first_expanded is not None:
        line += f" {e['solve_s'] / first_expanded['solve_s']:>14.2f}"
    print(line, flush=True)


if __name__ == "__main__":
    main()
