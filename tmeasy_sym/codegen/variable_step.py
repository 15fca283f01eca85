"""A compiled variable-step Rosenbrock integrator (RODAS4) of the car models.

IDAS spends most of its time outside the model (its own bookkeeping and
CasADi's calls into the virtual machine), so the main job is also offered as
one compiled C loop: the fourth-order, L-stable, stiffly accurate Rosenbrock
method RODAS (Hairer and Wanner, *Solving ODEs II*, Sec. IV.7; the
coefficients as in Boost.Odeint's ``rosenbrock4``) with its embedded
third-order solution for the step-size control and its continuous extension
for the output grid.

One step is built symbolically by :func:`rodas_step_function` over any car
Function ``F(state, TD, TBmax, alpha, p_tire, p_car) -> (ode, ...)`` on the
normalized phase time of :func:`~tmeasy_sym.sim.phases.car_phase_dae`:
the phase time tau is appended to the state (tau' = 1), so the torque ramps
enter through the Jacobian; W = I/(gamma*h) - J is solved in block
triangular form (:func:`~tmeasy_sym.codegen.fixed_step.block_solver`).  The
C driver ``tmeasy_rodas`` takes steps over tau in [0, 1], accepts a step when
the weighted RMS norm of the error, err_i / (abstol + reltol*max(|x_i|,
|x_new_i|)), is at most 1 (the norm of IDAS), changes h by 0.9*err^(-1/4)
within [0.2, 5], and writes the continuous extension at the output points.
"""

from __future__ import annotations

import ctypes
import time

import casadi as ca
import numpy as np

from ..cache import keyed_cache
from ..sim.phases import (
    PHASE_LAYOUT,
    PhaseProblem,
    PhaseRun,
    car_phase_dae,
    intervals,
    phase_inputs,
    phase_parameters,
)
from .batch import compiled_library
from .fixed_step import block_solver

#: RODAS (Hairer and Wanner), as in Boost.Odeint's rosenbrock4: stages g_i solve
#: W g_i = f(x + sum a_ij g_j) + sum c_ij g_j / h; the continuous extension uses d.
GAMMA = 0.25
A = (
    (1.544,),
    (0.9466785280815826, 0.2557011698983284),
    (3.314825187068521, 2.896124015972201, 0.9986419139977817),
    (1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950),
)
C = (
    (-5.6688,),
    (-2.430093356833875, -0.2063599157091915),
    (-0.1073529058151375, -9.594562251023355, -20.47028614809616),
    (7.496443313967647, -10.24680431464352, -33.99990352819905, 11.70890893206160),
    (
        8.083246795921522,
        -7.981132988064893,
        -31.52159432874371,
        16.31930543123136,
        -6.058818238834054,
    ),
)
D = (
    (
        10.12623508344586,
        -7.487995877610167,
        -34.80091861555747,
        -7.992771707568823,
        1.025137723295662,
    ),
    (
        -0.6762803392801253,
        6.087714651680015,
        16.43084320892478,
        24.76722511418386,
        -6.594389125716872,
    ),
)
_STEPS = keyed_cache("rodas integrators")


def rodas_step_function(F: ca.Function) -> ca.Function:
    """One RODAS step of the car ``F`` on normalized phase time.

    ``rodas_step(y, h, p) -> (y_new, err, cont3, cont4)``: ``y`` is the state
    with tau appended, ``h`` the step in tau, ``p`` the phase parameters of
    :func:`~tmeasy_sym.sim.phases.car_phase_dae`; ``err`` is the
    difference to the embedded third-order solution, ``cont3`` and ``cont4``
    the coefficients of the continuous extension
    y(s) = y*(1-s) + s*(y_new + (1-s)*(cont3 + s*cont4)).
    """
    dae = car_phase_dae(F)
    x, tau, p = dae["x"], dae["t"], dae["p"]
    y = ca.vertcat(x, tau)
    f_aug = ca.vertcat(dae["ode"], 1)
    rhs = ca.Function("rhs", [y, p], [f_aug])
    h = ca.SX.sym("h")
    solve = block_solver(ca.SX.eye(y.numel()) - GAMMA * h * ca.jacobian(f_aug, y))

    def stage(point, coefficients, g):
        b = rhs(point, p)
        for c, gj in zip(coefficients, g, strict=False):
            b = b + c * gj / h
        return GAMMA * h * solve(b)  # W^-1 b with W = I/(gamma*h) - J

    g = [stage(y, (), [])]
    for i in range(4):
        g.append(stage(y + sum(a * gj for a, gj in zip(A[i], g, strict=False)), C[i], g))
    y6 = y + sum(a * gj for a, gj in zip(A[3], g, strict=False)) + g[4]
    err = stage(y6, C[4], g)
    cont = [sum(d * gj for d, gj in zip(row, g, strict=False)) for row in D]
    return ca.Function(
        "rodas_step",
        [y, h, p],
        [y6 + err, err, *cont],
        ["y", "h", "p"],
        ["y_new", "err", "cont3", "cont4"],
        {"cse": True},
    )


