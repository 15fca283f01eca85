"""Result objects: frozen, with units in the output names."""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True, slots=True, kw_only=True)
class SimulationResult:
    """Result of :func:`tmeasy_sym.sim.simulation.simulate`.

    Attributes
    ----------
    t : ndarray
        Output time grid [s].
    states : dict
        ``x``, ``v``, ``Omega``, ``xe`` along ``t``.
    outputs : dict
        Named outputs with units, e.g. ``"Fx [N]"``, ``"TB [N m]"``.
    stats : dict
        Integrator statistics per phase and the wall time.
    success, message :
        Whether the integration finished, and the solver's words if not.
    scenario :
        The scenario that was run.
    """

    t: np.ndarray
    states: dict[str, np.ndarray]
    outputs: dict[str, np.ndarray]
    stats: dict[str, Any]
    success: bool
    message: str
    scenario: Any = field(default=None, repr=False)

    def at(self, name: str, time: float) -> float:
        """Output ``name`` linearly interpolated at ``time`` [s]."""
        return float(np.interp(time, self.t, self.outputs[name]))

    def write_csv(self, path) -> None:
        """Write ``t [s]`` and every output as columns of a CSV file.

        The file is written atomically (:func:`tmeasy_sym.files.atomic_write`):
        a failure mid-way leaves ``path`` as it was.
        """
        from ..files import atomic_write

        names = list(self.outputs)
        with atomic_write(path, newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(["t [s]", *names])
            columns = [self.t, *(self.outputs[n] for n in names)]
            writer.writerows(zip(*(c.tolist() for c in columns), strict=True))
