"""Benchmark: tmeasy fit with its row Functions compiled, against CasADi's virtual machine.

For each shipped .tir file and convention, ``fit_tire`` twice in this
process: with ``jit=False`` (the baseline: every row evaluated by CasADi's
virtual machine) and with ``jit=True`` (the row Functions compiled,
:mod:`tmeasy_sym.fit.kernels`), each best of ``--repeat`` runs after one
warm-up run that compiles the kernels into the cache (its time is printed
as the cold run).  The target is issue 28's: a fit in at most 10 s of wall
time on a quiet 2-core machine.  Both runs must give the same parameters;
the script says so per row.

    python benchmarks/bench_fit.py [--files HMMWV,mf_185] [--conventions paper,chrono8]
        [--repeat 2]

The kernels go to the cache folder ($TMEASY_KERNEL_CACHE); point it at an
empty folder to see the first run a user has.
"""

from __future__ import annotations

import argparse
import time

from table import print_table, row

from tmeasy_sym.fit import fit_tire
from tmeasy_sym.params.io_tir import tir_path

FILES = {
    "HMMWV": "HMMWV_Pac02Tire.tir",
    "mf_185": "mf_185_80R14.tir",
    "G275": "335_65R22_5_G275MSA_40psi.tir",
    "Sedan": "Sedan_Pac02Tire.tir",
}
TARGET_S = 10.0


def timed(path, convention: str, jit) -> tuple[float, object]:
    started = time.perf_counter()
    result = fit_tire(path, convention=convention, jit=jit)
    return time.perf_counter() - started, result


def bench(name: str, convention: str, repeat: int) -> list[dict]:
    path = tir_path(FILES[name])
    cold, _ = timed(path, convention, True)  # compiles the kernels (once per machine)
    compiled = [timed(path, convention, True) for _ in range(repeat)]
    vm = [timed(path, convention, False) for _ in range(repeat)]
    best, result = min(compiled, key=lambda t: t[0])
    base, reference = min(vm, key=lambda t: t[0])
    same = result.parameters == reference.parameters
    label = f"{name} {convention}, {result.iterations} it"
    return [
        row(f"{label}: first run (compiles)", cold, "s"),
        row(
            f"{label}: compiled vs VM{'' if same else ' (DIFFERENT RESULT)'}",
            best,
            "s",
            base,
            target=f"<= {TARGET_S:g} s",
            met=best <= TARGET_S and same,
        ),
    ]


def run(quick: bool) -> list[dict]:
    """Rows for ``run_all.py`` (quick: the HMMWV file, both conventions, once)."""
    names = ["HMMWV"] if quick else list(FILES)
    return [r for n in names for c in ("paper", "chrono8") for r in bench(n, c, 1 if quick else 2)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--files", default=",".join(FILES), help=f"of {', '.join(FILES)}")
    parser.add_argument("--conventions", default="paper,chrono8")
    parser.add_argument("--repeat", type=int, default=2)
    args = parser.parse_args()
    names = [n.strip() for n in args.files.split(",") if n.strip()]
    unknown = sorted(set(names) - set(FILES))
    if unknown:
        parser.error(f"--files: unknown {', '.join(unknown)}; known: {', '.join(FILES)}")
    if args.repeat < 1:
        parser.error("--repeat: must be at least 1")
    conventions = [c.strip() for c in args.conventions.split(",") if c.strip()]
    rows = [r for n in names for c in conventions for r in bench(n, c, args.repeat)]
    print_table(rows, title="tmeasy fit (ratio = VM / compiled)")


if __name__ == "__main__":
    main()
