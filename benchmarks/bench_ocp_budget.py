"""Benchmark: ``tmeasy braking`` on a random sample of cases, against its time budget.

Draws ``--cases`` cases (seeded): v0 uniform in [0.3, 60] m/s, slope in
[-25, 25] deg, the road friction ``--set mu=`` in [0.1, 1.2] (the tire's mu,
as :func:`ocp.problems.braking.envelope.with_mu` sets it), TBmax in [150, 5000] N m, no rate
limit or one in [2000, 50000] N m/s (even odds), the tire ``paper`` or
``hmmwv`` (even odds).  Each case runs as its own command, ``python -m
tmeasy_sym braking ... --json`` (with its default ``--time-budget`` unless
``--time-budget`` is given here), after a warm-up that compiles the kernels
each tire and rate limit needs (the kernel cache folder,
``$TMEASY_KERNEL_CACHE``).  The wall time is the command's, measured here
(start-up and imports included).

Prints the median, p90 and largest wall time, how many cases were solved
(exit 0), rightly refused (exit 2: the car cannot stop, before any solve),
cut by the budget (exit 3, status ``Time_Budget``) or failed otherwise, and
each case that hit the budget with its command and best answer so far.

Run: ``python benchmarks/bench_ocp_budget.py`` (40 cases, seed 24), or
``--cases 20``; ``--rows FILE.jsonl`` writes every case as it finishes.
"""

from __future__ import annotations

import argparse
import json
import shlex
import subprocess
import sys
import time

import numpy as np

#: Sampled ranges: speed [m/s], slope [deg], road friction, brake capacity [N m], rate [N m/s].
V0, SLOPE, MU, TBMAX, RATE = (0.3, 60.0), (-25.0, 25.0), (0.1, 1.2), (150.0, 5000.0), (2e3, 5e4)
TIRES = ("paper", "hmmwv")


def sample(cases: int, seed: int) -> list[list[str]]:
    """The command-line arguments of ``cases`` random cases."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(cases):
        args = [
            "--v0",
            f"{rng.uniform(*V0):.4g}",
            "--slope-deg",
            f"{rng.uniform(*SLOPE):.4g}",
            "--set",
            f"mu={rng.uniform(*MU):.3g}",
            "--tbmax",
            f"{rng.uniform(*TBMAX):.4g}",
            "--tire",
            TIRES[int(rng.integers(len(TIRES)))],
        ]
        if rng.random() < 0.5:
            args += ["--rate", f"{rng.uniform(*RATE):.4g}"]
        out.append(args)
    return out


def run(args: list[str], budget: float | None) -> dict:
    """One command: exit code, wall time [s], and what its JSON or error line says."""
    cmd = [sys.executable, "-m", "tmeasy_sym", "braking", *args, "--json", "--quiet"]
    if budget is not None:
        cmd += ["--time-budget", f"{budget:g}"]
    start = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - start
    row = {"args": shlex.join(args), "code": proc.returncode, "wall_s": wall}
    try:
        summary = json.loads(proc.stdout)
    except json.JSONDecodeError:
        summary = {}
    row.update(
        status=summary.get("status", ""),
        distance_m=summary.get("stopping_distance_m"),
        best_so_far=summary.get("best_so_far", False),
        attempts=len(summary.get("attempts", [])),
        solve_time_s=summary.get("solve_time_s"),
        error=proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else "",
    )
    row["verdict"] = verdict(row)
    return row


def verdict(row: dict) -> str:
    if row["code"] == 0:
        return "solved"
    if row["code"] == 2:
        return "refused"
    if row["code"] == 3 and row["status"] == "Time_Budget":
        return "budget"
    return "failed"


def warm_up() -> None:
    """Compile (or find) the kernels of both tires, with and without the rate limit."""
    for tire in TIRES:
        for rate in ([], ["--rate", "20000"]):
            run(["--v0", "20", "--tire", tire, *rate], None)


def table(rows: list[dict]) -> str:
    walls = np.array([r["wall_s"] for r in rows])
    count = {v: sum(r["verdict"] == v for r in rows) for v in ("solved", "refused", "budget")}
    failed = len(rows) - sum(count.values())
    lines = [
        "| cases | median s | p90 s | max s | solved | refused (exit 2) | budget (exit 3) |"
        " failed |",
        "|---|---|---|---|---|---|---|---|",
        f"| {len(rows)} | {np.median(walls):.1f} | {np.percentile(walls, 90):.1f} |"
        f" {walls.max():.1f} | {count['solved']} | {count['refused']} | {count['budget']} |"
        f" {failed} |",
    ]
    cut = [r for r in rows if r["verdict"] in ("budget", "failed")]
    if cut:
        lines += ["", "cases cut by the budget or failed:"]
    for r in cut:
        answer = f"best so far {r['distance_m']:.6g} m" if r["best_so_far"] else "no answer"
        lines.append(
            f"  {r['verdict']}: braking {r['args']}: {r['status'] or r['error']},"
            f" {r['wall_s']:.1f} s, {r['attempts']} starts, {answer}"
        )
    return "\n".join(lines)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=40, help="number of cases (default 40)")
    parser.add_argument("--seed", type=int, default=24, help="random seed (default 24)")
    parser.add_argument(
        "--time-budget", type=float, default=None, help="passed on (default: the command's)"
    )
    parser.add_argument("--rows", default=None, help="append every case to this JSONL file")
    parser.add_argument("--no-warm-up", action="store_true", help="skip the warm-up")
    opts = parser.parse_args(argv)
    if not opts.no_warm_up:
        warm_up()
    rows = []
    out = open(opts.rows, "a") if opts.rows else None
    try:
        for args in sample(opts.cases, opts.seed):
            row = run(args, opts.time_budget)
            rows.append(row)
            print(f"{row['verdict']:8s} {row['wall_s']:6.1f} s  {row['args']}", flush=True)
            if out:
                out.write(json.dumps(row) + "\n")
                out.flush()
    finally:
        if out:
            out.close()
    print()
    print(table(rows))


if __name__ == "__main__":
    main()
