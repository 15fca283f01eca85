"""Benchmark: the two-track optimal stop (ocp.problems.two_track_braking) against a plain Opti
collocation.

Run: ``python benchmarks/bench_vehicle_ocp.py [--nodes 50,100,200] [--split-nodes 50,100]
[--cases uniform,split] [--v0 20]``: by default N = 50, 100, 200 on the uniform road
and N = 50, 100 on mu-split, in one run.

Both solve the minimum-distance stop of Chrono's HMMWV (hmmwv tire set) from
v0 to rest on a straight road in a 3.5 m lane, with the four brake torques
and the steering angle as controls, with IPOPT and MUMPS in the same process
at the same ``tol`` (1e-8) and iteration limit (500):

- ours: :func:`ocp.problems.two_track_braking.solve.solve_vehicle_braking` (the quarter
  car's Radau IIA degree 3 on its graded mesh, scaled slip-variable states,
  per-interval time copies; started from the ABS run on a uniform road, from
  the linear guess first on mu-split; the NLP built once per N, its build
  time reported apart).  Iterations and IPOPT wall time over all its tries;
  its answer replayed with IDAS (:mod:`ocp.problems.two_track_braking.replay`, the relative
  difference of the replayed distance printed) but not refined, so each row
  is one N.
- plain: what a competent CasADi user writes with ``casadi.Opti``: Radau
  degree 3 on a uniform mesh, the physical states (X, Y, psi, vx, vy, r,
  Omega_i, xe_i, ye_i) and the algebraic accelerations (ax, ay) at the
  collocation points, the controls delta [rad] and TB_i [N m] per interval,
  free tf, the model Function ``two_track_tb`` of tmeasy_sym with the
  numbers fixed, ``expand`` to SX; Omega_i >= 0 at every collocation point
  but the stop, vx >= 0, the lane |Y| <= W/2, rest at tf; a linear guess (vx
  falls linearly over the point-mass stopping time, rD*Omega_i = vx,
  deflections zero, TB_i = -a_ref*m*rS/4); one solve stops after
  OPTI_MAX_WALL_S (its status then says so).  IPOPT checks that limit
  between iterations only, and one iteration of the unscaled NLP can take
  minutes (MUMPS reallocating and the inertia correction refactorizing:
  measured 5 iterations in 587 s at N = 100), so Opti runs only up to
  ``--opti-max-nodes`` (default 100).

One solve per side and N (the machine's load disturbs the times; the CPU
time is printed too).  Target: N = 100 solved in under 10 s with at most
100 iterations.
"""

from __future__ import annotations

import argparse
import time

import casadi as ca
import numpy as np
from table import print_table, row

from ocp.core.two_track import rolling_start, vehicle_solver_options
from ocp.problems.two_track_braking.problem import VehicleBrakingProblem, lower_bound
from ocp.problems.two_track_braking.solve import (
    solve_vehicle_braking,
    vehicle_solver,
    vehicle_transcription,
)
from tmeasy_sym.model.functions import tire_vector
from tmeasy_sym.model.vehicle import STATES
from tmeasy_sym.model.vehicle_functions import two_track_function
from tmeasy_sym.params.tires import load_tire
from tmeasy_sym.params.vehicles import load_vehicle, vehicle_vector

TOL, MAX_ITER = 1e-8, 500
OPTI_MAX_WALL_S = 60.0
CASES = {"uniform": (0.8, 0.8), "split": (0.8, 0.2)}
#: Opti's figures where it was not run (N above --opti-max-nodes).
SKIPPED = {"iterations": 0, "solve_s": float("nan"), "cpu_s": float("nan"), "build_s": 0.0,
           "distance_m": float("nan"), "status": "not run"}  # fmt: skip