def driver_source(step: ca.Function, nx: int) -> str:
    """C of the step (CasADi's generator) and ``tmeasy_rodas``, the step-size loop."""
    gen = ca.CodeGenerator("rodas.c", {"with_header": False})
    gen.add(step)
    ny = nx + 1
    sizes = [max(v, 1) for v in (step.sz_arg(), step.sz_res(), step.sz_iw(), step.sz_w())]
    return gen.dump() + DRIVER.format(
        nx=nx, ny=ny, arg=sizes[0], res=sizes[1], iw=sizes[2], w=sizes[3]
    )


DRIVER = """
/* Integrate tau in [0, 1]; state i at tau = k/n_out goes to out[k*sk + i*si]
   (sk = {nx}, si = 1: rows of an (n_out + 1) x {nx} array; sk = 1, si = N: the
   columns k of an {nx} x N array, so phases write one grid in place).
   Returns 0, -1 (max_steps reached), -2 (step below 1e-14) or -3 (not finite). */
CASADI_SYMBOL_EXPORT long tmeasy_rodas(const double *x0, const double *p, long n_out,
    double *out, double rtol, double atol, double h, double hmax, long max_steps,
    long *stats, long sk, long si) {{
  const double *arg[{arg}];
  double *res[{res}];
  casadi_int iw[{iw}];
  double w[{w}];
  double y[{ny}], ynew[{ny}], err[{ny}], c3[{ny}], c4[{ny}];
  double tau = 0.0, en, fac, s;
  long i, k = 1, steps = 0, rejected = 0, last;
  for (i = 0; i < {nx}; ++i) y[i] = out[i * si] = x0[i];
  y[{nx}] = 0.0;
  arg[1] = &h; arg[2] = p;
  res[0] = ynew; res[1] = err; res[2] = c3; res[3] = c4;
  while (k <= n_out) {{
    if (steps + rejected >= max_steps) {{ stats[0] = steps; stats[1] = rejected; return -1; }}
    if (h > hmax) h = hmax;
    last = tau + h >= 1.0;
    if (last) h = 1.0 - tau;
    arg[0] = y;
    rodas_step(arg, res, iw, w, 0);
    en = 0.0;
    for (i = 0; i < {nx}; ++i) {{
      double sc = atol + rtol * fmax(fabs(y[i]), fabs(ynew[i]));
      en += (err[i] / sc) * (err[i] / sc);
    }}
    en = sqrt(en / {nx});
    if (!(en == en) || en > 1e300) en = 1e300;
    if (en <= 1.0) {{
      double tnew = last ? 1.0 : tau + h;
      while (k <= n_out && (last || (double)k / n_out <= tnew)) {{
        double *row = out + k * sk;
        s = k == n_out && last ? 1.0 : ((double)k / n_out - tau) / h;
        for (i = 0; i < {nx}; ++i)
          row[i * si] = y[i] * (1 - s) + s * (ynew[i] + (1 - s) * (c3[i] + s * c4[i]));
        ++k;
      }}
      for (i = 0; i < {nx}; ++i) {{
        if (!isfinite(ynew[i])) {{ stats[0] = steps; stats[1] = rejected; return -3; }}
        y[i] = ynew[i];
      }}
      tau = tnew;
      y[{nx}] = tau;
      ++steps;
      fac = en > 0 ? 0.9 * pow(en, -0.25) : 5.0;
      h *= fac < 0.2 ? 0.2 : (fac > 5.0 ? 5.0 : fac);
    }} else {{
      ++rejected;
      fac = 0.9 * pow(en, -0.25);
      h *= fac < 0.2 ? 0.2 : (fac > 0.9 ? 0.9 : fac);
    }}
    if (h < 1e-14) {{ stats[0] = steps; stats[1] = rejected; return -2; }}
  }}
  stats[0] = steps;
  stats[1] = rejected;
  return 0;
}}
"""

