"""Frozen results of the sensitivity studies."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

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
    """

    parameters: dict[str, float]
    outputs: dict[str, OutputSensitivity]
    method: str
    stats: dict[str, Any] = field(default_factory=dict)
    success: bool = True
    message: str = ""

    def as_dict(self) -> dict[str, dict]:
        """Output name -> :meth:`OutputSensitivity.as_dict` (JSON-able)."""
        return {name: out.as_dict() for name, out in self.outputs.items()}

    def value(self, name: str) -> float:
        """Value of output ``name``."""
        return self.outputs[name].value

    def derivative(self, name: str, parameter: str) -> float:
        """d(output)/d(parameter)."""
        return self.outputs[name].derivatives[parameter]
