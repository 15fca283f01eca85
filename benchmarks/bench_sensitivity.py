"""Benchmark: hill sensitivities by IDAS forward sensitivities against finite differences.

Both sides must reach the same accuracy: every derivative of the stop time,
stop position, oscillation frequency and creep velocity in vN and cx within
1e-4 relative of a reference (forward sensitivities at reltol 1e-12).  The
cheapest settings that do so were measured: forward sensitivities already at
reltol 1e-8; central differences need reltol 1e-12 and relative steps of
2e-3 for vN and 5e-4 for cx (the step error O(h^2), large for the creep's
weak dependence on cx, against the integration noise over h, large for the
stop position's weak dependence on vN: no single step serves both).  The
benchmark times both in this process, checks the accuracy, and adds the
all-parameter case (one forward run against 2 x 20 re-simulations), the
batched sweep (``map(n, "thread", 2)`` against one point at a time) and, when
the ocp package solves, the post-optimal braking sensitivity (one solve and
lam_p) against central differences of warm-started re-solves (one solve and
2 re-solves per parameter), both with the same base solve.

Run: ``python benchmarks/bench_sensitivity.py`` (``--quick`` for one repetition).
"""

from __future__ import annotations

import argparse
import dataclasses
import time

from table import print_table, row

from studies.batch import hill_batch
from studies.finite_differences import central_differences, hill_values
from studies.hill_sensitivity import hill_sensitivities
from studies.options import SensitivityOptions, model_names
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire

OUTPUTS = ("stop_time_s", "stop_position_m", "oscillation_frequency_hz", "creep_velocity_mm_s")
NAMES = ("vN", "cx")
ACCURACY = 1e-4
SENS = SensitivityOptions(reltol=1e-8, abstol=1e-10)
FD = SensitivityOptions(reltol=1e-12, abstol=1e-14)
FD_STEPS = {"vN": 2e-3, "cx": 5e-4}


def _best(f, repeats: int):
    best, out = float("inf"), None
    for _ in range(repeats):
        start = time.perf_counter()
        out = f()
        best = min(best, time.perf_counter() - start)
    return best, out


def _error(derivatives: dict, reference) -> float:
    return max(
        abs(derivatives[k][n] - reference.derivative(k, n)) / abs(reference.derivative(k, n))
        for k in OUTPUTS
        for n in NAMES
    )


def _row(name, value, unit, baseline, target, met):
    return row(name, value, unit, baseline, target=target, met=met)


def _differences(tire, car) -> dict:
    out: dict = {}
    for name, step in FD_STEPS.items():
        fd = central_differences(
            lambda t, c: hill_values(t, c, options=FD), tire, car, (name,), step=step
        )
        for key, value in fd.items():
            out.setdefault(key, {}).update(value)
    return out


def _hill_rows(tire, car, repeats: int) -> list[dict]:
    reference = hill_sensitivities(
        tire=tire,
        car=car,
        parameters=NAMES,
        linearized=False,
        options=SensitivityOptions(reltol=1e-12, abstol=1e-14),
    )
    hill_sensitivities(tire=tire, car=car, parameters=NAMES, linearized=False, options=SENS)
    t_sens, sens = _best(
        lambda: hill_sensitivities(
            tire=tire, car=car, parameters=NAMES, linearized=False, options=SENS
        ),
        repeats,
    )
    t_fd, fd = _best(lambda: _differences(tire, car), repeats)
    sens_d = {k: {n: sens.derivative(k, n) for n in NAMES} for k in OUTPUTS}
    e_sens, e_fd = _error(sens_d, reference), _error(fd, reference)
    return [
        _row(
            "hill d/d(vN, cx): forward sens (rtol 1e-8)",
            t_sens,
            "s",
            t_fd,
            ">= 1x vs FD",
            t_fd >= t_sens,
        ),
        _row(
            "  max rel. error, forward sensitivities",
            e_sens,
            "-",
            None,
            f"<= {ACCURACY:g}",
            e_sens <= ACCURACY,
        ),
        _row(
            "  max rel. error, central FD (rtol 1e-12)",
            e_fd,
            "-",
            None,
            f"<= {ACCURACY:g}",
            e_fd <= ACCURACY,
        ),
    ]


def _all_parameter_rows(tire, car, repeats: int) -> list[dict]:
    names = model_names(tire)
    hill_sensitivities(tire=tire, car=car, parameters=names, linearized=False, options=SENS)
    t_sens, _ = _best(
        lambda: hill_sensitivities(
            tire=tire, car=car, parameters=names, linearized=False, options=SENS
        ),
        repeats,
    )
    t_one, _ = _best(lambda: hill_values(tire, car, options=FD), repeats)
    t_fd = 2 * len(names) * t_one
    return [
        _row(
            f"hill d/d(all {len(names)}): forward sens",
            t_sens,
            "s",
            t_fd,
            ">= 5x vs FD",
            t_fd >= 5 * t_sens,
        )
    ]


def _batch_rows(tire, car) -> list[dict]:
    points = [(dataclasses.replace(tire, vN=v), car) for v in (0.002, 0.01, 0.05, 0.2)]
    hill_batch(points[:2], parameters=("vN",), chunk=2, progress=False)
    start = time.perf_counter()
    hill_batch(points, parameters=("vN",), chunk=4, progress=False)
    t_map = time.perf_counter() - start
    start = time.perf_counter()
    hill_batch(points, parameters=("vN",), chunk=1, progress=False)
    t_loop = time.perf_counter() - start
    return [_row("sweep of 4 points: map(4, 'thread', 2)", t_map, "s", t_loop, "report", True)]


def _braking_rows(tire, car) -> list[dict]:
    try:
        from studies.braking import braking_problem, braking_sensitivities
        from studies.braking_sweep import resolve_differences
    except ImportError as err:
        return [_row(f"braking: not available ({err})", float("nan"), "s", None, "-", False)]
    problem = braking_problem()
    braking_sensitivities(tire=tire, car=car, problem=problem, parameters=NAMES)  # builds
    rows = []
    for names in (NAMES, model_names(tire)):
        start = time.perf_counter()
        result = braking_sensitivities(tire=tire, car=car, problem=problem, parameters=names)
        t_sens = time.perf_counter() - start
        start = time.perf_counter()
        fd = resolve_differences(tire=tire, car=car, problem=problem, parameters=names)
        t_fd = time.perf_counter() - start
        label = "vN, cx" if names == NAMES else f"all {len(names)}"
        rows.append(
            _row(
                f"braking d/d({label}): lam_p, solve incl.",
                t_sens,
                "s",
                t_fd,
                ">= 1x vs re-solves",
                t_fd >= t_sens,
            )
        )
    error = max(
        abs(result.derivative("stopping_distance_m", n) - fd[n]) / abs(fd[n]) for n in NAMES
    )
    rows.append(
        _row(
            "  max rel. deviation lam_p vs re-solves", error, "-", None, "<= 0.001", error <= 1e-3
        )
    )
    return rows


def run(quick: bool = False) -> list[dict]:
    """Rows {benchmark, value, unit, baseline, ratio, target, met}."""
    tire, car = paper_tire(), paper_quarter_car()
    repeats = 1 if quick else 3
    rows = _hill_rows(tire, car, repeats)
    rows += _all_parameter_rows(tire, car, repeats)
    rows += _batch_rows(tire, car)
    rows += _braking_rows(tire, car)
    return rows


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    print_table(run(parser.parse_args().quick))
