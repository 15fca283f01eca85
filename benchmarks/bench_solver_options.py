"""Benchmark: IPOPT options (and tire smoothing) against the defaults, one solve per envelope case.

Run: ``python benchmarks/bench_solver_options.py --variant alpha_for_y=min
[--variant mu_init=1e-9 ...] [--tires paper,chrono] [--speeds 1,5,20] [--out rows.json]``.

Each ``--variant`` is a comma-separated list of ``name=value``: an IPOPT
option (passed through :attr:`ocp.core.options.SolverOptions.ipopt`), a
field of :class:`~ocp.core.options.SolverOptions` (``mu_init``,
``perturb_dec_fact``, ``mumps_pivot_order``, ... given as ``opt.NAME``), or a
field of the tire (``tire.eps_s``).  Over the envelope's grid
(:mod:`ocp.problems.braking.envelope`; the cases the physics refuses are
left out) every case is solved once on the default mesh (N = 60) from the
slip controller's start (the linear one where the controller's car does not
stop), by the defaults (the baseline) and then by every variant, in turn,
in one process, each with its own :class:`~ocp.problems.braking.solve.BrakingSolver`
per tire and rate limit.  This is one solve, not the search
(:func:`~ocp.problems.braking.robust.solve_braking`): the measure of whether
an option makes IPOPT itself converge in fewer iterations or less time.

Printed per variant: the cases both solve, those only one solves, the sum and
the median of the iterations and of IPOPT's time over the cases both solve
(the baseline's over the variant's as the ratio), how many cases take fewer
or more iterations, and the distances equal within 1e-6 relative, shorter,
longer, with the largest relative difference.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import fields, replace

import numpy as np
from table import print_table, row

from ocp.core.options import SolverOptions
from ocp.problems.braking.envelope import grid, with_mu
from ocp.problems.braking.problem import CannotStopError, check_can_stop
from ocp.problems.braking.solve import BrakingSolver
from tmeasy_sym.errors import SimulationError
from tmeasy_sym.files import atomic_write
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.params.tires import load_tire

#: Relative difference within which two distances count as equal.
EQUAL = 1e-6
_OPTION_FIELDS = {f.name for f in fields(SolverOptions)}


def _value(text: str):
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def parse_variant(spec: str) -> dict:
    """``"a=1,opt.mu_init=1e-9,tire.eps_s=1e-3"`` -> the variant's IPOPT options (a), its
    SolverOptions fields (mu_init) and tire fields (eps_s), and its label."""
    out: dict = {"label": spec, "ipopt": [], "options": {}, "tire": {}}
    for item in filter(None, (s.strip() for s in spec.split(","))):
        name, sep, text = item.partition("=")
        if not sep or not name or not text:
            raise SystemExit(f"--variant {spec!r}: {item!r} is not name=value")
        value = _value(text)
        if name.startswith("tire."):
            out["tire"][name[5:]] = float(value)
        elif name.startswith("opt."):
            if name[4:] not in _OPTION_FIELDS:
                raise SystemExit(f"--variant {spec!r}: {name[4:]!r} is no SolverOptions field")
            out["options"][name[4:]] = value
        else:
            out["ipopt"].append((name, value))
    return out


def solve_once(case, tire, car, solvers: dict, key, options: SolverOptions) -> dict:
    """One solve of ``case`` from the slip controller's start (the linear one as the search)."""
    problem = case.problem
    if key not in solvers:
        solvers[key] = BrakingSolver(tire, rate_limited=problem.rate_limited, solver=options)
    bs = solvers[key]
    try:
        r = bs.solve(problem, tire=tire, car=car, guess="slip_controller")
    except SimulationError:  # the controller's car did not stop
        r = bs.solve(problem, tire=tire, car=car, guess="linear")
    return {"success": bool(r.success), "status": r.status, "iterations": r.iterations,
            "solve_s": r.solve_time_s, "distance_m": r.stopping_distance_m}  # fmt: skip


