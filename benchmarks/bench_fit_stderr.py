"""Standard errors of tmeasy fit against a Monte Carlo refit (docs/model/fit.md#standard-errors).

Fits the HMMWV .tir file, takes the fitted model's own forces Fx, Fy at the
fit's rows, adds Gaussian noise of 1 % of each (quantity, load) group's peak,
refits for ``--seeds`` seeds and compares, per characteristic value, the
spread of the refitted values (sample standard deviation) with the median of
the predicted standard errors (the Gauss-Newton covariance at each optimum,
and where a value lies near the fit's box, the spread of the linearized
estimate cut off at it: :mod:`tmeasy_sym.fit.stats`; over the seeds that give
one: an unidentified value gets none, counted in the "no stderr" column); and
for the values whose error is more than 1.5 times that with the values at a
bound held there (``conditional_stderr``), the median of that held error over
the observed spread ("held ratio"), and in how many seeds.

    python benchmarks/bench_fit_stderr.py --seeds 50

Prints one line per value: name, predicted, observed, their ratio, the seeds
without a stderr, and the largest ratio (or its inverse) over the identified
values.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from tmeasy_sym.fit import fit_tire
from tmeasy_sym.fit.data import FitData
from tmeasy_sym.fit.model import CHARACTERISTIC
from tmeasy_sym.fit.solve import residual_layout
from tmeasy_sym.params.io_tir import tir_path


def noisy(data: FitData, model: dict, seed: int, level: float) -> FitData:
    """``data`` with the values replaced by ``model`` plus noise of ``level`` x group peak."""
    rng = np.random.default_rng(seed)
    values = {"Fx": np.array(model["Fx"], float), "Fy": np.array(model["Fy"], float)}
    values["Mz"] = np.full(data.sx.size, np.nan)
    res = residual_layout(dataclasses.replace(data, values=values))
    for q in ("Fx", "Fy"):
        pick = res.quantity == q
        values[q][res.row[pick]] += level * res.scale[pick] * rng.standard_normal(pick.sum())
    return dataclasses.replace(data, values=values, vertical={}, notes=[])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=50)
    parser.add_argument("--noise", type=float, default=0.01)
    args = parser.parse_args()
    started = time.perf_counter()
    base = fit_tire(tir_path("HMMWV_Pac02Tire.tir"))
    truth = {"Fx": base.model["Fx"], "Fy": base.model["Fy"]}
    values, predicted, free = [], [], []
    for seed in range(args.seeds):
        result = fit_tire(noisy(base.data, truth, seed, args.noise), base=base.tire)
        values.append([result.parameters[n]["value"] for n in CHARACTERISTIC])
        predicted.append([result.parameters[n]["stderr"] or np.nan for n in CHARACTERISTIC])
        free.append([result.conditional_stderr.get(n, np.nan) for n in CHARACTERISTIC])
    observed = np.std(np.array(values), axis=0, ddof=1)
    predicted = np.array(predicted)
    held = np.sum(np.isnan(predicted), axis=0)  # at a bound (or unidentified): no stderr
    median = [
        np.median(c[np.isfinite(c)]) if np.isfinite(c).any() else np.nan for c in predicted.T
    ]
    free = np.array(free)  # the errors with the values at a bound held there
    conditional = [
        np.median(c[np.isfinite(c)]) if np.isfinite(c).any() else np.nan for c in free.T
    ]
    worst = 1.0
    print(
        f"{'name':8s} {'predicted':>12s} {'observed':>12s} {'ratio':>7s} {'no stderr':>9s}"
        f" {'held ratio':>10s} {'seeds':>5s}"
    )
    for name, p, o, h, c, k in zip(
        CHARACTERISTIC, median, observed, held, conditional, np.isfinite(free).sum(axis=0),
        strict=True,
    ):  # fmt: skip
        ratio = p / o if o > 0 else np.nan
        if np.isfinite(ratio):
            worst = max(worst, ratio, 1.0 / ratio)
        extra = f" {c / o:10.3f} {k:5d}" if k else ""
        print(f"{name:8s} {p:12.5g} {o:12.5g} {ratio:7.3f} {h:9d}{extra}")
    print(f"seeds {args.seeds}, noise {args.noise:g} of the peak: largest factor {worst:.3f}")
    print(f"wall time {time.perf_counter() - started:.1f} s")


if __name__ == "__main__":
    main()
