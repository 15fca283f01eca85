"""The phased problem with a fixed-step scheme: the third integrator behind ``integrate``.

:func:`integrate_phases_fixed` takes the
:class:`~tmeasy_sym.sim.phases.PhaseProblem` that IDAS and the compiled
RODAS take and steps it with a scheme of :mod:`tmeasy_sym.codegen.fixed_step`
(its :func:`~tmeasy_sym.codegen.fixed_step.step_of` serves any car Function),
evaluated in CasADi's virtual machine in chunks of ``mapaccum``.
"""

from __future__ import annotations

import math
import time

import casadi as ca
import numpy as np

from ..cache import cached
from ..sim.phases import (
    PHASE_LAYOUT,
    PhaseProblem,
    PhaseRun,
    intervals,
    phase_inputs,
    phase_parameters,
)
from .fixed_step import _CHUNK, StepOptions, step_of


@cached()
def _accumulated_step(F: ca.Function, options: StepOptions, size: int) -> ca.Function:
    """``size`` steps of ``step_of(F, options)`` one after the other (``mapaccum``), built once."""
    return step_of(F, options, f"{F.name()}_step").mapaccum(size)


def integrate_phases_fixed(problem: PhaseProblem, options: StepOptions) -> PhaseRun:
    """The phased problem with a fixed-step scheme: ``step_of(problem.F, options)``.

    Each output interval of a phase (:func:`~tmeasy_sym.sim.phases.intervals`)
    is cut into the fewest equal steps no longer than ``options.step``; the
    torques are held over each step at their value at its midpoint, as in
    :func:`~tmeasy_sym.codegen.fixed_step.simulate_fixed_step`.
    ``problem.max_step`` and the tolerances of ``problem.options`` do not
    apply.  The run fails (``success=False``) at the first phase whose states
    are not finite.

    Returns
    -------
    PhaseRun on the grid of :func:`~tmeasy_sym.sim.simulation.integrate_phases`,
    with ``nsteps`` per phase in its statistics.
    """
    scenario, p_tire, p_car = problem.scenario, problem.p_tire, problem.p_car
    x = np.asarray(problem.x0, dtype=float)
    times, states, inputs, stats = [np.zeros(1)], [x[:, None]], [], []
    t0, success, message = 0.0, True, "integration finished"
    build = 0.0
    start = time.perf_counter()
    for k, n in enumerate(intervals(scenario)):
        phase, values = scenario.phases[k], PHASE_LAYOUT.unpack(phase_parameters(scenario, k))
        per_interval = max(1, math.ceil(phase.duration / n / options.step * (1 - 1e-12)))
        steps, h = n * per_interval, phase.duration / (n * per_interval)
        TD, TBmax = phase_inputs(values, (np.arange(steps) + 0.5) / steps)
        pieces, xk = [], x
        for first in range(0, steps, _CHUNK):
            size = min(_CHUNK, steps - first)
            built = time.perf_counter()
            accumulated = _accumulated_step(problem.F, options, size)
            build += time.perf_counter() - built
            block = slice(first, first + size)
            piece = np.array(
                accumulated(xk, TD[block], TBmax[block], values["alpha"], p_tire, p_car, h)
            )
            pieces.append(piece)
            xk = piece[:, -1]
        X = np.hstack(pieces)[:, per_interval - 1 :: per_interval]
        stats.append({"phase": phase.label, "nsteps": steps})
        if not np.all(np.isfinite(X)):
            success = False
            message = (
                f"fixed step {options.scheme} gave a state that is not finite in phase"
                f" '{phase.label}' at t = {t0:g} s (h = {h:g} s)"
            )
            break
        tau = np.linspace(0.0, 1.0, n + 1)
        times.append(t0 + phase.duration * tau[1:])
        states.append(X)
        inputs.append(np.vstack(phase_inputs(values, tau)))
        x, t0 = X[:, -1], t0 + phase.duration
    wall = time.perf_counter() - start - build
    return PhaseRun.of_phases(times, states, inputs, stats, wall, success, message, build)
