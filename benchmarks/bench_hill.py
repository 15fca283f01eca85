"""Benchmark: the main job (the 100 s hill maneuver) against its peers, in one run.

Contenders, each integrating the same model phase by phase at the project's
tolerances (reltol 1e-8, abstol 1e-10) on the same 5 ms output grid
(20,001 points), integration time only (whatever is built once, the
integrators, CasADi Functions or JIT, is built beforehand and reported
apart): ``simulate`` with IDAS, with the compiled RODAS and on the default
path (``IntegratorOptions()``: ``method="auto"``, RODAS where a C compiler
builds it), CasADi's CVODES on the same
phase DAE, SciPy's ``solve_ivp`` LSODA, BDF and Radau given the CasADi
right-hand side and its analytic Jacobian, and diffrax's Kvaerno5 with a PID
controller on a JAX transcription of the model where diffrax is installed
(an optional contender, not in CI: skipped with a printed line otherwise).
Each time is the best of k runs (k = 5, 1 with ``--quick``); ratios are
against IDAS.  Every contender must lie within 1e-6 m of every other one
in position (flagged otherwise).  Also: ``simulate()`` against its own
integration (target <= 1.3x), the integrators' build, an independent
NumPy transcription of the model (Radau) against IDAS, and IDAS on the phase
DAE compiled to C through the kernel cache (``casadi.external`` with its
``jac_`` and ``fwd1_`` Functions) against IDAS on the SX DAE, with IDAS on
one output per phase beside them: what compiling the model can save, and
what the output grid costs; and simulate's IDAS call, which CasADi writes
into a NumPy array (``call_into_numpy``), against the plain call's DM.

Run: ``python benchmarks/bench_hill.py`` (``--quick`` for one repetition).
"""

from __future__ import annotations

import argparse
import math
import time

import casadi as ca
import hill_diffrax
import numpy as np
from table import print_table, row

from tmeasy_sym.model.batch import quarter_car_sx
from tmeasy_sym.model.functions import car_vector, quarter_car_function, tire_vector
from tmeasy_sym.params.layout import TireStructure
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.sim.hill import hill_scenario
from tmeasy_sym.sim.scenario import IntegratorOptions
from tmeasy_sym.sim.simulation import (
    call_into_numpy,
    car_phase_dae,
    intervals,
    phase_parameters,
    simulate,
)

METHODS = ("LSODA", "BDF", "Radau")
#: Every contender within this distance [m] of the others; RODAS >= 10x LSODA;
#: simulate() at most 1.3x its integration (issue 29, item 3; it was 1.5).
AGREEMENT_M, TARGET_LSODA_RATIO, TARGET_SIMULATE_RATIO = 1e-6, 10.0, 1.3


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


def cvodes_runner(tire, car, scenario, options):
    """CVODES on the phase DAE of simulate (built here, once): returns run() -> (x, s)."""
    dae = car_phase_dae(quarter_car_sx(TireStructure.of(tire)))
    return idas_runner(tire, car, scenario, options, dae, plugin="cvodes")


def compiled_dae(F: ca.Function) -> ca.Function:
    """The phase DAE of simulate as C from the kernel cache: ``casadi.external`` of the
    DAE Function (IDAS's inputs and outputs) with ``jac_`` and ``fwd1_`` beside it."""
    from tmeasy_sym.codegen.kernel_cache import compiled_library_path

    dae, empty = car_phase_dae(F), ca.SX(0, 1)
    f = ca.Function(
        "hill_dae",
        [dae["t"], dae["x"], empty, dae["p"], empty],
        [dae["ode"], empty, empty, empty],
        ca.dyn_in(),
        ca.dyn_out(),
        {"cse": True},
    )
    gen = ca.CodeGenerator("hill_dae.c", {"with_header": False})
    for g in (f, f.jacobian(), f.forward(1)):  # named jac_hill_dae and fwd1_hill_dae
        gen.add(g)
    return ca.external("hill_dae", str(compiled_library_path("hill_dae", gen.dump())))


def idas_runner(tire, car, scenario, options, dae, outputs=None, into_numpy=False, plugin="idas"):
    """IDAS (or CasADi's ``plugin``) on ``dae`` phase by phase (``outputs`` points per
    phase, default the grid's), called plainly (a DM, converted) or ``into_numpy``
    (simulate's call)."""
    opts = {"reltol": options.reltol, "abstol": options.abstol}
    opts["max_num_steps"] = options.max_num_steps
    integrators = [
        ca.integrator(f"{plugin}_{k}", plugin, dae, 0.0,
                      np.linspace(0, 1, (outputs or n) + 1)[1:], opts)
        for k, n in enumerate(intervals(scenario))
    ]  # fmt: skip
    p_model = np.concatenate([tire_vector(tire), car_vector(car)])

    def run():
        x, xs = np.array(scenario.initial_state(), float), [np.array([scenario.x0])]
        start = time.perf_counter()
        for k, integrator in enumerate(integrators):
            p = np.concatenate([phase_parameters(scenario, k), p_model])
            if into_numpy:
                xf = call_into_numpy(integrator, x, p, integrator.size2_out(0))[0]
            else:
                xf = np.array(integrator(x0=x, p=p)["xf"])
            xs.append(xf[0])
            x = xf[:, -1]
        return np.concatenate(xs), time.perf_counter() - start

    return run


