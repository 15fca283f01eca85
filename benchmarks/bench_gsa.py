"""Benchmark of the global sensitivity study (studies.gsa) on Dask.

1. Scaling: the same Morris study (hill creep and stopping distance over
   four inputs) on a LocalCluster of 1 and of 2 one-thread worker processes,
   after a warm-up study that makes every worker build its solvers; solves
   per second and the scaling efficiency (rate with 2 / (2 * rate with 1)).
2. Memory: the resident set of each worker after the runs.
3. Cost at equal accuracy of the ranking: Morris, Sobol and DGSM of the creep
   over six inputs at growing sizes; the cheapest size of each whose top-3
   ranking equals the reference (the largest Sobol's ST ranking), in samples
   and in seconds of this process.
4. The fast path: the Morris study of the creep over four inputs in this
   process (one worker), its hill samples by IDAS (``hill_method="idas"``,
   the path before) and by the compiled RODAS (``"auto"``), after a warm-up
   study of each; samples per second of both (target >= 5x), the largest
   relative difference of the creep values, and each input's mu_star of the
   new path against the old one's confidence interval.

Usage: python benchmarks/bench_gsa.py [--quick] [--fast-only]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from table import print_table, row

from studies.gsa import make_study, run_study
from studies.gsa.methods import ranking
from studies.gsa.runner import dask_client
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire

TIRE, CAR = paper_tire(), paper_quarter_car()
SCALING_INPUTS = ["vN", "cx", "m", "dx"]
RANKING_INPUTS = ["vN", "m", "dFx0", "cx", "dx", "Theta"]


def _study(method, n, outputs, params, seed=0):
    return make_study(
        method=method, outputs=outputs, params=params, tire=TIRE, car=CAR, n=n, seed=seed
    )


def scaling(trajectories: int, root: Path) -> list[dict]:
    """Solves per second on 1 and 2 workers, and the workers' memory."""
    outputs = ["creep_velocity_mm_s", "stopping_distance_m"]
    study = _study("morris", trajectories, outputs, SCALING_INPUTS)
    warm = _study("morris", 2, outputs, SCALING_INPUTS, seed=99)
    rates, rows, results = {}, [], {}
    for k in (1, 2):
        with dask_client(k, None) as client:
            address = client.scheduler_info()["address"]
            run_study(warm, root / f"warm{k}", scheduler=address, progress=False)
            start = time.perf_counter()
            results[k] = run_study(study, root / f"run{k}", scheduler=address, progress=False)
            wall = time.perf_counter() - start
            solves = study.samples * len(outputs)
            rates[k] = solves / wall
            rss = client.run(_rss)
        rows.append(row(f"solves per second, {k} worker(s) ({solves} solves)", rates[k], "1/s"))
        for worker, value in sorted(rss.items()):
            rows.append(
                row(f"  memory of worker {worker.split(':')[-1]} after the runs", value, "MiB")
            )
    efficiency = rates[2] / (2 * rates[1])
    rows.append(row("scaling efficiency rate(2)/(2 rate(1))", efficiency, "-", target=">= 0.8",
                    met=efficiency >= 0.8))  # fmt: skip
    same = results[1].to_dict() == results[2].to_dict()
    rows.append(row("indices bitwise equal on 1 and 2 workers", float(same), "-", met=same))
    return rows


def _rss() -> float:
    import psutil

    return psutil.Process().memory_info().rss / 2**20


def ranking_cost(sizes: dict, root: Path) -> list[dict]:
    """Samples and seconds for each method to reach the reference top-3 ranking."""
    out = "creep_velocity_mm_s"
    runs = {}
    for method, ns in sizes.items():
        for n in ns:
            study = _study(method, n, [out], RANKING_INPUTS)
            start = time.perf_counter()
            res = run_study(study, root / f"{method}{n}", progress=False)
            indices = res.to_dict()[out]
            runs[method, n] = (
                study.samples,
                time.perf_counter() - start,
                ranking(method, indices),
            )
    reference = runs["sobol", max(sizes["sobol"])][2][:3]
    rows = [row(f"reference top 3 (Sobol ST, N = {max(sizes['sobol'])}): "
                + ", ".join(reference), 0.0, "-")]  # fmt: skip
    for method, ns in sizes.items():
        hit = next((n for n in ns if runs[method, n][2][:3] == reference), None)
        for n in ns:
            samples, wall, order = runs[method, n]
            mark = " <- first equal" if n == hit else ""
            name = f"{method} n={n}: {samples} samples, top 3 {','.join(order[:3])}{mark}"
            rows.append(row(name[:58], wall, "s"))
    return rows


def fast_path(trajectories: int, root: Path) -> list[dict]:
    """Samples per second of the Morris creep study on the IDAS and the RODAS path."""
    from studies.gsa.store import Store

    out = "creep_velocity_mm_s"
    rates, indices, values = {}, {}, {}
    for method in ("idas", "auto"):
        warm = make_study(method="morris", outputs=[out], params=SCALING_INPUTS, tire=TIRE,
                          car=CAR, n=2, seed=99, hill_method=method)  # fmt: skip
        run_study(warm, root / f"fast-warm-{method}", progress=False)
        study = make_study(method="morris", outputs=[out], params=SCALING_INPUTS, tire=TIRE,
                           car=CAR, n=trajectories, hill_method=method)  # fmt: skip
        start = time.perf_counter()
        result = run_study(study, root / f"fast-{method}", progress=False)
        rates[method] = study.samples / (time.perf_counter() - start)
        indices[method] = result.to_dict()[out]
        rows = Store(root / f"fast-{method}").read_rows()
        values[method] = [r["outputs"][out]["value"] for r in rows]
    ratio = rates["auto"] / rates["idas"]
    old, new = values["idas"], values["auto"]
    both = [(a, b) for a, b in zip(old, new, strict=True) if a is not None and b is not None]
    rel = max(abs(b - a) / abs(a) for a, b in both) if both else float("nan")
    samples = len(old)
    new_rate = "morris creep, RODAS samples per second (the default)"
    rows = [
        row(f"morris creep, IDAS samples per second ({samples} samples)", rates["idas"], "1/s"),
        row(new_rate, rates["auto"], "1/s", rates["idas"], ratio, ">= 5x", ratio >= 5.0),
        row(f"  creep values compared ({len(both)} of {samples})", rel, "rel",
            target="<= 1e-6", met=rel <= 1e-6),
    ]  # fmt: skip
    for name, idx in indices["idas"].items():
        new_mu = indices["auto"][name]["mu_star"]
        gap = abs(new_mu - idx["mu_star"])
        inside = gap <= idx["mu_star_conf"]
        label = f"  mu_star({name}) RODAS - IDAS (IDAS CI {idx['mu_star_conf']:.3g})"
        rows.append(row(label, gap, "mm/s", target="<= CI", met=inside))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller studies")
    parser.add_argument("--fast-only", action="store_true", help="only the fast-path rows")
    args = parser.parse_args()
    trajectories = 4 if args.quick else 8
    sizes = {"morris": [2, 4, 8], "sobol": [4, 8, 16], "dgsm": [4, 8, 16]}
    if args.quick:
        sizes = {"morris": [2, 4], "sobol": [4, 8], "dgsm": [4, 8]}
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        title = "gsa in one process: the hill samples by IDAS and by the compiled RODAS"
        print_table(fast_path(trajectories, root), title=title)
        if args.fast_only:
            return
        print_table(scaling(trajectories, root), title="gsa on a LocalCluster: scaling, memory")
        print_table(ranking_cost(sizes, root), title="gsa: cost of the creep's top-3 ranking")


if __name__ == "__main__":
    main()
