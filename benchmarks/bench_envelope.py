"""Benchmark: the braking OCP over its whole envelope (issue 10, item 8).

Runs every case of :func:`ocp.envelope.grid` (v0, slope, road friction, TBmax,
rate limit; the paper tire and a Chrono set) and prints per class (tire x
rate limit x TBmax) the success rate (solved or rightly refused), the worst
ratio of the distance to the point-mass bound and to the best baseline, and
the wall time.  The baseline of "never worse" is measured in the same run:
both baselines (:mod:`ocp.baselines`) on the same model.

Run: ``python benchmarks/bench_envelope.py --chrono HMMWV_TMeasyTire.json``
(without ``--chrono`` the built-in ``hmmwv`` set is used where it exists,
else only the paper tire).
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict

from ocp.envelope import grid, run_case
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--chrono", default=None, help="a Chrono TMeasy .json file")
    args = parser.parse_args()
    sets, car = tires(args.chrono), paper_quarter_car()
    classes: dict[tuple, list[dict]] = defaultdict(list)
    start = time.perf_counter()
    for case in grid(tuple(sets)):
        row = run_case(case, sets[case.tire], car)
        p = case.problem
        classes[case.tire, "off" if p.rate is None else "20k", p.TBmax].append(row)
        if row["verdict"] == "failed":
            print(f"FAILED {row['case']}: {row['message']}")
    print(
        f"\n{'class (tire, rate, TBmax)':30s} {'cases':>5s} {'solved':>6s} {'refused':>7s}"
        f" {'ok %':>6s} {'worst d/bound':>13s} {'worst d/baseline':>16s} {'time s':>7s}"
    )
    total = ok = 0
    for key, rows in sorted(classes.items(), key=lambda kv: str(kv[0])):
        solved = [r for r in rows if r["verdict"] == "solved"]
        refused = [r for r in rows if r["verdict"] == "refused"]
        bound = max((r["to_bound"] for r in solved), default=float("nan"))
        base = max((r["to_baseline"] for r in solved), default=float("nan"))
        t = sum(r["time_s"] for r in rows)
        total, ok = total + len(rows), ok + len(solved) + len(refused)
        label = f"{key[0]}, {key[1]}, {key[2]:g}"
        print(
            f"{label:30s} {len(rows):5d} {len(solved):6d} {len(refused):7d}"
            f" {100 * (len(solved) + len(refused)) / len(rows):6.1f} {bound:13.4f}"
            f" {base:16.6f} {t:7.1f}"
        )
    print(
        f"\nall: {ok}/{total} solved or refused ({100 * ok / total:.1f} %),"
        f" {time.perf_counter() - start:.0f} s"
    )


if __name__ == "__main__":
    main()
