"""Benchmark: the braking OCP over its whole envelope (issue 10, item 8).

Runs every case of :func:`ocp.problems.braking.envelope.grid` (v0, slope, road friction, TBmax,
rate limit; the paper tire and a Chrono set) and prints per class (tire x
rate limit x binding limit, grip or brake, or refused) the success rate
(solved, or rightly refused), the worst ratio of the distance to the
point-mass bound and to the best baseline, and the wall time; then the
refused cases by reason, the median, p90 and largest ratio of the search's
wall time to one solve of the same case (its first start) per tire, and
every failure with its message.  The baseline of
"never worse" is measured in the same run: both baselines
(:mod:`ocp.problems.braking.baselines`) on the same model.

Run: ``python benchmarks/bench_envelope.py`` (the built-in ``hmmwv`` set as
the Chrono tire, or ``--chrono FILE.json``).  ``--tires paper`` runs one tire
only, ``--mu 0.2,0.5`` and ``--v0 1,5`` some road friction values and speeds
only, ``--rows FILE.jsonl``
writes every case as it finishes, and ``--table FILE.jsonl ...`` prints the
table of rows written before (e.g. by two runs of one tire each).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections import Counter, defaultdict

import numpy as np

from ocp.problems.braking.envelope import grid, run_case
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.params.tires import load_tire


def tires(chrono: str | None) -> dict:
    """Tire label -> parameters: the paper's and a Chrono set."""
    out = {"paper": paper_tire()}
    try:
        out["chrono"] = load_tire(chrono or "hmmwv")
    except Exception as err:  # no Chrono set here: say so, run the paper tire
        print(f"no Chrono set ({err}); the paper tire only")
    return out


def run(sets: dict, names: list[str], rows_path: str | None, mus=None, speeds=None) -> list:
    """Every case of the grid for the named tires (and speeds); rows also appended to
    ``rows_path``."""
    car, rows = paper_quarter_car(), []
    out = open(rows_path, "a") if rows_path else None
    try:
        for case in grid(tuple(names), mus):
            if speeds is not None and case.problem.v0 not in speeds:
                continue
            row = run_case(case, sets[case.tire], car)
            p = case.problem
            row.update(tire=case.tire, rate="off" if p.rate is None else f"{p.rate:g}")
            rows.append(row)
            print(f"{row['verdict']:8s} {row['case']:45s} {row['time_s']:6.1f} s", flush=True)
            if out:
                out.write(json.dumps(row, default=str) + "\n")
                out.flush()
    finally:
        if out:
            out.close()
    return rows


def table(rows: list[dict]) -> str:
    """The per-class table, the refusals by reason and the failures."""
    classes: dict[tuple, list[dict]] = defaultdict(list)
    for r in rows:
        kind = "refused" if r["verdict"] == "refused" else r["limit"]
        classes[r["tire"], r["case"].split("-mu")[1].split("-")[0], r["rate"], kind].append(r)
    lines = [
        f"{'class (tire, mu, rate, limit)':34s} {'cases':>5s} {'solved':>6s} {'refused':>7s}"
        f" {'ok %':>6s} {'worst d/bound':>13s} {'worst d/baseline':>16s} {'time s':>7s}"
    ]
    for key, group in sorted(classes.items()):
        solved = [r for r in group if r["verdict"] == "solved"]
        refused = [r for r in group if r["verdict"] == "refused"]
        bound = max((r["to_bound"] for r in solved), default=math.nan)
        base = max((r["to_baseline"] for r in solved), default=math.nan)
        t = sum(r["time_s"] for r in group)
        ok = len(solved) + len(refused)
        lines.append(
            f"{', '.join(key):34s} {len(group):5d} {len(solved):6d} {len(refused):7d}"
            f" {100 * ok / len(group):6.1f} {bound:13.4f} {base:16.6f} {t:7.1f}"
        )
    ok = sum(r["verdict"] != "failed" for r in rows)
    lines.append(f"\nall: {ok}/{len(rows)} solved or refused ({100 * ok / len(rows):.1f} %)")
    reasons = Counter(
        r["message"].split(" (")[0].split(":")[1].strip()
        for r in rows
        if r["verdict"] == "refused"
    )
    lines.append("refused by limit: " + ", ".join(f"{k} {n}" for k, n in reasons.items()))
    lines.append(_over_one_solve(rows))
    lines += [f"FAILED {r['case']}: {r['message']}" for r in rows if r["verdict"] == "failed"]
    return "\n".join(lines)


def _over_one_solve(rows: list[dict]) -> str:
    """The search's wall time over one solve of the same case (its first start), per tire.

    ``time_s`` is solve_braking's whole call (baselines, every start, the
    replays); ``first_solve_s`` the first start's IPOPT solve on the user's mesh.
    """
    lines = ["solve_braking wall time / one solve (the first start), solved cases:"]
    for tire in sorted({r["tire"] for r in rows}):
        ratios = [
            r["time_s"] / r["first_solve_s"]
            for r in rows
            if r["tire"] == tire and r["verdict"] == "solved" and r.get("first_solve_s")
        ]
        if not ratios:
            lines.append(f"  {tire}: no rows with first_solve_s")
            continue
        q = np.percentile(ratios, [50, 90, 100])
        lines.append(
            f"  {tire}: median {q[0]:.2f}, p90 {q[1]:.2f}, max {q[2]:.1f} ({len(ratios)} cases)"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--chrono", default=None, help="a Chrono TMeasy .json file")
    parser.add_argument("--tires", default=None, help="comma-separated labels: paper,chrono")
    parser.add_argument("--mu", default=None, help="comma-separated road friction values")
    parser.add_argument("--v0", default=None, help="comma-separated speeds of the grid [m/s]")
    parser.add_argument("--rows", default=None, help="append every case to this JSONL file")
    parser.add_argument("--table", nargs="+", default=None, help="print the table of JSONL files")
    args = parser.parse_args()
    if args.table:
        rows = [json.loads(line) for path in args.table for line in open(path)]
        print(table(rows))
        return
    sets = tires(args.chrono)
    names = list(sets) if args.tires is None else args.tires.split(",")
    start = time.perf_counter()
    mus = None if args.mu is None else tuple(float(m) for m in args.mu.split(","))
    speeds = None if args.v0 is None else tuple(float(v) for v in args.v0.split(","))
    rows = run(sets, names, args.rows, mus, speeds)
    print("\n" + table(rows) + f"\n{time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
