"""bench_ocp.py's solver comparison: ours against fatrop and rockit, in one process.

At one N (default 100) and one problem, from the same start:

- ours: :class:`ocp.problems.braking.solve.BrakingSolver` (IPOPT, structured derivatives);
- fatrop / IPOPT on the stage-wise NLP: :class:`ocp.problems.braking.stagewise.StageSolver`,
  our NLP reordered stage by stage (CasADi's expanded derivatives: fatrop's
  ``nlpsol`` takes no custom ones), from our guess;
- rockit (the ``rockit`` extra): multiple shooting with IPOPT and with
  fatrop, from a linear guess (:mod:`rockit_braking`); a different
  discretization (RK4 steps on a uniform grid), so its distance differs from
  ours by the scheme's error.

A fatrop solve runs in a forked child process with a wall-time limit
(:data:`FATROP_LIMIT_S`): on some problems fatrop enters its restoration
phase and never returns (at 5 m/s on -10 deg, N = 100, and at N <= 16 at
20 m/s, measured); the row then says "hung".  Best of ``repeat`` solves
each, the contenders alternating (a burst of load hits all alike), after
one untimed solve; rockit, slow, once after its untimed solve.  Columns:
iterations, solve time, distance, status, time over ours.
"""

from __future__ import annotations

import math
import time

import rockit_braking
from table import row

from ocp.core.options import SolverOptions, TranscriptionOptions
from ocp.problems.braking.solve import BrakingSolver
from ocp.problems.braking.stagewise import StageSolver, fatrop_available

#: Same tolerance and iteration limit as bench_ocp.py.
TOL, MAX_ITER = 1e-8, 500
#: Wall-time limit of one fatrop solve [s] (module docstring).
FATROP_LIMIT_S = 60.0


def limited(function, seconds: float) -> dict:
    """``function()`` (a dict) in a forked child; a "hung" result after ``seconds``."""
    import multiprocessing

    context = multiprocessing.get_context("fork")
    receive, send = context.Pipe(duplex=False)

    def child():
        result = function()
        send.send({k: v for k, v in result.items() if k != "w"})

    process = context.Process(target=child)
    begin = time.perf_counter()
    process.start()
    ready = receive.poll(seconds)
    result = receive.recv() if ready else None
    process.join(0 if result is None else None)
    if process.is_alive():
        process.kill()
        process.join()
    if result is None:
        elapsed = time.perf_counter() - begin
        return {"iterations": -1, "solve_s": math.nan, "distance_m": math.nan,
                "status": f"hung (killed after {elapsed:.0f} s)"}  # fmt: skip
    return result


def compare(tire, car, problem, nodes: int = 100, repeat: int = 3, *, rockit: bool = True):
    """Print the comparison; return its rows (dicts by contender)."""
    bs = BrakingSolver(tire, transcription=TranscriptionOptions(nodes=nodes),
                       solver=SolverOptions(tol=TOL, max_iter=MAX_ITER, throw=False))  # fmt: skip
    P_guess = bs.guess(problem, tire=tire, car=car,
                       sc=bs.numeric_scales(_parameters(problem, tire, car)))  # fmt: skip
    contenders = {"ours (IPOPT)": None}
    if fatrop_available():
        contenders["fatrop, stage-wise NLP"] = StageSolver(bs, tire, "fatrop")
    contenders["IPOPT, stage-wise NLP"] = StageSolver(bs, tire, "ipopt")
    results = {name: {"solve_s": math.inf} for name in contenders}
    for round in range(repeat + 1):  # the first round untimed
        for name, solver in contenders.items():
            if "hung" in str(results[name].get("status", "")):
                continue  # not again

            def one(solver=solver):
                return _solve(bs, solver, problem, tire, car, P_guess)

            r = limited(one, FATROP_LIMIT_S) if name.startswith("fatrop") else one()
            hung = "hung" in str(r["status"])
            if hung or (round > 0 and r["solve_s"] < results[name]["solve_s"]):
                results[name] = r
    if rockit and not rockit_braking.available():
        print("rockit is not installed (pip install tmeasy-sym[rockit]): no rockit rows")
    elif rockit:
        for solver in ("ipopt", "fatrop"):

            def one(solver=solver):
                return rockit_braking.time_rockit(tire, car, problem, nodes, solver, 1, tol=TOL,
                                                  max_iter=MAX_ITER, max_wall=120.0)  # fmt: skip

            results[f"rockit MS + {solver}"] = one() if solver == "ipopt" else limited(one, 300.0)
    _print(results, problem, nodes)
    return results


def _parameters(problem, tire, car):
    from ocp.problems.braking.problem import parameter_vector

    return parameter_vector(problem, tire, car)


def _solve(bs, solver, problem, tire, car, w0) -> dict:
    if solver is None:
        r = bs.solve(problem, tire=tire, car=car, initial=w0)
        return {"iterations": r.iterations, "solve_s": r.solve_time_s,
                "distance_m": r.stopping_distance_m, "status": r.status}  # fmt: skip
    begin = time.perf_counter()
    r = solver.solve(problem, tire=tire, car=car, initial=w0)
    r["solve_s"] = time.perf_counter() - begin
    if r["status"] == "0":
        r["status"] = "converged (0)"
    return r


def _print(results: dict, problem, nodes: int) -> None:
    ours = results["ours (IPOPT)"]
    print(f"\nsolvers at N = {nodes}, v0 = {problem.v0:g} m/s, slope = {problem.slope_deg:g} deg:")
    head = (f"{'':26s} {'it':>5} {'solve s':>9} {'distance m':>12} {'rel. to ours':>12}"
            f" {'status':<28} {'t/ours':>7}")  # fmt: skip
    print(head)
    print("-" * len(head))
    for name, r in results.items():
        rel = r["distance_m"] / ours["distance_m"] - 1  # nan where a solve hung
        print(f"{name:26s} {r['iterations']:>5} {r['solve_s']:>9.3f} {r['distance_m']:>12.6f}"
              f" {rel:>12.1e} {str(r['status'])[:28]:<28} {r['solve_s'] / ours['solve_s']:>7.2f}",
              flush=True)  # fmt: skip


def table_rows(results: dict, problem) -> list[dict]:
    """benchmarks/table.py rows: each contender's time against ours."""
    ours = results["ours (IPOPT)"]
    out = []
    for name, r in results.items():
        if name.startswith("ours") or not math.isfinite(r["solve_s"]):
            continue
        label = (
            f"{problem.v0:g} m/s {problem.slope_deg:g} deg: ours vs {name}, {r['iterations']} it"
        )
        out.append(row(label[:58], ours["solve_s"], "s", r["solve_s"]))
    return out
