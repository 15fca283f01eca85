"""Run every benchmark of the project and print one table.

Each ``bench_*.py`` here exposes ``run(quick: bool) -> list[dict]`` with rows
{benchmark, value, unit, baseline, ratio, target, met}; its baseline is run
in the same process, so the ratios do not depend on the machine's speed.

Run: ``python benchmarks/run_all.py [--quick] [--only hill,codegen,...]``.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time

from table import print_table

SUITES = {
    "hill": "bench_hill",
    "ocp": "bench_ocp",
    "codegen": "bench_codegen",
    "sensitivity": "bench_sensitivity",
    "realtime": "bench_realtime",
    "cache": "bench_cache",
    "vehicle": "bench_vehicle",
    "batch": "bench_batch",
    "fit": "bench_fit",
    "constraints": "bench_constraints",
}


def main(argv: list[str] | None = None) -> int:
    """Run the chosen suites; the exit status is 1 when a target is missed."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repetitions")
    parser.add_argument("--only", default=",".join(SUITES), help="comma-separated suites")
    args = parser.parse_args(argv)
    chosen = [name.strip() for name in args.only.split(",") if name.strip()]
    unknown = sorted(set(chosen) - set(SUITES))
    if unknown:
        parser.error(f"--only: unknown suite(s) {', '.join(unknown)}; known: {', '.join(SUITES)}")
    rows = []
    for name in chosen:
        start = time.perf_counter()
        suite_rows = importlib.import_module(SUITES[name]).run(quick=args.quick)
        print(f"[{name}: {time.perf_counter() - start:.1f} s]", file=sys.stderr)
        rows += [{**row, "benchmark": f"{name}: {row['benchmark']}"} for row in suite_rows]
    print_table(rows)
    return 1 if any(row.get("met") is False for row in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
