"""Events of the hill maneuver located exactly: the stop and the hold oscillation's crossings.

:func:`tmeasy_sym.sim.hill.hill_summary` reads the stop and the oscillation from
the 5 ms output grid.  The sensitivities need the events as smooth functions
of the parameters, so they are defined exactly and found by Newton's method
on the chained integrators of :mod:`studies.chain` (integrated by
:func:`studies.samples.samples_function`):

- the stop time t_s is the first root of v(t) after the brake onset;
- the crossing times c_k are the roots of Fx(t) - Fx(t_end) (t_end the end
  of the hold) in the window [t_stop_grid, t_stop_grid + 4 s] of
  :func:`tmeasy_sym.sim.hill.oscillation_frequency`, the first one dropped; the
  frequency is 0.5*(n - 1)/(c_last - c_first), the mean half period of the n
  crossings kept, as there.

The grid values give the starting points; the number of crossings is fixed
by the grid, so the result is piecewise smooth in the parameters (a crossing
that leaves the window changes n).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tmeasy_sym.errors import SimulationError
from tmeasy_sym.sim.hill import stop_index, zero_crossings
from tmeasy_sym.sim.results import SimulationResult
from tmeasy_sym.sim.scenario import Scenario, phase_start

from .chain import SAMPLE_ROWS, sample_phases
from .samples import samples_function

#: Fixed sample times of the hill outputs [s] (those of hill_summary).
CREEP_START, CREEP_END = 10.0, 90.0
#: Window of the oscillation after the stop [s] (that of hill.oscillation_frequency).
WINDOW = 4.0
ROW = {name: i for i, name in enumerate(SAMPLE_ROWS)}


@dataclass(frozen=True, slots=True, kw_only=True)
class HillEvents:
    """Exact event and sample times of one hill run.

    Attributes
    ----------
    labels : tuple of str
        Name of each sample, in time order: ``stop``, ``first``, ``last``
        (crossings; absent when fewer than 4 crossings), ``creep_start``,
        ``creep_end``, ``hold_end``.
    times : ndarray
        Sample times [s], increasing.
    crossings : int
        Number n of crossings the frequency is averaged over.
    newton_iterations : int
        Newton iterations used to locate the events.
    """

    labels: tuple[str, ...]
    times: np.ndarray
    crossings: int
    newton_iterations: int

    def time(self, label: str) -> float:
        """Time [s] of the sample ``label``."""
        return float(self.times[self.labels.index(label)])


def grid_events(result: SimulationResult) -> tuple[dict[str, float], int]:
    """Starting guesses of the events from a simulation on its output grid.

    Returns the guessed times by label and the number n of crossings kept
    (0 when the window has fewer than 4 crossings, as in hill_summary).
    """
    t, v = result.t, result.outputs["v [m/s]"]
    i = stop_index(result)
    guesses = {"stop": float(t[i - 1] - v[i - 1] * (t[i] - t[i - 1]) / (v[i] - v[i - 1]))}
    hold_end = phase_start(result.scenario, "release")
    window = (t >= t[i]) & (t <= t[i] + WINDOW)
    Fx = result.outputs["Fx [N]"]
    crossings = zero_crossings(t[window], Fx[window] - np.interp(hold_end, t, Fx))
    n = 0
    if crossings.size >= 4:
        kept = crossings[1:]
        guesses["first"], guesses["last"], n = float(kept[0]), float(kept[-1]), kept.size
    guesses.update(creep_start=CREEP_START, creep_end=CREEP_END, hold_end=hold_end)
    return guesses, n


def newton_steps(S: np.ndarray, labels: tuple[str, ...]) -> np.ndarray:
    """Newton steps g/g' of the events (0 for the fixed samples)."""
    end = labels.index("hold_end")
    step = np.zeros(len(labels))
    for j, label in enumerate(labels):
        if label == "stop":
            step[j] = S[ROW["v"], j] / S[ROW["dv_dt"], j]
        elif label in ("first", "last"):
            step[j] = (S[ROW["Fx"], j] - S[ROW["Fx"], end]) / S[ROW["dFx_dt"], j]
    return step


#: Newton converges when every step is below TIME_TOL [s]; it may stop earlier at
#: the integration's noise (steps no longer halving) when they are below NOISE_TOL.
TIME_TOL, NOISE_TOL = 1e-8, 1e-6


def refine_events(chain, P: np.ndarray, times: np.ndarray, labels, phases, scenario):
    """Newton's method on the events of every column at once.

    Parameters
    ----------
    chain : callable
        ``(P, times) -> samples``: :func:`studies.samples.samples_function`
        (or :func:`~studies.chain.chain_function`, mapped over the columns
        when there are several).
    P : ndarray (n_model, N)
    times : ndarray (k, N)
        Starting times of the samples ``labels`` per column [s].

    Returns
    -------
    times : ndarray (k, N) [s] and the number of iterations.

    The attainable accuracy is set by the integration: cutting the chain at
    another time changes IDAS's steps, so a late crossing of the decayed
    oscillation (|dFx/dt| of a few N/s) moves by 1e-8 s to 1e-7 s.
    """
    k, previous = len(labels), np.inf
    for iteration in range(1, 9):
        S = np.array(chain(P, times))
        step = np.column_stack(
            [newton_steps(S[:, j * k : (j + 1) * k], labels) for j in range(times.shape[1])]
        )
        times = times - step
        for column in times.T:
            if np.any(np.diff(column) <= 0) or sample_phases(scenario, column) != phases:
                order = dict(zip(labels, column.tolist(), strict=True))
                raise SimulationError(f"the hill events left their order: {order}")
        largest = float(np.max(np.abs(step)))
        if largest <= TIME_TOL or (largest <= NOISE_TOL and largest > 0.5 * previous):
            return times, iteration
        previous = largest
    raise SimulationError(f"locating the hill events did not converge: last steps {step.ravel()}")


def locate_events(tire, scenario: Scenario, result: SimulationResult, p_model, options):
    """The exact events of one run, from the grid guesses of ``result``.

    Raises
    ------
    SimulationError
        Newton's method did not converge in 8 iterations or the events left
        their order.
    """
    guesses, n = grid_events(result)
    labels = tuple(sorted(guesses, key=guesses.get))
    times = np.array([guesses[k] for k in labels])
    phases = sample_phases(scenario, times)
    samples = samples_function(tire, scenario, phases, options)
    P = np.asarray(p_model, dtype=float)[:, None]
    times, iterations = refine_events(samples, P, times[:, None], labels, phases, scenario)
    return HillEvents(labels=labels, times=times[:, 0], crossings=n, newton_iterations=iterations)
