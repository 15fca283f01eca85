"""Benchmark: the 100 s hill maneuver on IDAS against SciPy's solve_ivp.

Baseline: ``scipy.integrate.solve_ivp`` with each of its stiff-capable
methods (LSODA, BDF, Radau), given the same model as CasADi Functions (the
right-hand side and its analytic Jacobian, built once; build time reported
in its own row), at the same tolerances and on the same output grid, phase
by phase.  Both sides are timed by the same protocol, the best of k runs
(k = 5, 1 with ``--quick``); the ratio is the fastest SciPy method over
IDAS.  The deviation row checks the baseline against an independent NumPy
transcription of the model (paper tire, longitudinal only).

Run: ``python benchmarks/bench_hill.py`` (``--quick`` for one repetition).
"""

from __future__ import annotations

import argparse
import math
import time

import casadi as ca
import numpy as np
from table import print_table, row

from tmeasy_sym.model.functions import car_vector, quarter_car_function, tire_vector
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.sim.hill import hill_scenario
from tmeasy_sym.sim.scenario import IntegratorOptions
from tmeasy_sym.sim.simulation import simulate

TARGET_RATIO, TARGET_SECONDS = 20.0, 0.2
METHODS = ("LSODA", "BDF", "Radau")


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


def casadi_rhs(tire, car, alpha):
    """(rhs, jac) callables for solve_ivp from the model's CasADi Function."""
    F = quarter_car_function(tire)
    y, TD, TBmax = ca.SX.sym("y", 4), ca.SX.sym("TD"), ca.SX.sym("TBmax")
    ode = F(y, TD, TBmax, alpha, tire_vector(tire), car_vector(car))[0]
    f = ca.Function("f", [y, TD, TBmax], [ode])
    J = ca.Function("J", [y, TD, TBmax], [ca.jacobian(ode, y)])

    def rhs(t, z, TD, TBmax):
        return np.array(f(z, TD(t), TBmax(t))).ravel()

    def jac(t, z, TD, TBmax):
        return np.array(J(z, TD(t), TBmax(t)))

    return rhs, jac


def scipy_run(scenario, options, rhs, jac=None, method="Radau"):
    """Integrate phase by phase with solve_ivp; returns (t, y, seconds)."""
    from scipy.integrate import solve_ivp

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
            method=method,
            t_eval=grid[1:],
            **({} if jac is None else {"jac": jac}),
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


def best_of(k: int, fn) -> float:
    """Smallest wall time [s] of k calls of ``fn`` (which returns its own seconds)."""
    return min(fn() for _ in range(k))


def run(quick: bool = False) -> list[dict]:
    """Rows {benchmark, value, unit, baseline, ratio, target, met}."""
    tire, car, scenario = paper_tire(), paper_quarter_car(), hill_scenario()
    options = IntegratorOptions(reltol=1e-8, abstol=1e-10)
    k = 1 if quick else 5
    cold = time.perf_counter()
    result = simulate(scenario, tire=tire, car=car, options=options)
    cold = time.perf_counter() - cold

    def idas():
        return simulate(scenario, tire=tire, car=car, options=options).stats["wall_time_s"]

    def idas_total():
        start = time.perf_counter()
        simulate(scenario, tire=tire, car=car, options=options)
        return time.perf_counter() - start

    warm, warm_total = best_of(k, idas), best_of(k, idas_total)
    build = time.perf_counter()
    rhs, jac = casadi_rhs(tire, car, scenario.alpha)
    build = time.perf_counter() - build
    baselines, deviation = {}, 0.0
    for method in METHODS:
        _, y, _ = scipy_run(scenario, options, rhs, jac, method)
        deviation = max(deviation, float(np.max(np.abs(y[0] - result.outputs["x [m]"]))))
        baselines[method] = best_of(
            k, lambda m=method: scipy_run(scenario, options, rhs, jac, m)[2]
        )
    _, y, _ = scipy_run(scenario, options, numpy_rhs(tire, car, scenario.alpha), None, "Radau")
    independent = float(np.max(np.abs(y[0] - result.outputs["x [m]"])))
    best = min(baselines, key=baselines.get)
    ratio = baselines[best] / warm
    rows = [
        row(
            f"100 s maneuver: IDAS integration vs SciPy {best}",
            warm,
            "s",
            baselines[best],
            ratio,
            f">= {TARGET_RATIO:g}x, < {TARGET_SECONDS:g} s",
            ratio >= TARGET_RATIO and warm < TARGET_SECONDS,
        ),
    ]
    rows += [
        row(f"100 s maneuver: SciPy {m} (+ CasADi rhs, Jacobian)", t, "s")
        for m, t in baselines.items()
    ]
    rows += [
        row(
            "100 s maneuver: simulate() with 20001 outputs",
            warm_total,
            "s",
            baselines[best],
            target=f"< {TARGET_SECONDS:g} s",
            met=warm_total < TARGET_SECONDS,
        ),
        row("100 s maneuver: IDAS first call, building included", cold, "s"),
        row("100 s maneuver: SciPy's CasADi rhs + Jacobian build", build, "s"),
        row(
            "100 s maneuver: max |x_IDAS - x_SciPy| over methods",
            deviation,
            "m",
            target="< 1e-4 m",
            met=deviation < 1e-4,
        ),
        row(
            "100 s maneuver: max |x_IDAS - x_NumPy model (Radau)|",
            independent,
            "m",
            target="< 1e-4 m",
            met=independent < 1e-4,
        ),
    ]
    return rows


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    print_table(run(parser.parse_args().quick))
