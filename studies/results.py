"""Frozen results of the sensitivity studies.

They follow the names of :mod:`tmeasy_sym.sim.results` where they fit:
``success``, ``status``, ``message``, ``to_dict`` (JSON-able, with the
version), ``to_pandas`` (one row per output) and ``plot`` (a matplotlib
Figure made without pyplot).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tmeasy_sym.sim.results import jsonable, library_version, require_pandas

from .options import elasticity


@dataclass(frozen=True, slots=True, kw_only=True)
class OutputSensitivity:
    """One output, its derivatives and elasticities.

    Attributes
    ----------
    value : float
        The output, in ``unit``.
    unit : str
    derivatives : dict
        Parameter name -> dy/dp [unit per parameter unit].
    elasticities : dict
        Parameter name -> (p/y)*(dy/dp) [-].
    """

    value: float
    unit: str
    derivatives: dict[str, float]
    elasticities: dict[str, float]

    def as_dict(self) -> dict[str, float | str]:
        """``{"value", "unit", "d_d<name>", ..., "elasticity_<name>", ...}``."""
        out: dict[str, float | str] = {"value": self.value, "unit": self.unit}
        out.update({f"d_d{k}": v for k, v in self.derivatives.items()})
        out.update({f"elasticity_{k}": v for k, v in self.elasticities.items()})
        return out


def output_sensitivity(value, unit, gradient, names, parameter_values) -> OutputSensitivity:
    """Bundle a value and its gradient (ordered as ``names``)."""
    gradient = np.asarray(gradient, dtype=float)
    return OutputSensitivity(
        value=float(value),
        unit=unit,
        derivatives={n: float(g) for n, g in zip(names, gradient, strict=True)},
        elasticities={
            n: elasticity(float(value), float(g), parameter_values[n])
            for n, g in zip(names, gradient, strict=True)
        },
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class SensitivityResult:
    """Outputs of a study with their sensitivities.

    Attributes
    ----------
    parameters : dict
        Name -> value of each parameter differentiated with respect to.
    outputs : dict
        Output name -> :class:`OutputSensitivity`.
    method : str
        How the derivatives were obtained.
    stats : dict
        Wall times [s], solver statistics, events.
    success : bool
    message : str
    status : str
        ``"finished"`` or ``"failed"`` (from ``success`` unless given).
    """

    parameters: dict[str, float]
    outputs: dict[str, OutputSensitivity]
    method: str
    stats: dict[str, Any] = field(default_factory=dict)
    success: bool = True
    message: str = ""
    status: str = ""

    def __post_init__(self) -> None:
        if not self.status:
            object.__setattr__(self, "status", "finished" if self.success else "failed")

    def to_dict(self) -> dict[str, Any]:
        """JSON-able: version, success, status, message, method, parameters, outputs, stats."""
        return jsonable(
            {
                "version": library_version(),
                "success": self.success,
                "status": self.status,
                "message": self.message,
                "method": self.method,
                "parameters": self.parameters,
                "outputs": self.as_dict(),
                "stats": self.stats,
            }
        )

    def to_pandas(self):
        """A DataFrame with one row per output: value, unit, d_d<p>, elasticity_<p>.

        Raises
        ------
        ImportError
            pandas is not installed (the extra ``tmeasy-sym[pandas]``).
        """
        pandas = require_pandas()
        return pandas.DataFrame.from_dict(self.as_dict(), orient="index")

    def plot(self, *, title: str | None = None):
        """Bar chart of the elasticities (p/y)*(dy/dp) [-] of every output, as a Figure."""
        from matplotlib.figure import Figure

        names = list(self.outputs)
        params = list(self.parameters)
        fig = Figure(figsize=(8, 0.45 * len(names) + 1.5), layout="constrained")
        ax = fig.subplots()
        height = 0.8 / max(1, len(params))
        y = np.arange(len(names))
        for k, p in enumerate(params):
            e = [self.outputs[n].elasticities[p] for n in names]
            ax.barh(y + k * height, e, height, label=p)
        ax.set_yticks(y + 0.4 - height / 2, names, fontsize=8)
        ax.set_xlabel("elasticity (p/y)*(dy/dp) [-]")
        ax.axvline(0.0, color="k", lw=0.8)
        ax.legend(fontsize=8)
        ax.set_title(title or f"Sensitivities ({self.method})")
        return fig

    def as_dict(self) -> dict[str, dict]:
        """Output name -> :meth:`OutputSensitivity.as_dict` (JSON-able)."""
        return {name: out.as_dict() for name, out in self.outputs.items()}

    def value(self, name: str) -> float:
        """Value of output ``name``."""
        return self.outputs[name].value

    def derivative(self, name: str, parameter: str) -> float:
        """d(output)/d(parameter)."""
        return self.outputs[name].derivatives[parameter]