MESSAGES = {
    -1: "the step limit max_num_steps was reached",
    -2: "the step size fell below 1e-14 of the phase",
    -3: "the state is not finite",
}


def rodas_integrator(F: ca.Function):
    """The compiled ``tmeasy_rodas`` of the car ``F`` (built once per Function)."""

    def build():
        step = rodas_step_function(F)
        source = driver_source(step, F.size1_in(0))
        what = f"the RODAS integrator of {F.name()}"
        lib = compiled_library(f"rodas_{F.name()}", source, symbols=("tmeasy_rodas",), what=what)
        call = lib.tmeasy_rodas
        call.restype = ctypes.c_long
        call.argtypes = [ctypes.c_void_p] * 2 + [ctypes.c_long, ctypes.c_void_p]
        call.argtypes += [ctypes.c_double] * 4 + [ctypes.c_long, ctypes.c_void_p]
        call.argtypes += [ctypes.c_long] * 2
        return call

    return _STEPS.get(F, build)


def _pointer(a: np.ndarray):
    return a.ctypes.data_as(ctypes.c_void_p)


def integrate_phases_rodas(problem: PhaseProblem) -> PhaseRun:
    """:func:`~tmeasy_sym.sim.simulation.integrate_phases` with the compiled RODAS loop.

    Same arguments and result; the step statistics are ``nsteps`` and
    ``netfails`` (rejected steps) per phase.
    """
    scenario, options = problem.scenario, problem.options
    start = time.perf_counter()
    call = rodas_integrator(problem.F)
    build = time.perf_counter() - start
    p_model = problem.p_model
    x = np.ascontiguousarray(problem.x0, dtype=float)
    nx = x.size
    ns = intervals(scenario)
    # One grid for all phases, written in place by the C loop (state i of
    # point k at X[i, k]: stride 1 between points, N between states); a
    # phase's first point is the last of the one before, the same numbers.
    N = 1 + sum(ns)
    t, X, U = np.zeros(N), np.empty((nx, N)), np.empty((2, N))
    X[:, 0] = x
    stats, end, t0, success, message = [], 0, 0.0, True, "integration finished"
    counts = np.zeros(2, dtype=np.int64)
    start = time.perf_counter()
    for k, n in enumerate(ns):
        phase, pp = scenario.phases[k], phase_parameters(scenario, k)
        p = np.concatenate([pp, p_model])
        max_tau = problem.max_tau(phase.duration)
        hmax = 1.0 if max_tau is None else max_tau
        status = call(
            _pointer(x), _pointer(p), n, X.ctypes.data + 8 * end, options.reltol,
            options.abstol, min(1e-5, hmax), hmax, options.max_num_steps, _pointer(counts), 1, N,
        )  # fmt: skip
        stats.append({"phase": phase.label, "nsteps": int(counts[0]), "netfails": int(counts[1])})
        if status != 0:
            success = False
            message = f"RODAS failed in phase '{phase.label}' at t = {t0:g} s: {MESSAGES[status]}"
            break
        tau = np.linspace(0.0, 1.0, n + 1)
        TD, TBmax = phase_inputs(PHASE_LAYOUT.unpack(pp), tau)
        if k == 0:
            U[:, 0] = TD[0], TBmax[0]
        t[end + 1 : end + n + 1] = t0 + phase.duration * tau[1:]
        U[0, end + 1 : end + n + 1], U[1, end + 1 : end + n + 1] = TD[1:], TBmax[1:]
        end, t0 = end + n, t0 + phase.duration
        x = np.ascontiguousarray(X[:, end])
    wall = time.perf_counter() - start
    if end + 1 < N:  # a failed phase: the grid up to its start
        t, X, U = t[: end + 1], X[:, : end + 1].copy(), U[:, : end + 1].copy()
        if end == 0:
            U = np.zeros((2, 1))
    return PhaseRun(t, X, U, stats, wall, success, message, build)
