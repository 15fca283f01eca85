"""Central finite differences of the hill outputs: the check of the sensitivities.

Each output is recomputed at p*(1 +- h) with the events located again, so
the differences see the same output definitions as the sensitivities
(:mod:`studies.events`).  The step error is O(h^2); the integration error
divided by h is the other part, so tight tolerances are needed.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

import numpy as np

from tmeasy_sym.params.parameters import QuarterCarParameters, TireParameters
from tmeasy_sym.sim.hill import hill_scenario
from tmeasy_sym.sim.simulation import simulate

from .chain import SAMPLE_ROWS, sample_phases
from .events import locate_events
from .hill_outputs import hill_outputs
from .options import SensitivityOptions, model_names, model_vector, parameter_scales
from .samples import samples_function


def with_value(tire: TireParameters, car: QuarterCarParameters, name: str, value: float):
    """``(tire, car)`` with the model value ``name`` set to ``value`` (validated again)."""
    if name in type(car).field_names():
        return tire, dataclasses.replace(car, **{name: value})
    return dataclasses.replace(tire, **{name: value}), car


def hill_values(tire, car, *, scenario=None, options=None) -> dict[str, float]:
    """The hill outputs (no derivatives), events located as for the sensitivities."""
    scenario = scenario or hill_scenario()
    options = options or SensitivityOptions()
    result = simulate(scenario, tire=tire, car=car)
    P = model_vector(tire, car)
    events = locate_events(tire, scenario, result, P, options)
    samples = samples_function(tire, scenario, sample_phases(scenario, events.times), options)
    S = samples(P, events.times)
    values, _ = hill_outputs(S, np.zeros((len(SAMPLE_ROWS), S.shape[1], 0)), events)
    return values


def central_differences(
    evaluate: Callable[[TireParameters, QuarterCarParameters], dict[str, float]],
    tire: TireParameters,
    car: QuarterCarParameters,
    parameters: Sequence[str],
    *,
    step: float = 1e-3,
) -> dict[str, dict[str, float]]:
    """d(output)/dp by central differences with relative step ``step``.

    Parameters
    ----------
    evaluate : callable
        ``(tire, car) -> {output: value}``.
    parameters : sequence of str
        Model values by name.
    step : float
        Relative step h: p -> p*(1 +- h) (absolute for a zero value).

    Returns
    -------
    Output name -> parameter name -> derivative [output unit per parameter unit].
    """
    values = dict(zip(model_names(tire), model_vector(tire, car), strict=True))
    out: dict[str, dict[str, float]] = {}
    for name in parameters:
        p0 = float(values[name])
        delta = step * float(parameter_scales(np.array([p0]))[0])
        plus = evaluate(*with_value(tire, car, name, p0 + delta))
        minus = evaluate(*with_value(tire, car, name, p0 - delta))
        for key in plus:
            out.setdefault(key, {})[name] = (plus[key] - minus[key]) / (2 * delta)
    return out
