"""The hill outputs of many parameter sets at once, through ``Function.map``.

The points are grouped by what fixes the graph (tire structure, sample
labels, phases of the samples); each group's Newton refinements of the
events and its values are single calls of :func:`studies.samples.samples_function`
(the compiled RODAS chain on two threads by default, else the IDAS chain
mapped with ``map(n, "thread", 2)``), its forward-sensitivity Jacobians
single calls of the mapped IDAS chain, in chunks.  Only the grid
simulations that give the starting guesses run one by one.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from tmeasy_sym.sim.hill import hill_scenario
from tmeasy_sym.sim.results import jsonable, library_version, require_pandas
from tmeasy_sym.sim.simulation import simulate, structure_key

from .chain import SAMPLE_ROWS, chain_jacobian, chain_lock, sample_phases
from .events import HillEvents, grid_events, refine_events
from .hill_outputs import hill_outputs
from .options import SensitivityOptions, model_vector, parameter_indices, parameter_scales
from .progress import progress_bar
from .samples import mapped, samples_function


@dataclass(frozen=True, slots=True, kw_only=True)
class PointResult:
    """Hill outputs of one parameter set.

    Attributes
    ----------
    values : dict
        Output -> value (see :data:`studies.hill_outputs.OUTPUT_UNITS`).
    derivatives : dict
        Output -> ndarray of d/dp along the batch's parameters (empty if none).
    events : HillEvents
    success, status, message :
        A point whose simulation fails raises instead, so these say "finished".
    """

    values: dict[str, float]
    derivatives: dict[str, np.ndarray]
    events: HillEvents
    success: bool = True
    status: str = "finished"
    message: str = ""

    @property
    def outputs(self) -> dict[str, float]:
        """The values, as :attr:`values` (the name every result has)."""
        return self.values

    def to_dict(self) -> dict:
        """JSON-able: version, success, status, message, values, derivatives, events."""
        return jsonable(
            {
                "version": library_version(),
                "success": self.success,
                "status": self.status,
                "message": self.message,
                "values": self.values,
                "derivatives": self.derivatives,
                "events": self.events,
            }
        )

    def to_pandas(self):
        """A one-row DataFrame of the values (ImportError without pandas)."""
        return require_pandas().DataFrame([self.values])

    def plot(self, *, title: str | None = None):
        """Bar chart of the values (each output in its own unit), as a Figure."""
        from matplotlib.figure import Figure

        fig = Figure(figsize=(8, 0.35 * len(self.values) + 1.5), layout="constrained")
        ax = fig.subplots()
        ax.barh(list(self.values), [float(v) for v in self.values.values()])
        ax.tick_params(axis="y", labelsize=8)
        ax.set_title(title or "Hill outputs of one parameter set")
        return fig


def hill_batch(
    points: Sequence[tuple],
    *,
    scenario=None,
    parameters: Sequence[str] = (),
    options: SensitivityOptions | None = None,
    chunk: int = 4,
    progress: bool = True,
) -> list[PointResult]:
    """Hill outputs (and d/dp along ``parameters``) of each ``(tire, car)`` point.

    Parameters
    ----------
    points : sequence of (TireParameters, QuarterCarParameters)
    scenario : Scenario, optional
        Default :func:`tmeasy_sym.sim.hill.hill_scenario`.
    parameters : sequence of str
        Model values to differentiate with respect to (none: values only).
    options : SensitivityOptions, optional
    chunk : int
        Points per mapped call.
    progress : bool
        Show a tqdm progress bar.
    """
    scenario = scenario or hill_scenario()
    options = options or SensitivityOptions()
    results: list[PointResult | None] = [None] * len(points)
    with progress_bar(2 * len(points), "hill sweep", progress) as bar:
        guesses = []
        for tire, car in points:
            guesses.append(grid_events(simulate(scenario, tire=tire, car=car)))
            bar.update(1)
        groups: dict[tuple, list[int]] = {}
        for i, (g, _) in enumerate(guesses):
            labels = tuple(sorted(g, key=g.get))
            phases = sample_phases(scenario, [g[lab] for lab in labels])
            key = (structure_key(points[i][0]), labels, phases)
            groups.setdefault(key, []).append(i)
        for (_, labels, phases), members in groups.items():
            for start in range(0, len(members), chunk):
                part = members[start : start + chunk]
                layout = (labels, phases)
                _solve_chunk(points, guesses, part, layout, scenario, parameters, options, results)
                bar.update(len(part))
    return results


def _solve_chunk(points, guesses, part, layout, scenario, parameters, options, results):
    labels, phases = layout
    P = np.column_stack([model_vector(*points[i]) for i in part])
    times = np.column_stack([[guesses[i][0][lab] for lab in labels] for i in part])
    tire = points[part[0]][0]
    samples = samples_function(tire, scenario, phases, options, len(part))
    T, iterations = refine_events(samples, P, times, labels, phases, scenario)
    k, rows = len(labels), len(SAMPLE_ROWS)
    if parameters:
        indices = parameter_indices(tire, parameters)
        scale = np.column_stack([parameter_scales(P[list(indices), j]) for j in range(len(part))])
        J = mapped(chain_jacobian(tire, scenario, phases, indices, options), len(part))
        with chain_lock(tire, options):
            S, dS = (np.array(v) for v in J(P, T, scale))
    else:
        S, dS = samples(P, T), None
    m = len(parameters)
    for j, i in enumerate(part):
        Sj = S[:, j * k : (j + 1) * k]
        if dS is None:
            dSj = np.zeros((rows, k, 0))
        else:
            block = dS[:, j * m : (j + 1) * m].reshape(k, rows, m).transpose(1, 0, 2)
            dSj = block / scale[:, j]
        events = HillEvents(
            labels=labels, times=T[:, j], crossings=guesses[i][1], newton_iterations=iterations
        )
        values, derivatives = hill_outputs(Sj, dSj, events)
        results[i] = PointResult(values=values, derivatives=derivatives, events=events)
