"""Benchmark: the braking OCP (ocp package) against a plain formulation.

Run: ``python benchmarks/bench_ocp.py [--speed 20] [--slope 0] [--nodes 50,100,200,400]``.

Both solve minimum-distance braking of the paper's quarter car from v0 to
rest with IPOPT in the same process:

- ours: :func:`ocp.solve.solve_braking` (Radau IIA degree 3, graded mesh,
  scaled slip-variable states, free-rolling start, guess from the slip
  controller; the solver is built once and cached);
- plain: explicit RK4 multiple shooting of the same model Function
  (one RK4 step per interval), unscaled states (x, v, Omega, xe) and control
  TB [N m], free tf, IPOPT defaults but max_iter = 500, a naive guess (states linear from the
  start to rest over the point-mass stopping time, TB = -TBmax/2).

Printed: iterations, IPOPT wall time (best of ``--repeat`` solves), build
time, distance and status per N, the ratio plain/ours of the solve times
and the growth of our solve time from one N to the next.  The plain NLP is
solved once per N (it runs to its iteration limit).
"""

from __future__ import annotations

import argparse
import math
import time

import casadi as ca
import numpy as np

from ocp.model import torque_function
from ocp.options import TranscriptionOptions
from ocp.problem import BrakingProblem, check_can_stop, free_rolling_state, lower_bound
from ocp.solve import solve_braking
from tmeasy_sym.model.functions import car_vector, tire_vector
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire

#: Iteration limit of the plain formulation (ours has 500; IPOPT's default is 3000).
PLAIN_MAX_ITER = 500


def rk4_step(tire, car, alpha: float) -> ca.Function:
    """One RK4 step ``(x[4], TB, h) -> x_next`` of the quarter car (numbers fixed)."""
    F = torque_function(tire)
    x, TB, h = ca.SX.sym("x", 4), ca.SX.sym("TB"), ca.SX.sym("h")
    pt, pc = tire_vector(tire), car_vector(car)

    def f(z):
        return F(z, 0.0, TB, alpha, pt, pc)[0]

    k1 = f(x)
    k2 = f(x + h / 2 * k1)
    k3 = f(x + h / 2 * k2)
    k4 = f(x + h * k3)
    return ca.Function("rk4", [x, TB, h], [x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])


def plain_solver(tire, car, problem: BrakingProblem, nodes: int):
    """The plain NLP: RK4 multiple shooting, unscaled; returns (solver, bounds, guess)."""
    step = rk4_step(tire, car, problem.alpha).map(nodes)
    X = ca.MX.sym("X", 4, nodes + 1)
    U = ca.MX.sym("U", 1, nodes)
    tf = ca.MX.sym("tf")
    w = ca.vertcat(ca.vec(X), ca.vec(U), tf)
    gap = step(X[:, :-1], U, tf / nodes) - X[:, 1:]
    nlp = {"x": w, "f": X[0, -1], "g": ca.vec(gap)}
    ipopt = {"print_level": 0, "sb": "yes", "max_iter": PLAIN_MAX_ITER}
    solver = ca.nlpsol(
        "plain", "ipopt", nlp, {"expand": True, "print_time": False, "ipopt": ipopt}
    )
    x0 = free_rolling_state(problem, tire, car)
    lo = np.tile([[-10.0], [0.0], [0.0], [-0.1]], (1, nodes + 1))
    hi = np.tile([[1e3], [2 * problem.v0], [2 * problem.v0 / car.r], [0.1]], (1, nodes + 1))
    lo[:, 0] = hi[:, 0] = x0
    lo[1:3, -1] = hi[1:3, -1] = 0.0
    lbx = np.concatenate([lo.ravel("F"), np.full(nodes, -problem.TBmax), [0.1]])
    ubx = np.concatenate([hi.ravel("F"), np.zeros(nodes), [20.0]])
    bounds = {"lbx": lbx, "ubx": ubx, "lbg": 0.0, "ubg": 0.0}
    return solver, bounds, naive_guess(tire, car, problem, nodes, x0)


def naive_guess(tire, car, problem, nodes, x0) -> np.ndarray:
    """States linear from the start to rest over v0/a_ref, TB = -TBmax/2."""
    tf = problem.v0 / check_can_stop(problem, tire, car)
    s = np.linspace(0.0, 1.0, nodes + 1)
    end = np.array([problem.v0 * tf / 2, 0.0, 0.0, 0.0])
    X = x0[:, None] * (1 - s) + end[:, None] * s
    return np.concatenate([X.ravel("F"), np.full(nodes, -problem.TBmax / 2), [tf]])