def compiled_idas_rows(tire, car, scenario, options, k: int) -> list[dict]:
    """IDAS on the SX phase DAE against IDAS on the same DAE compiled, in one run;
    and IDAS with one output per phase (what the 20,001 outputs cost)."""
    F = quarter_car_sx(TireStructure.of(tire))
    try:
        compiled = compiled_dae(F)
    except Exception as err:  # no compiler or no cache folder: the row says why
        return [row(f"100 s maneuver: compiled IDAS skipped ({err})"[:58], 0.0, "-")]
    sx = car_phase_dae(F)
    runs = {
        "SX": idas_runner(tire, car, scenario, options, sx),
        "into NumPy": idas_runner(tire, car, scenario, options, sx, into_numpy=True),
        "compiled": idas_runner(tire, car, scenario, options, compiled),
        "one output": idas_runner(tire, car, scenario, options, sx, outputs=1),
    }
    x = {name: fn()[0] for name, fn in runs.items()}
    times = dict.fromkeys(runs, math.inf)
    for _ in range(max(2 * k, 7)):  # interleaved: a busy machine slows all three alike
        for name, fn in runs.items():
            times[name] = min(times[name], fn()[1])
    ratio = times["SX"] / times["compiled"]
    dx = float(np.max(np.abs(x["compiled"] - x["SX"])))
    same = bool(np.array_equal(x["into NumPy"], x["SX"]))
    return [
        row("100 s maneuver: IDAS into NumPy (simulate) vs DM call", times["into NumPy"], "s",
            times["SX"], target="bitwise equal", met=same),
        row("100 s maneuver: IDAS, DAE compiled (casadi.external) vs SX", times["compiled"],
            "s", times["SX"], ratio, ">= 3x", ratio >= 3.0),
        row("  its max |x - x_IDAS|", dx, "m", target="<= 1e-9 m", met=dx <= 1e-9),
        row("100 s maneuver: IDAS, SX DAE, one output per phase", times["one output"], "s",
            times["SX"]),
    ]  # fmt: skip


def simulate_runner(tire, car, scenario, options, method):
    opts = IntegratorOptions(reltol=options.reltol, abstol=options.abstol, method=method)

    def run():
        result = simulate(scenario, tire=tire, car=car, options=opts)
        return result.outputs["x [m]"], result.stats["wall_time_s"]

    first = simulate(scenario, tire=tire, car=car, options=opts)  # builds: integrators, kernels
    return run, first.stats["build_wall_time_s"]


def contenders(tire, car, scenario, options) -> tuple[dict, dict]:
    """name -> run() -> (x on the grid, integration seconds); name -> build seconds."""
    runs, builds = {}, {}
    runs["IDAS (simulate, method='idas')"], builds["IDAS"] = simulate_runner(
        tire, car, scenario, options, "idas"
    )
    runs["RODAS compiled (method='rodas')"], builds["RODAS"] = simulate_runner(
        tire, car, scenario, options, "rodas"
    )
    default = IntegratorOptions().method  # what a user gets without asking
    runs[f"default path (method='{default}')"], builds["default path"] = simulate_runner(
        tire, car, scenario, options, default
    )
    start = time.perf_counter()
    runs["CasADi CVODES"] = cvodes_runner(tire, car, scenario, options)
    builds["CVODES"] = time.perf_counter() - start
    start = time.perf_counter()
    rhs, jac = casadi_rhs(tire, car, scenario.alpha)
    builds["SciPy's CasADi rhs + Jacobian"] = time.perf_counter() - start
    for method in METHODS:

        def scipy(m=method):
            _, y, seconds = scipy_run(scenario, options, rhs, jac, m)
            return y[0], seconds

        runs[f"SciPy {method} + analytic Jacobian"] = scipy
    try:  # SUNDIALS' own Python bindings: an optional contender, not in CI
        import sksundae  # noqa: F401
    except ImportError:
        print("[hill: SUNDIALS' Python bindings (sksundae) not importable: CVODE skipped]")
    else:
        print("[hill: sksundae is importable but has no runner here yet: CVODE skipped]")
    diffrax = hill_diffrax.runner(tire, car, scenario, options)
    if diffrax is None:
        print("[hill: diffrax (and JAX) not importable: the Kvaerno5 contender is skipped]")
    else:
        runs["diffrax Kvaerno5, PID controller"], builds["diffrax JIT"] = diffrax
    return runs, builds


