"""Sensitivities of the hill maneuver's outputs by IDAS forward sensitivities.

Entry point :func:`hill_sensitivities`.  The steps:

1. simulate the scenario (:func:`tmeasy_sym.sim.simulation.simulate`) for the
   grid guesses of the events;
2. locate the stop and the oscillation crossings exactly
   (:mod:`studies.events`);
3. evaluate the chained integrators sampled at the events and the fixed
   times, with the Jacobian of the samples in the chosen parameters by
   forward sensitivities (:mod:`studies.chain`);
4. map samples and Jacobian to the outputs, the event derivatives by the
   implicit function theorem (:mod:`studies.hill_outputs`);
5. add the linearized hold (:mod:`studies.linear`): frequency, decay rate
   and damping ratio, differentiated through the creep equilibrium.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from tmeasy_sym.errors import SimulationError
from tmeasy_sym.params.parameters import QuarterCarParameters, TireParameters
from tmeasy_sym.sim.hill import hill_scenario
from tmeasy_sym.sim.scenario import Scenario
from tmeasy_sym.sim.simulation import simulate

from .chain import SAMPLE_ROWS, chain_jacobian, chain_lock, sample_phases
from .events import HillEvents, locate_events
from .hill_outputs import OUTPUT_UNITS, hill_outputs
from .linear import LINEAR_UNITS, linearized_hold
from .options import (
    DEFAULT_PARAMETERS,
    SensitivityOptions,
    model_names,
    model_vector,
    parameter_indices,
    parameter_scales,
)
from .results import SensitivityResult, output_sensitivity


def sampled_jacobian(tire, car, scenario, events: HillEvents, indices, options):
    """Samples (rows SAMPLE_ROWS) at the events and their derivatives d/dp.

    Returns
    -------
    S : ndarray (len(SAMPLE_ROWS), k)
    dS : ndarray (len(SAMPLE_ROWS), k, len(indices)), per parameter unit
    """
    P = model_vector(tire, car)
    scale = parameter_scales(P[list(indices)])
    phases = sample_phases(scenario, events.times)
    J = chain_jacobian(tire, scenario, phases, tuple(indices), options)
    with chain_lock(tire, options):
        S, dS = (np.array(v) for v in J(P, events.times, scale))
    k, rows = S.shape[1], len(SAMPLE_ROWS)
    dS = dS.reshape(k, rows, len(indices)).transpose(1, 0, 2) / scale
    return S, dS


def hill_sensitivities(
    *,
    tire: TireParameters,
    car: QuarterCarParameters,
    scenario: Scenario | None = None,
    parameters: Sequence[str] = DEFAULT_PARAMETERS,
    options: SensitivityOptions | None = None,
    linearized: bool = True,
) -> SensitivityResult:
    """Outputs of the hill maneuver and their derivatives in ``parameters``.

    Parameters
    ----------
    tire, car : parameters
    scenario : Scenario, optional
        A hill maneuver (phases ``brake and hold`` and ``release``); default
        :func:`tmeasy_sym.sim.hill.hill_scenario`.
    parameters : sequence of str
        Tire or car model values by name (:func:`studies.options.model_names`).
    options : SensitivityOptions, optional
    linearized : bool
        Add the linearized hold outputs (``linearized_frequency_hz``,
        ``decay_rate_1_s``, ``damping_ratio``).

    Returns
    -------
    SensitivityResult
        Outputs keyed as :data:`studies.hill_outputs.OUTPUT_UNITS` (and
        LINEAR_UNITS); derivatives per parameter unit (e.g. mm/s per m/s).
    """
    scenario = scenario or hill_scenario()
    options = options or SensitivityOptions()
    parameters = tuple(parameters)
    indices = parameter_indices(tire, parameters)
    start = time.perf_counter()
    result = simulate(scenario, tire=tire, car=car)
    events = locate_events(tire, scenario, result, model_vector(tire, car), options)
    located = time.perf_counter()
    S, dS = sampled_jacobian(tire, car, scenario, events, indices, options)
    values, derivatives = hill_outputs(S, dS, events)
    units = dict(OUTPUT_UNITS)
    if linearized:
        _add_linearized(tire, car, scenario, parameters, values, derivatives, units)
    P = dict(zip(model_names(tire), model_vector(tire, car), strict=True))
    chosen = {n: float(P[n]) for n in parameters}
    outputs = {
        k: output_sensitivity(values[k], units[k], derivatives[k], parameters, chosen)
        for k in units
    }
    end = time.perf_counter()
    stats = {
        "events": dict(zip(events.labels, events.times.tolist(), strict=True)),
        "crossings": events.crossings,
        "newton_iterations": events.newton_iterations,
        "wall_time_events_s": located - start,
        "wall_time_sensitivities_s": end - located,
    }
    return SensitivityResult(
        parameters=chosen,
        outputs=outputs,
        method="IDAS forward sensitivities; event times by the implicit function theorem",
        stats=stats,
    )


def _add_linearized(tire, car, scenario, parameters, values, derivatives, units) -> None:
    """Add the linearized hold's outputs (:mod:`studies.linear`) to the dicts."""
    lin_values, lin_derivatives = linearized_hold(
        tire,
        car,
        alpha_deg=scenario.alpha_deg,
        TBmax=hold_phase(scenario).TBmax,
        parameters=parameters,
    )
    values.update(lin_values)
    derivatives.update(lin_derivatives)
    units.update(LINEAR_UNITS)


def hold_phase(scenario: Scenario):
    """The phase before ``release`` (the brake-and-hold phase)."""
    labels = [p.label for p in scenario.phases]
    if "release" not in labels or labels.index("release") == 0:
        raise SimulationError(f"the scenario '{scenario.name}' has no hold before 'release'")
    return scenario.phases[labels.index("release") - 1]