def time_plain(tire, car, problem, nodes, repeat):
    start = time.perf_counter()
    solver, bounds, w0 = plain_solver(tire, car, problem, nodes)
    build = time.perf_counter() - start
    best, sol = math.inf, None
    for _ in range(repeat):
        start = time.perf_counter()
        sol = solver(x0=w0, **bounds)
        best = min(best, time.perf_counter() - start)
    stats = solver.stats()
    distance = float(np.array(sol["x"]).ravel()[4 * nodes])
    return {
        "iterations": stats["iter_count"],
        "solve_s": best,
        "build_s": build,
        "distance_m": distance,
        "status": stats["return_status"],
    }


def time_ours(tire, car, problem, nodes, repeat):
    opts = TranscriptionOptions(nodes=nodes)
    best, result = math.inf, None
    for _ in range(repeat):
        result = solve_braking(problem, tire=tire, car=car, transcription=opts)
        best = min(best, result.solve_time_s)
    return {
        "iterations": result.iterations,
        "solve_s": best,
        "build_s": result.stats["build_time_s"],
        "distance_m": result.stopping_distance_m,
        "status": result.status,
    }


def main(argv=None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--speed", type=float, default=20.0, help="v0 [m/s]")
    parser.add_argument("--slope", type=float, default=0.0, help="slope [deg]")
    parser.add_argument("--nodes", default="50,100,200,400", help="comma-separated N")
    parser.add_argument("--repeat", type=int, default=3, help="solves per timing")
    args = parser.parse_args(argv)
    tire, car = paper_tire(), paper_quarter_car()
    problem = BrakingProblem(v0=args.speed, slope_deg=args.slope)
    print(
        f"v0 = {args.speed:g} m/s, slope = {args.slope:g} deg, point-mass bound "
        f"{lower_bound(problem, tire, car):.4f} m"
    )
    rows, previous = [], None
    print_head()
    for n in (int(s) for s in args.nodes.split(",")):
        ours = time_ours(tire, car, problem, n, args.repeat)
        plain = time_plain(tire, car, problem, n, 1)
        growth = ours["solve_s"] / previous if previous else math.nan
        previous = ours["solve_s"]
        rows.append({"N": n, "ours": ours, "plain": plain, "growth": growth})
        print_row(rows[-1])
    return rows


def run(quick: bool = False) -> list[dict]:
    """Rows {benchmark, value, unit, baseline, ratio, target, met} for run_all.py.

    ``quick``: N = 50 and 100 only (the plain formulation at N = 400 alone
    takes minutes).
    """
    tire, car = paper_tire(), paper_quarter_car()
    problem = BrakingProblem(v0=20.0, slope_deg=0.0)
    nodes = (50, 100) if quick else (50, 100, 200, 400)
    out, times = [], {}
    for n in nodes:
        ours = time_ours(tire, car, problem, n, 1 if quick else 3)
        plain = time_plain(tire, car, problem, n, 1)
        times[n] = ours["solve_s"]
        target = "< 1 s, <= 60 it" if n == 100 else None
        met = (ours["solve_s"] < 1.0 and ours["iterations"] <= 60) if n == 100 else None
        out.append({
            "benchmark": f"N = {n}: {ours['iterations']} it vs plain {plain['iterations']} it"
                         f" ({plain['status'][:20]})",
            "value": ours["solve_s"], "unit": "s", "baseline": plain["solve_s"],
            "ratio": plain["solve_s"] / ours["solve_s"], "target": target, "met": met,
        })  # fmt: skip
    first, last = nodes[0], nodes[-1]
    growth, linear = times[last] / times[first], last / first
    out.append({
        "benchmark": f"growth t(N = {last})/t(N = {first}), linear = {linear:g}",
        "value": growth, "unit": "-", "baseline": None, "ratio": None,
        "target": f"about {linear:g}", "met": growth <= 1.5 * linear,
    })  # fmt: skip
    return out


def print_head() -> None:
    head = (
        f"{'N':>5} | {'ours: it':>8} {'solve s':>8} {'build s':>8} {'distance m':>11}"
        f" {'status':<16} | {'plain: it':>9} {'solve s':>8} {'distance m':>11}"
        f" {'status':<28} | {'plain/ours':>10} | {'ours t(N)/t(prev N)':>19}"
    )
    print(head)
    print("-" * len(head), flush=True)


def print_row(r) -> None:
    o, p = r["ours"], r["plain"]
    print(
        f"{r['N']:>5} | {o['iterations']:>8} {o['solve_s']:>8.3f} {o['build_s']:>8.2f}"
        f" {o['distance_m']:>11.4f} {o['status']:<16} | {p['iterations']:>9}"
        f" {p['solve_s']:>8.3f} {p['distance_m']:>11.4f} {p['status']:<28} |"
        f" {p['solve_s'] / o['solve_s']:>10.1f} | {r['growth']:>19.2f}",
        flush=True,
    )


if __name__ == "__main__":
    main()
