"""Benchmark: the two-track stop from an empty kernel cache, -O0 pieces against -O2.

Run: ``python benchmarks/bench_two_track_compile.py [--v0 20] [--levels O0,O2]``.

For each optimization level of the large kernels (``$TMEASY_LARGE_KERNEL_LEVEL``,
:mod:`ocp.core.structured`; O0 is the default, O2 how they were built before) the
command ``tmeasy braking --vehicle two-track --v0 V0 --json`` runs twice in a
fresh process, each level with an empty kernel cache of its own:

1. **cold**: the wall time of the whole command (compile included), the peak
   of the summed resident memory of its process tree (the Python process and
   its compilers; /proc sampled every 50 ms) and the compile time the notes
   report;
2. **warm**: the same command again, which finds the libraries: its
   ``solve_time_s`` is the per-solve cost of that level's code.

The ratios are against the first level given that is not O0 (the baseline,
O2 by default), measured in the same run.  Issue 25's targets: the cold run
within 45 s and 1 GB.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from table import print_table, row

PAGE = os.sysconf("SC_PAGE_SIZE")


def _tree(pid: int) -> list[int]:
    """``pid`` and its descendants (from /proc/*/stat)."""
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        parent = int(stat[stat.rindex(")") + 2 :].split()[1])
        children.setdefault(parent, []).append(int(entry.name))
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        out.append(p)
        todo.extend(children.get(p, []))
    return out


def _rss(pids: list[int]) -> int:
    total = 0
    for p in pids:
        try:
            total += int(Path(f"/proc/{p}/statm").read_text().split()[1]) * PAGE
        except (OSError, IndexError, ValueError):
            pass
    return total


def run_command(v0: float, level: str, cache: Path) -> dict:
    """One run of the two-track stop: wall time, peak tree RSS, the JSON, the notes."""
    env = dict(os.environ, TMEASY_KERNEL_CACHE=str(cache), TMEASY_LARGE_KERNEL_LEVEL=level)
    command = [sys.executable, "-m", "tmeasy_sym", "braking", "--vehicle", "two-track",
               "--v0", str(v0), "--json"]  # fmt: skip
    start = time.perf_counter()
    process = subprocess.Popen(
        command, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    peak = [0]
    done = threading.Event()

    def sample() -> None:
        while not done.is_set():
            peak[0] = max(peak[0], _rss(_tree(process.pid)))
            done.wait(0.05)

    sampler = threading.Thread(target=sample, daemon=True)
    sampler.start()
    out, err = process.communicate()
    wall = time.perf_counter() - start
    done.set()
    sampler.join()
    if process.returncode != 0:
        raise SystemExit(f"level {level}: exit {process.returncode}: {err.strip()[-500:]}")
    compiled = sum(float(s) for s in re.findall(r"compiled .* in ([0-9.]+) s", err))
    return {"wall": wall, "peak": peak[0], "compile": compiled, "summary": json.loads(out)}


def run(quick: bool = False, v0: float = 20.0, levels: tuple[str, ...] = ("O0", "O2")) -> list:
    """The rows of the benchmark (``quick`` is accepted for run_all's sake: one run per level)."""
    results = {}
    for level in levels:
        with tempfile.TemporaryDirectory(prefix="bench-two-track-") as folder:
            cache = Path(folder) / "kernels"
            cold = run_command(v0, level, cache)
            warm = run_command(v0, level, cache)
        results[level] = (cold, warm)
        s, solve = cold["summary"], warm["summary"]["solve_time_s"]
        print(f"{level}: cold {cold['wall']:.1f} s (compile {cold['compile']:.1f} s), "
              f"peak {cold['peak'] / 1e6:.0f} MB, warm solve {solve:.2f} s, "
              f"distance {s['stopping_distance_m']:.9f} m, {s['iterations']} iterations",
              file=sys.stderr)  # fmt: skip
    base = next((lv for lv in levels if lv != "O0"), None)
    rows = []
    for level, (cold, warm) in results.items():
        ref = results.get(base) if base and level != base else None
        rows.append(row(f"two-track stop, empty cache, -{level}: wall", cold["wall"], "s",
                        ref[0]["wall"] if ref else None,
                        target="<= 45 s" if level == "O0" else None,
                        met=cold["wall"] <= 45.0 if level == "O0" else None))  # fmt: skip
        rows.append(row(f"  -{level}: peak RSS of the process tree", cold["peak"] / 1e6, "MB",
                        ref[0]["peak"] / 1e6 if ref else None,
                        target="<= 1000 MB" if level == "O0" else None,
                        met=cold["peak"] <= 1e9 if level == "O0" else None))  # fmt: skip
        rows.append(row(f"  -{level}: compile time (notes)", cold["compile"], "s",
                        ref[0]["compile"] if ref else None))  # fmt: skip
        solve = warm["summary"]["solve_time_s"]
        rows.append(row(f"  -{level}: solve time, warm cache", solve, "s",
                        ref[1]["summary"]["solve_time_s"] if ref else None))  # fmt: skip
    if base and "O0" in results:
        a = results["O0"][0]["summary"]["stopping_distance_m"]
        b = results[base][0]["summary"]["stopping_distance_m"]
        rows.append(row(f"  |distance(-O0) - distance(-{base})|", abs(a - b), "m",
                        target="<= 1e-6 m", met=abs(a - b) <= 1e-6))  # fmt: skip
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--v0", type=float, default=20.0)
    parser.add_argument("--levels", default="O0,O2", help="comma-separated, e.g. O0,O1,O2")
    args = parser.parse_args()
    levels = tuple(x.strip() for x in args.levels.split(",") if x.strip())
    print_table(run(v0=args.v0, levels=levels), title="two-track compile")


if __name__ == "__main__":
    main()