def print_contenders(table: list[tuple]) -> None:
    """The side-by-side table: time, ratio to IDAS, position difference to IDAS."""
    print(f"\n{'contender':40s} {'time [s]':>10s} {'vs IDAS':>8s} {'max |x - x_IDAS| [m]':>22s}")
    for name, seconds, ratio, dx in table:
        flag = "" if dx < AGREEMENT_M else "  <-- beyond 1e-6 m"
        print(f"{name:40s} {seconds:10.4g} {ratio:7.2f}x {dx:22.3g}{flag}")


def run(quick: bool = False) -> list[dict]:
    """Rows {benchmark, value, unit, baseline, ratio, target, met}; prints the contenders."""
    tire, car, scenario = paper_tire(), paper_quarter_car(), hill_scenario()
    options = IntegratorOptions(reltol=1e-8, abstol=1e-10)
    k = 1 if quick else 5
    runs, builds = contenders(tire, car, scenario, options)
    x = {name: fn()[0] for name, fn in runs.items()}
    times = {name: best_of(k, lambda fn=fn: fn()[1]) for name, fn in runs.items()}
    idas_name = next(iter(runs))
    idas, lsoda = times[idas_name], times["SciPy LSODA + analytic Jacobian"]
    table = [
        (n, t, t / idas, float(np.max(np.abs(x[n] - x[idas_name])))) for n, t in times.items()
    ]
    print_contenders(table)
    spread = max(float(np.max(np.abs(a - b))) for a in x.values() for b in x.values())
    rodas = times["RODAS compiled (method='rodas')"]
    default_name = next(n for n in times if n.startswith("default path"))
    rows = [
        row(f"100 s maneuver: {n}", t, "s", idas, r, f"< {AGREEMENT_M:g} m off", dx < AGREEMENT_M)
        for n, t, r, dx in table
    ]
    rows += [
        row(
            "100 s maneuver: RODAS integration vs SciPy LSODA + Jacobian",
            rodas,
            "s",
            lsoda,
            lsoda / rodas,
            f">= {TARGET_LSODA_RATIO:g}x",
            lsoda / rodas >= TARGET_LSODA_RATIO,
        ),
        row(
            "100 s maneuver: default path integration vs SciPy LSODA + Jacobian",
            times[default_name],
            "s",
            lsoda,
            lsoda / times[default_name],
            f">= {TARGET_LSODA_RATIO:g}x",
            lsoda / times[default_name] >= TARGET_LSODA_RATIO,
        ),
        row("100 s maneuver: largest position spread between contenders", spread, "m",
            target=f"< {AGREEMENT_M:g} m", met=spread < AGREEMENT_M),
    ]  # fmt: skip
    rows += simulate_rows(tire, car, scenario, options, k)
    rows += compiled_idas_rows(tire, car, scenario, options, k)
    rows += [
        row(f"100 s maneuver: build of {n} (not in its time)", s, "s") for n, s in builds.items()
    ]
    _, y, _ = scipy_run(scenario, options, numpy_rhs(tire, car, scenario.alpha), None, "Radau")
    independent = float(np.max(np.abs(y[0] - x[idas_name])))
    rows.append(
        row("100 s maneuver: max |x_IDAS - x_NumPy model (Radau)|", independent, "m",
            target="< 1e-4 m", met=independent < 1e-4)
    )  # fmt: skip
    return rows


def simulate_rows(tire, car, scenario, options, k: int) -> list[dict]:
    """simulate() (default method, 20,001 outputs) against its own integration."""
    rows = []
    for method in ("auto", "idas"):
        opts = IntegratorOptions(reltol=options.reltol, abstol=options.abstol, method=method)
        pairs = []
        for _ in range(max(k, 3)):
            start = time.perf_counter()
            result = simulate(scenario, tire=tire, car=car, options=opts)
            pairs.append((time.perf_counter() - start, result.stats["wall_time_s"]))
        total, integration = min(p[0] for p in pairs), min(p[1] for p in pairs)
        name = "RODAS" if method == "auto" else "IDAS"
        rows.append(
            row(f"100 s maneuver: simulate() / integration ({name})", total / integration, "-",
                target=f"<= {TARGET_SIMULATE_RATIO:g}",
                met=total / integration <= TARGET_SIMULATE_RATIO)
        )  # fmt: skip
        rows.append(row(f"100 s maneuver: simulate(), 20001 outputs ({name})", total, "s"))
    return rows


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    print_table(run(parser.parse_args().quick))
