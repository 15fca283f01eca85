"""The braking OCP transcribed by rockit (the ``rockit`` extra), for bench_ocp.py.

Minimum stopping distance of the paper's quarter car, as in
:mod:`ocp.problems.braking.problem`: the model Function of
:func:`ocp.problems.braking.model.torque_function` with the tire and car numbers
fixed, states (x, v, Omega, xe), control TB in [-TBmax, 0], free end time, the
free-rolling start, v(tf) = Omega(tf) = 0, v >= 0 and Omega >= 0 on the way,
objective x(tf).  rockit's multiple
shooting (``MultipleShooting(N, M, intg="rk")``: M explicit RK4 steps per
interval; one step per interval is unstable on the wheel-tire mode near
116 rad/s, CASADI_NOTES) with IPOPT or fatrop, each from the linear guess of
bench_ocp.py's plain Opti side (v falling linearly over the point-mass stop
time).  States scaled by rockit's ``scale=`` (x_ref, v0, v0/r, 1 mm), the
stop time by t_ref.  The stop time is a state tf with dtf/dtau = 0 on the
normalized time tau in [0, 1] (the dynamics times tf): rockit's
``FreeTime`` is one NLP variable in every interval's dynamics, a column
fatrop's structure detection refuses ("Constraint found depending on a state
of the previous interval"); the state form is the same NLP for IPOPT and
fatrop.
"""

from __future__ import annotations

import math
import re
import time

import numpy as np

from ocp.problems.braking.model import torque_function
from ocp.problems.braking.problem import BrakingProblem, check_can_stop, free_rolling_state
from tmeasy_sym.model.functions import car_vector, tire_vector

#: RK4 steps per shooting interval.
STEPS = 4


def available() -> bool:
    """Whether rockit (``rockit-meco``) is importable."""
    try:
        import rockit  # noqa: F401
    except ImportError:
        return False
    return True


def braking_ocp(tire, car, problem: BrakingProblem, nodes: int, solver: str, tol: float,
                max_iter: int, max_wall: float):  # fmt: skip
    """(ocp, x_end, tf) of rockit, solver and linear guess set."""
    import casadi as ca
    from rockit import MultipleShooting, Ocp

    F = torque_function(tire)
    pt, pc = tire_vector(tire), car_vector(car)
    a = check_can_stop(problem, tire, car)
    T = problem.v0 / a
    x_ref = problem.v0**2 / (2 * a)
    ocp = Ocp(T=1.0)  # normalized time tau in [0, 1]: t = tf * tau
    tf = ocp.state(scale=T)  # the stop time as a constant state (module docstring)
    x = ocp.state(scale=x_ref)
    v = ocp.state(scale=problem.v0)
    omega = ocp.state(scale=problem.v0 / car.r)
    xe = ocp.state(scale=1e-3)
    TB = ocp.control(scale=problem.TBmax)
    ode = F(ca.vertcat(x, v, omega, xe), 0.0, TB, problem.alpha, pt, pc)[0]
    for k, s in enumerate((x, v, omega, xe)):
        ocp.set_der(s, tf * ode[k])
    ocp.set_der(tf, 0)
    x0 = free_rolling_state(problem, tire, car)
    ocp.subject_to(ocp.at_t0(ca.vertcat(x, v, omega, xe)) == x0)
    ocp.subject_to(-problem.TBmax <= (TB <= 0))
    ocp.subject_to(v >= 0, include_first=False)
    ocp.subject_to(omega >= 0, include_first=False, include_last=False)
    ocp.subject_to(ocp.at_tf(v) == 0)
    ocp.subject_to(ocp.at_tf(omega) == 0)
    ocp.subject_to(0.1 <= (ocp.at_t0(tf) <= 20.0))
    ocp.add_objective(ocp.at_tf(x))
    ocp.set_initial(tf, T)
    t = np.linspace(0, T, nodes + 1)
    vg = problem.v0 * (1 - t / T)
    ocp.set_initial(x, problem.v0 * (t - t**2 / (2 * T)) / 1.0)
    ocp.set_initial(v, vg)
    ocp.set_initial(omega, vg / car.r)
    ocp.set_initial(xe, 0 * t)
    FxM = tire.characteristic_at("x", car.m * car.g * math.cos(problem.alpha))[1]
    ocp.set_initial(TB, -car.r * FxM)
    ocp.method(MultipleShooting(N=nodes, M=STEPS, intg="rk"))
    if solver == "ipopt":
        opts = {"tol": tol, "max_iter": max_iter, "print_level": 0, "sb": "yes",
                "max_wall_time": max_wall}  # fmt: skip
        ocp.solver("ipopt", {"expand": True, "print_time": False, "ipopt": opts})
    else:
        opts = {"tol": tol, "max_iter": max_iter, "print_level": 0}
        ocp.solver("fatrop", {"expand": True, "print_time": False,
                              "structure_detection": "auto", "fatrop": opts})  # fmt: skip
    return ocp, ocp.at_tf(x), ocp.at_t0(tf)


def time_rockit(tire, car, problem, nodes: int, solver: str, repeat: int, *, tol: float,
                max_iter: int, max_wall: float) -> dict:  # fmt: skip
    """Best-of-``repeat`` solve time of rockit with ``solver`` (after one untimed solve)."""
    start = time.perf_counter()
    try:
        ocp, x_end, _ = braking_ocp(tire, car, problem, nodes, solver, tol, max_iter, max_wall)
        sol = _solve(ocp, x_end)
    except Exception as error:  # a transcription fatrop refuses, an IPOPT crash
        return {"status": str(error).splitlines()[0][:60], "iterations": 0,
                "solve_s": math.nan, "build_s": time.perf_counter() - start,
                "distance_m": math.nan}  # fmt: skip
    build, best = time.perf_counter() - start, math.inf
    for _ in range(repeat):
        begin = time.perf_counter()
        sol = _solve(ocp, x_end)
        best = min(best, time.perf_counter() - begin)
    stats = sol.stats
    return {
        "iterations": int(stats["iter_count"]),
        "solve_s": best,
        "build_s": build,
        "distance_m": float(sol.value(x_end)),
        "status": str(stats["return_status"]),
    }


def _solve(ocp, probe):
    """One solve; a failed one still returns its last iterate (``ocp.non_converged_solution``).

    Where that cannot be read either, raises with the solver's return status.
    """
    try:
        return ocp.problems.braking.solve()
    except Exception as error:
        try:
            solution = ocp.non_converged_solution
            solution.value(probe)
            return solution
        except Exception:
            found = re.search(r"return_status is '([^']*)'", str(error))
            last = re.sub(r"^.*?:\d+: ", "", str(error).strip().splitlines()[-1])
            status = f"return_status {found.group(1)}" if found else last[:40]
            raise RuntimeError(f"failed ({status}), no iterate") from error