def opti_collocation(tire, vehicle, problem: VehicleBrakingProblem, nodes: int, degree: int = 3):
    """The plain Opti NLP (module docstring): ``(opti, X, tf)``, guess set."""
    F = two_track_function(tire, "SX", "dae", "torque")
    road = [0.0, 0.0, problem.mu_left, problem.mu_right]
    pt, pv = tire_vector(tire), np.ravel(vehicle_vector(vehicle))
    C, _, _ = ca.collocation_coeff(ca.collocation_points(degree, "radau"))
    opti = ca.Opti()
    n = nodes * degree
    X = opti.variable(len(STATES), n + 1)
    Zc = opti.variable(2, n)
    U = opti.variable(5, nodes)
    tf = opti.variable()
    x0 = rolling_start(vehicle, problem.v0)
    opti.subject_to(X[:, 0] == x0)
    Uc = ca.repmat(U, degree, 1).reshape((5, n))
    u = ca.vertcat(Uc[0, :], ca.DM.zeros(4, n), Uc[1:, :])
    out = F.map(n)(X[:, 1:], Zc, u, road, pt, pv)
    ode, alg = out[0], out[1]
    ends = X[:, degree::degree]
    starts = ca.horzcat(X[:, :1], ends[:, :-1])
    for k in range(nodes):
        block = ca.horzcat(starts[:, k], X[:, 1 + k * degree : 1 + (k + 1) * degree])
        opti.subject_to(block @ C == tf / nodes * ode[:, k * degree : (k + 1) * degree])
    opti.subject_to(ca.vec(alg) == 0)
    opti.subject_to(opti.bounded(-vehicle.delta_max, U[0, :], vehicle.delta_max))
    opti.subject_to(opti.bounded(-vehicle.TBmax, ca.vec(U[1:, :]), 0.0))
    opti.subject_to(X[3, 1:] >= 0)
    opti.subject_to(ca.vec(X[6:10, 1:-1]) >= 0)
    opti.subject_to(opti.bounded(-0.5 * problem.lane_width, X[1, 1:], 0.5 * problem.lane_width))
    opti.subject_to(X[3:10, -1] == 0)
    opti.subject_to(opti.bounded(0.1, tf, 60.0))
    opti.minimize(X[0, -1])
    _linear_guess(opti, X, Zc, U, tf, tire, vehicle, problem, x0, nodes, degree)
    ipopt = {"tol": TOL, "max_iter": MAX_ITER, "print_level": 0, "sb": "yes"}
    ipopt["max_wall_time"] = OPTI_MAX_WALL_S
    opti.solver("ipopt", {"expand": True, "print_time": False}, ipopt)
    return opti, X, tf


def _linear_guess(opti, X, Zc, U, tf, tire, vehicle, problem, x0, nodes, degree) -> None:
    a = problem.v0**2 / (2 * lower_bound(problem, tire, vehicle))
    T = 1.1 * problem.v0 / a
    c = np.array(ca.collocation_points(degree, "radau"))
    t = np.concatenate([[0.0], ((np.arange(nodes)[:, None] + c[None, :]) / nodes).ravel()]) * T
    v = problem.v0 * (1 - t / T)
    guess = np.zeros((len(STATES), t.size))
    guess[0], guess[3] = problem.v0 * (t - t**2 / (2 * T)), v
    guess[6:10] = v / vehicle.rD
    opti.set_initial(X, guess)
    opti.set_initial(X[:, 0], x0)
    opti.set_initial(Zc, np.vstack([np.full(t.size - 1, -problem.v0 / T), np.zeros(t.size - 1)]))
    torque = min(vehicle.TBmax, a * vehicle.m * vehicle.rS / 4)
    opti.set_initial(U, np.vstack([np.zeros(nodes), np.full((4, nodes), -torque)]))
    opti.set_initial(tf, T)


