"""Events of the hill maneuver located exactly: the stop and the hold oscillation's crossings.

:func:`tmeasy_sym.hill.hill_summary` reads the stop and the oscillation from
the 5 ms output grid.  The sensitivities need the events as smooth functions
of the parameters, so they are defined exactly and found by Newton's method
on the chained integrators of :mod:`studies.chain`:

- the stop time t_s is the first root of v(t) after the brake onset;
- the crossing times c_k are the roots of Fx(t) - Fx(t_end) (t_end the end
  of the hold) in the window [t_stop_grid, t_stop_grid + 4 s] of
  :func:`tmeasy_sym.hill.oscillation_frequency`, the first one dropped; the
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
from tmeasy_sym.hill import stop_index, zero_crossings
from tmeasy_sym.results import SimulationResult
from tmeasy_sym.scenario import Scenario

from .chain import SAMPLE_ROWS, chain_function, sample_phases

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


def phase_start(scenario: Scenario, label: str) -> float:
    """Start time [s] of the phase labelled ``label``."""
    start = 0.0
    for phase in scenario.phases:
        if phase.label == label:
            return start
        start += phase.duration
    raise SimulationError(f"the scenario '{scenario.name}' has no phase '{label}'")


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


def _residuals(S: np.ndarray, labels: tuple[str, ...]) -> np.ndarray:
    """Newton steps g/g' of the events (0 for the fixed samples)."""
    end = labels.index("hold_end")
    step = np.zeros(len(labels))
    for j, label in enumerate(labels):
        if label == "stop":
            step[j] = S[ROW["v"], j] / S[ROW["dv_dt"], j]
        elif label in ("first", "last"):
            step[j] = (S[ROW["Fx"], j] - S[ROW["Fx"], end]) / S[ROW["dFx_dt"], j]
    return step


def locate_events(
    tire, scenario: Scenario, result: SimulationResult, p_model, options, *, tol=1e-8
) -> HillEvents:
    """Refine the grid events by Newton's method on the chained integrators.

    Converged when every Newton step is below ``tol`` [s].  The attainable
    accuracy is set by the integration: cutting the chain at another time
    changes IDAS's steps, and a late crossing of the decayed oscillation
    (|dFx/dt| of a few N/s) moves by about 1e-8 s at reltol = 1e-10.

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
    chain = chain_function(tire, scenario, phases, options)
    for iteration in range(1, 9):
        step = _residuals(np.array(chain(p_model, times)), labels)
        times = times - step
        if np.any(np.diff(times) <= 0) or sample_phases(scenario, times) != phases:
            raise SimulationError(
                f"the hill events left their order: {dict(zip(labels, times, strict=True))}"
            )
        if np.max(np.abs(step)) <= tol:
            return HillEvents(labels=labels, times=times, crossings=n, newton_iterations=iteration)
    raise SimulationError(f"locating the hill events did not converge: last steps {step}")
