"""Benchmark: hill sensitivities by IDAS forward sensitivities against finite differences.

Both sides must reach the same accuracy: every derivative of the stop time,
stop position, oscillation frequency and creep velocity in vN and cx within
1e-4 relative of a reference that is not the method under test: central
differences at reltol 1e-13, Richardson-extrapolated from the steps 2h and
h/2 (error O(h^4); the timed differences use h itself), re-simulated with
IDAS (the differences by the compiled RODAS, the default of ``hill_values``,
are timed beside them).  The
cheapest settings that do so were measured: forward sensitivities already at
reltol 1e-8; central differences need reltol 1e-12 and relative steps of
2e-3 for vN and 5e-4 for cx (the step error O(h^2), large for the creep's
weak dependence on cx, against the integration noise over h, large for the
stop position's weak dependence on vN: no single step serves both).  The
benchmark times both in this process by the same protocol (best of k runs),
checks the accuracy, and adds the all-parameter case (one forward run
against the 2 x 20 re-simulations, measured), the batched sweep
(``map(n, "thread", 2)`` against one point at a time; its events by the
compiled RODAS, the default, against IDAS) and, when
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
from studies.finite_differences import central_differences, hill_values, with_value
from studies.hill_sensitivity import hill_sensitivities
from studies.options import SensitivityOptions, model_names, model_vector
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire

OUTPUTS = ("stop_time_s", "stop_position_m", "oscillation_frequency_hz", "creep_velocity_mm_s")
NAMES = ("vN", "cx")
ACCURACY = 1e-4
SENS = SensitivityOptions(reltol=1e-8, abstol=1e-10)
#: The differences and their reference re-simulate with IDAS, the integrator of the
#: sensitivities; FD_RODAS is the default path of hill_values (the compiled RODAS).
FD = SensitivityOptions(reltol=1e-12, abstol=1e-14, method="idas")
FD_RODAS = SensitivityOptions(reltol=1e-12, abstol=1e-14)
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


def _differences(tire, car, scale: float = 1.0, options=FD) -> dict:
    """Central differences in vN and cx at FD_STEPS times ``scale``."""
    out: dict = {}
    for name, step in FD_STEPS.items():
        fd = central_differences(
            lambda t, c: hill_values(t, c, options=options), tire, car, (name,), step=scale * step
        )
        for key, value in fd.items():
            out.setdefault(key, {}).update(value)
    return out


class _Reference:
    """Richardson extrapolation of central differences at 2h and h/2: the
    error terms h^2 cancel, (16*D(h/2) - D(2h))/15 = D + O(h^4)."""

    def __init__(self, tire, car):
        fine = SensitivityOptions(reltol=1e-13, abstol=1e-15, method="idas")
        coarse, small = _differences(tire, car, 2.0, fine), _differences(tire, car, 0.5, fine)
        self.values = {
            k: {n: (16.0 * small[k][n] - coarse[k][n]) / 15.0 for n in NAMES} for k in OUTPUTS
        }

    def derivative(self, key: str, name: str) -> float:
        return self.values[key][name]


def _hill_rows(tire, car, repeats: int) -> list[dict]:
    reference = _Reference(tire, car)
    hill_sensitivities(tire=tire, car=car, parameters=NAMES, linearized=False, options=SENS)
    t_sens, sens = _best(
        lambda: hill_sensitivities(
            tire=tire, car=car, parameters=NAMES, linearized=False, options=SENS
        ),
        repeats,
    )
    t_fd, fd = _best(lambda: _differences(tire, car), repeats)
    t_rodas, fd_rodas = _best(lambda: _differences(tire, car, options=FD_RODAS), repeats)
    sens_d = {k: {n: sens.derivative(k, n) for n in NAMES} for k in OUTPUTS}
    e_sens, e_fd = _error(sens_d, reference), _error(fd, reference)
    e_rodas = _error(fd_rodas, reference)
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
        _row("hill d/d(vN, cx): FD by RODAS (rtol 1e-12) vs forward sens", t_rodas, "s", t_sens,
             None, None),
        _row("  max rel. error, central FD by RODAS", e_rodas, "-", None, f"<= {ACCURACY:g}",
             e_rodas <= ACCURACY),
    ]  # fmt: skip


def _all_parameter_rows(tire, car, repeats: int) -> list[dict]:
    names = model_names(tire)
    hill_sensitivities(tire=tire, car=car, parameters=names, linearized=False, options=SENS)
    t_sens, _ = _best(
        lambda: hill_sensitivities(
            tire=tire, car=car, parameters=names, linearized=False, options=SENS
        ),
        repeats,
    )
    values = dict(zip(names, model_vector(tire, car), strict=True))
    central = tuple(n for n in names if values[n] != 0.0)
    # a value at 0 (dz, vertical damping, has a bound there) gets a one-sided difference

    def differences():
        evaluate = lambda t, c: hill_values(t, c, options=FD)  # noqa: E731
        central_differences(evaluate, tire, car, central, step=1e-3)
        for n in set(names) - set(central):
            evaluate(*with_value(tire, car, n, 1e-3))
        hill_values(tire, car, options=FD)  # the base point of the one-sided differences

    t_fd, _ = _best(differences, repeats)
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
    t_map, _ = _best(lambda: hill_batch(points, parameters=("vN",), chunk=4, progress=False), 2)
    t_loop, _ = _best(lambda: hill_batch(points, parameters=("vN",), chunk=1, progress=False), 2)
    idas = SensitivityOptions(method="idas")
    t_idas, slow = _best(
        lambda: hill_batch(points, parameters=("vN",), options=idas, progress=False), 2
    )
    t_auto, fast = _best(lambda: hill_batch(points, parameters=("vN",), progress=False), 2)
    gap = max(
        abs(a.values[k] - b.values[k]) / abs(b.values[k])
        for a, b in zip(fast, slow, strict=True)
        for k in b.values
        if b.values[k]
    )
    return [
        _row(
            "sweep of 4 points: map(4, 'thread', 2)", t_map, "s", t_loop, "< loop", t_map < t_loop
        ),
        _row("sweep of 4 points d/dvN: events by RODAS (default)", t_auto, "s", t_idas,
             ">= 1x vs IDAS", t_idas >= t_auto),
        _row("  max rel. difference of the values to IDAS", gap, "-", None, "<= 1e-7",
             gap <= 1e-7),
    ]  # fmt: skip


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