def run(cases, sets: dict, car, variants: list[dict]) -> list[dict]:
    """Per case the baseline's solve and every variant's (module docstring)."""
    solvers: dict = {}
    rows, started = [], time.perf_counter()
    base = SolverOptions(throw=False)
    for i, case in enumerate(cases):
        tire = with_mu(sets[case.tire], case.mu)
        out = {"case": case.label, "tire": case.tire}
        try:
            check_can_stop(case.problem, tire, car)
        except CannotStopError as err:
            rows.append({**out, "refused": err.limit})
            continue
        key = (case.tire, case.problem.rate_limited)
        out["baseline"] = solve_once(case, tire, car, solvers, ("base", *key), base)
        for k, v in enumerate(variants):
            options = replace(base, ipopt=tuple(v["ipopt"]), **v["options"])
            own = replace(tire, **v["tire"]) if v["tire"] else tire
            out[f"v{k}"] = solve_once(case, own, car, solvers, (k, *key), options)
        rows.append(out)
        if (i + 1) % 40 == 0:
            print(
                f"  {i + 1}/{len(cases)} cases, {time.perf_counter() - started:.0f} s", flush=True
            )
    return rows


def summary(rows: list[dict], variants: list[dict]) -> list[dict]:
    """Table rows per variant (module docstring)."""
    run_ = [r for r in rows if "refused" not in r]
    out = []
    for k, v in enumerate(variants):
        key, label = f"v{k}", v["label"]
        both = [r for r in run_ if r["baseline"]["success"] and r[key]["success"]]
        only_b = sum(r["baseline"]["success"] and not r[key]["success"] for r in run_)
        only_v = sum(r[key]["success"] and not r["baseline"]["success"] for r in run_)
        it = {w: np.array([r[w]["iterations"] for r in both]) for w in ("baseline", key)}
        t = {w: np.array([r[w]["solve_s"] for r in both]) for w in ("baseline", key)}
        rel = np.array([r[key]["distance_m"] / r["baseline"]["distance_m"] - 1.0 for r in both])
        worst = float(rel[np.argmax(np.abs(rel))]) if rel.size else 0.0
        out += [
            row(f"{label}: solved by both ({only_b} baseline only, {only_v} variant only)",
                len(both), "cases"),
            row(f"{label}: iterations, sum", int(it[key].sum()), "it", int(it["baseline"].sum())),
            row(f"{label}: iterations, median", float(np.median(it[key])), "it",
                float(np.median(it["baseline"]))),
            row(f"{label}: fewer / more iterations", int(np.sum(it[key] < it["baseline"])),
                "cases", None, None, f"more: {int(np.sum(it[key] > it['baseline']))}"),
            row(f"{label}: IPOPT s, sum", float(t[key].sum()), "s", float(t["baseline"].sum())),
            row(f"{label}: distances equal within {EQUAL:g}", int(np.sum(np.abs(rel) <= EQUAL)),
                "cases"),
            row(f"{label}: shorter / longer by more", int(np.sum(rel < -EQUAL)), "cases", None,
                None, f"longer: {int(np.sum(rel > EQUAL))}"),
            row(f"{label}: largest relative difference", worst, "-"),
        ]  # fmt: skip
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--variant", action="append", required=True, help="name=value,...")
    parser.add_argument("--tires", default="paper,chrono", help="of paper, chrono (hmmwv)")
    parser.add_argument("--speeds", default=None, help="comma-separated v0 (default the grid's)")
    parser.add_argument("--out", default=None, help="write the rows as JSON")
    args = parser.parse_args()
    variants = [parse_variant(s) for s in args.variant]
    sets = {"paper": paper_tire(), "chrono": load_tire("hmmwv")}
    names = tuple(n for n in args.tires.split(",") if n)
    speeds = None if args.speeds is None else {float(v) for v in args.speeds.split(",")}
    cases = [c for c in grid(names) if speeds is None or c.problem.v0 in speeds]
    started = time.perf_counter()
    rows = run(cases, sets, paper_quarter_car(), variants)
    if args.out:
        with atomic_write(args.out) as f:
            json.dump(rows, f, indent=1, default=str)
    print_table(summary(rows, variants), title="solver options against the defaults (one solve)")
    print(f"{len(cases)} cases in {time.perf_counter() - started:.0f} s")


if __name__ == "__main__":
    main()
