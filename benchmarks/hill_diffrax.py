"""The hill maneuver on diffrax (Kvaerno5, PID step-size controller): an optional contender.

diffrax and JAX are not dependencies of the project (not in CI):
:func:`runner` returns None when they are not importable.  The model is the
paper tire's quarter car (longitudinal only) written for ``jax.numpy``, the
transcription of ``bench_hill.numpy_rhs`` (which is checked against IDAS
there); the smoothing of |x| and the characteristic's segments are
``jnp.where`` selections.  Each phase is one jitted ``diffeqsolve`` on its
output grid; the JIT is done once, beforehand, and reported as the build.
"""

from __future__ import annotations

import math
import time

import numpy as np

#: Coefficients of the step-size controller: a PI controller (diffrax's default
#: is the integral controller, pcoeff 0 and icoeff 1).
PCOEFF, ICOEFF = 0.3, 0.4


def _model(jnp, tire, car, alpha):
    dF0, FM, sM, FS, sS = tire.dFx0, tire.FxM, tire.sxM, tire.FxS, tire.sxS
    m, g, r, Theta, dN = car.m, car.g, car.r, car.Theta, car.dN

    def smooth_abs(x, eps):
        t = x * x / eps**2
        return jnp.where(
            jnp.abs(x) >= eps, jnp.abs(x), eps * t * (15 / 8 - t * (5 / 4 - t * 3 / 8))
        )

    def f_of_s(s):
        sigma = s / sM
        first = dF0 / (1 + sigma * (sigma + dF0 * sM / FM - 2))
        tau = (s - sM) / (sS - sM)
        middle = (FM - (FM - FS) * tau * tau * (3 - 2 * tau)) / jnp.maximum(s, sM)
        last = FS / jnp.maximum(s, sS)
        return jnp.where(s <= sM, first, jnp.where(s <= sS, middle, last))

    def rhs(t, y, args):
        TD0, TD1, TB0, TB1, t0, T = args
        TD = TD0 + (TD1 - TD0) * (t - t0) / T
        TBmax = TB0 + (TB1 - TB0) * (t - t0) / T
        v, Omega, xe = y[1], y[2], y[3]
        vT = smooth_abs(r * Omega, tire.eps_v) + tire.vN
        slip_velocity = v - r * Omega
        f = f_of_s(smooth_abs(slip_velocity / vT, tire.eps_s))
        dxe = (-f * slip_velocity - vT * tire.cx * xe) / (vT * tire.dx + f)
        Fx = tire.cx * xe + tire.dx * dxe
        TB = jnp.clip(-(TD - r * Fx) - dN * Omega, -TBmax, TBmax)
        return jnp.stack([v, (Fx - m * g * math.sin(alpha)) / m, (TD + TB - r * Fx) / Theta, dxe])

    return rhs


def runner(tire, car, scenario, options):
    """(run, jit_seconds) with run() -> (x on the grid, seconds), or None without diffrax."""
    try:
        import diffrax
        import jax
        import jax.numpy as jnp
    except ImportError:
        return None
    jax.config.update("jax_enable_x64", True)
    term = diffrax.ODETerm(_model(jnp, tire, car, scenario.alpha))
    controller = diffrax.PIDController(
        rtol=options.reltol, atol=options.abstol, pcoeff=PCOEFF, icoeff=ICOEFF
    )
    phases, t0 = [], 0.0
    for phase in scenario.phases:
        n = max(1, round(phase.duration / scenario.output_step))
        grid = jnp.asarray(np.linspace(t0, t0 + phase.duration, n + 1)[1:])
        args = (*phase.torques, t0, phase.duration)

        def solve(y0, args=args, grid=grid, t0=t0, t1=t0 + phase.duration):
            return diffrax.diffeqsolve(
                term, diffrax.Kvaerno5(), t0, t1, 1e-5, y0, args=args,
                saveat=diffrax.SaveAt(ts=grid), stepsize_controller=controller,
                max_steps=options.max_num_steps,
            ).ys  # fmt: skip

        phases.append(jax.jit(solve))
        t0 += phase.duration

    def run():
        y, xs = jnp.asarray(np.array(scenario.initial_state(), float)), [np.array([scenario.x0])]
        start = time.perf_counter()
        for solve in phases:
            ys = solve(y).block_until_ready()
            xs.append(np.asarray(ys[:, 0]))
            y = ys[-1]
        return np.concatenate(xs), time.perf_counter() - start

    start = time.perf_counter()
    run()  # the JIT of every phase
    return run, time.perf_counter() - start