def time_opti(tire, vehicle, problem, nodes) -> dict:
    """One plain Opti solve (its build and first solve timed together, as Opti does)."""
    start = time.perf_counter()
    opti, X, _ = opti_collocation(tire, vehicle, problem, nodes)
    build = time.perf_counter() - start
    begin, cpu = time.perf_counter(), time.process_time()
    sol = opti.solve_limited()
    wall, cpu = time.perf_counter() - begin, time.process_time() - cpu
    stats = sol.stats()
    return {
        "iterations": int(stats["iter_count"]),
        "solve_s": wall,
        "cpu_s": cpu,
        "build_s": build,
        "distance_m": float(sol.value(X[0, -1])),
        "status": str(stats["return_status"]),
    }


def time_ours(tire, vehicle, problem, nodes) -> dict:
    """One solve of ours (the NLP built first, untimed in the solve column)."""
    transcription = vehicle_transcription(nodes)
    solver = vehicle_solver_options(tol=TOL, max_iter=MAX_ITER)
    bs = vehicle_solver(tire, problem.path, transcription, solver)
    cpu = time.process_time()
    r = solve_vehicle_braking(
        problem, tire=tire, vehicle=vehicle, transcription=transcription, solver=solver,
        refine=False,
    )  # fmt: skip
    return {
        "iterations": r.iterations,
        "solve_s": r.solve_time_s,
        "cpu_s": time.process_time() - cpu,
        "build_s": bs.build_time_s,
        "distance_m": r.stopping_distance_m,
        "status": r.status,
        "abs_m": r.abs_distance_m,
        "bound_m": r.lower_bound_m,
        "replay": r.replay_relative_error,
    }


def main(argv=None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nodes", default="50,100,200", help="N on the uniform road")
    parser.add_argument("--split-nodes", default="50,100", help="N on mu-split")
    parser.add_argument("--cases", default="uniform,split")
    parser.add_argument("--v0", type=float, default=20.0)
    parser.add_argument("--opti-max-nodes", type=int, default=100)
    args = parser.parse_args(argv)
    tire, vehicle = load_tire("hmmwv"), load_vehicle("hmmwv")
    rows, table = [], []
    for case in args.cases.split(","):
        left, right = CASES[case]
        problem = VehicleBrakingProblem(v0=args.v0, mu_left=left, mu_right=right)
        grid = args.nodes if case == "uniform" else args.split_nodes
        for nodes in (int(n) for n in grid.split(",") if n):
            ours = time_ours(tire, vehicle, problem, nodes)
            plain = SKIPPED
            if nodes <= args.opti_max_nodes:
                plain = time_opti(tire, vehicle, problem, nodes)
            rows.append({"case": case, "nodes": nodes, "ours": ours, "plain": plain})
            print_row(case, nodes, ours, plain)
            met = None
            if nodes == 100:
                met = ours["solve_s"] < 10.0 and ours["iterations"] <= 100
            name = f"{case} N = {nodes}: {ours['iterations']} it vs Opti {plain['iterations']} it"
            target = "<10 s, <=100 it" if nodes == 100 else None
            base = None if plain is SKIPPED else plain["solve_s"]
            table.append(row(name, ours["solve_s"], "s", base, target=target, met=met))
    print_table(table, title="two-track OCP: IPOPT wall time, ours against plain Opti")
    return rows


def print_row(case, nodes, o, p) -> None:
    """One line of figures per case and N."""
    print(
        f"{case:8s} N={nodes:4d} | ours {o['iterations']:4d} it {o['solve_s']:8.2f} s"
        f" (cpu {o['cpu_s']:7.2f} s, build {o['build_s']:6.2f} s) {o['distance_m']:9.4f} m"
        f" {o['status'][:20]:20s} (ABS {o['abs_m']:.4f} m, bound {o['bound_m']:.4f} m,"
        f" replay {o['replay']:.1e}) |"
        f" Opti {p['iterations']:4d} it {p['solve_s']:8.2f} s (cpu {p['cpu_s']:7.2f} s)"
        f" {p['distance_m']:9.4f} m {p['status'][:24]}",
        flush=True,
    )


if __name__ == "__main__":
    main()
