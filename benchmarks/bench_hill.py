"""Benchmark: the 100 s hill maneuver on IDAS against SciPy's solve_ivp.

The baseline is the same model written independently for NumPy (the paper's
isotropic tire, longitudinal only, the same smoothing) and integrated with
``scipy.integrate.solve_ivp`` (Radau, an implicit method fit for the stiff
brake and tire modes) at the same tolerances and on the same output grid,
phase by phase.  Both run in this process; the script prints the ratio.

Run: ``python benchmarks/bench_hill.py`` (``--quick`` for one repetition).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from table import print_table

from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.sim.hill import hill_scenario
from tmeasy_sym.sim.scenario import IntegratorOptions
from tmeasy_sym.sim.simulation import simulate

TARGET_RATIO, TARGET_SECONDS = 20.0, 0.2


def _smooth_abs(x, eps):
    if abs(x) >= eps:
        return abs(x)
    t = x * x / eps**2
    return eps * t * (15 / 8 - t * (5 / 4 - t * 3 / 8))


def numpy_rhs(tire, car, alpha):
    """The quarter car of tmeasy_sym.model.quarter_car, by hand for NumPy (paper tire)."""
    dF0, FM, sM, FS, sS = tire.dFx0, tire.FxM, tire.sxM, tire.FxS, tire.sxS
    m, g, r, Theta, dN = car.m, car.g, car.r, car.Theta, car.dN

    def f_of_s(s):
        if s <= sM:
            sigma = s / sM
            return dF0 / (1 + sigma * (sigma + dF0 * sM / FM - 2))
        if s <= sS:
            tau = (s - sM) / (sS - sM)
            return (FM - (FM - FS) * tau * tau * (3 - 2 * tau)) / s
        return FS / s

    def rhs(t, y, TD, TBmax):
        _, v, Omega, xe = y
        vT = _smooth_abs(r * Omega, tire.eps_v) + tire.vN
        slip_velocity = v - r * Omega
        s = _smooth_abs(slip_velocity / vT, tire.eps_s)
        f = f_of_s(s)
        dxe = (-f * slip_velocity - vT * tire.cx * xe) / (vT * tire.dx + f)
        Fx = tire.cx * xe + tire.dx * dxe
        TB = min(max(-(TD(t) - r * Fx) - dN * Omega, -TBmax(t)), TBmax(t))
        return [v, (Fx - m * g * math.sin(alpha)) / m, (TD(t) + TB - r * Fx) / Theta, dxe]

    return rhs


def scipy_run(tire, car, scenario, options):
    """Integrate phase by phase with solve_ivp(Radau); returns (t, y, seconds)."""
    from scipy.integrate import solve_ivp

    rhs = numpy_rhs(tire, car, scenario.alpha)
    y0, t0, ts, ys = np.array(scenario.initial_state(), float), 0.0, [np.zeros(1)], []
    ys.append(y0[:, None])
    start = time.perf_counter()
    for phase in scenario.phases:
        n = max(1, round(phase.duration / scenario.output_step))
        t1 = t0 + phase.duration
        TD0, TD1, TB0, TB1 = phase.torques

        def TD(t, a=TD0, b=TD1, t0=t0, T=phase.duration):
            return a + (b - a) * (t - t0) / T

        def TBmax(t, a=TB0, b=TB1, t0=t0, T=phase.duration):
            return a + (b - a) * (t - t0) / T

        grid = np.linspace(t0, t1, n + 1)
        sol = solve_ivp(
            rhs,
            (t0, t1),
            y0,
            method="Radau",
            t_eval=grid[1:],
            args=(TD, TBmax),
            rtol=options.reltol,
            atol=options.abstol,
        )
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed in phase {phase.label}: {sol.message}")
        ts.append(sol.t)
        ys.append(sol.y)
        y0, t0 = sol.y[:, -1], t1
    return np.concatenate(ts), np.hstack(ys), time.perf_counter() - start


def run(quick: bool = False) -> list[dict]:
    """Rows {benchmark, value, unit, baseline, ratio, target, met}."""
    tire, car, scenario = paper_tire(), paper_quarter_car(), hill_scenario()
    options = IntegratorOptions(reltol=1e-8, abstol=1e-10)
    cold = time.perf_counter()
    result = simulate(scenario, tire=tire, car=car, options=options)
    cold = time.perf_counter() - cold
    integration, total = [], []
    for _ in range(1 if quick else 5):
        start = time.perf_counter()
        integration.append(
            simulate(scenario, tire=tire, car=car, options=options).stats["wall_time_s"]
        )
        total.append(time.perf_counter() - start)
    warm, warm_total = min(integration), min(total)
    _, y, scipy_seconds = scipy_run(tire, car, scenario, options)
    deviation = float(np.max(np.abs(y[0] - result.outputs["x [m]"])))
    ratio = scipy_seconds / warm
    both = f">= {TARGET_RATIO:g}x, < {TARGET_SECONDS:g} s"
    return [
        {
            "benchmark": "100 s maneuver: IDAS integration",
            "value": warm,
            "unit": "s",
            "baseline": scipy_seconds,
            "ratio": ratio,
            "target": both,
            "met": ratio >= TARGET_RATIO and warm < TARGET_SECONDS,
        },
        {
            "benchmark": "100 s maneuver: simulate() with 20001 outputs",
            "value": warm_total,
            "unit": "s",
            "baseline": scipy_seconds,
            "ratio": scipy_seconds / warm_total,
            "target": f"< {TARGET_SECONDS:g} s",
            "met": warm_total < TARGET_SECONDS,
        },
        {
            "benchmark": "100 s maneuver: first call, building included",
            "value": cold,
            "unit": "s",
            "baseline": scipy_seconds,
            "ratio": scipy_seconds / cold,
            "target": None,
            "met": None,
        },
        {
            "benchmark": "100 s maneuver: max |x_IDAS - x_SciPy|",
            "value": deviation,
            "unit": "m",
            "baseline": None,
            "ratio": None,
            "target": "< 1e-4 m",
            "met": deviation < 1e-4,
        },
    ]


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    print_table(run(parser.parse_args().quick))
