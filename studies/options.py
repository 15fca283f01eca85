"""Options of the sensitivity studies and the model-parameter vector by name.

The symbolic model takes the tire's and the car's values as one vector
``p_model = (p_tire, p_car)`` (:func:`tmeasy_sym.model.functions.tire_vector`,
:func:`~tmeasy_sym.model.functions.car_vector`); the studies differentiate with
respect to entries of it chosen by name (``"vN"``, ``"cx"``, ``"m"``, ...).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.checks import require_positive
from tmeasy_sym.params.layout import ParameterLayout, model_layout
from tmeasy_sym.params.parameters import QuarterCarParameters, TireParameters

#: The parameters every study reports derivatives for, unless told otherwise.
DEFAULT_PARAMETERS = ("vN", "cx")
#: Integrators of the hill's samples (:attr:`SensitivityOptions.method`).
METHODS = ("auto", "idas")


@dataclass(frozen=True, slots=True, kw_only=True)
class SensitivityOptions:
    """IDAS settings for forward sensitivities.

    The defaults are tighter than :class:`tmeasy_sym.sim.scenario.IntegratorOptions`
    so that the sensitivities agree with central finite differences to 1e-4
    relative; ``fsens_err_con`` puts the sensitivities in the error test.

    Attributes
    ----------
    reltol, abstol : float
        Relative and absolute tolerance of IDAS (states and sensitivities).
    fsens_err_con : bool
        Include the forward sensitivities in IDAS's local error control.
    max_num_steps : int
        Step limit per integrator call.
    second_order_correction : bool
        IDAS's second-order correction in the Newton iteration of the
        augmented (state + sensitivity) system; off, the sensitivities are
        as accurate here and about twice as cheap.
    method : str
        What integrates the hill's samples without derivatives (the Newton
        steps of the events, the values): ``"auto"`` (default) the compiled
        RODAS of :mod:`tmeasy_sym.codegen.variable_step` at these
        tolerances where a C compiler builds it, else IDAS;  ``"idas"``
        IDAS always (the path before RODAS).  Forward sensitivities are
        IDAS's under either.
    """

    reltol: float = 1e-10
    abstol: float = 1e-12
    fsens_err_con: bool = True
    max_num_steps: int = 500_000
    second_order_correction: bool = False
    method: str = "auto"

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ParameterError("method", self.method, f"must be one of {', '.join(METHODS)}")
        for name in ("reltol", "abstol"):
            require_positive(name, getattr(self, name))
        for name in ("fsens_err_con", "second_order_correction"):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(name, getattr(self, name), "must be True or False")
        if not isinstance(self.max_num_steps, int) or self.max_num_steps < 1:
            raise ParameterError("max_num_steps", self.max_num_steps, "must be an integer >= 1")

    def idas(self) -> dict:
        """The options dict of ``casadi.integrator(..., "idas", ...)``."""
        return {
            "reltol": self.reltol,
            "abstol": self.abstol,
            "fsens_err_con": self.fsens_err_con,
            "max_num_steps": self.max_num_steps,
            "second_order_correction": self.second_order_correction,
        }


def model_names(tire: TireParameters) -> tuple[str, ...]:
    """Names of the entries of ``p_model``: the tire's model values, then the car's."""
    return model_layout(tire).names


def model_vector(tire: TireParameters, car: QuarterCarParameters) -> np.ndarray:
    """``p_model = (p_tire, p_car)`` of ``tire`` and ``car`` (:func:`model_layout`)."""
    return model_layout(tire).pack(tire=tire, car=car)


def parameter_indices(tire: TireParameters, names: Sequence[str]) -> tuple[int, ...]:
    """Positions of ``names`` in ``p_model``.

    Raises
    ------
    ParameterError
        A name is not a model value of this tire or of the car, or is repeated.
    """
    layout: ParameterLayout = model_layout(tire)
    if isinstance(names, str) or len(names) == 0:
        raise ParameterError("parameters", names, "must be a non-empty sequence of names")
    out = []
    for name in names:
        if name not in layout.names:
            known = ", ".join(layout.names)
            raise ParameterError("parameters", name, f"is not a model value; known: {known}")
        if layout.index(name) in out:
            raise ParameterError("parameters", name, "is given twice")
        out.append(layout.index(name))
    return tuple(out)


def parameter_scales(values: np.ndarray) -> np.ndarray:
    """Scales of the relative parameter directions: |p| where p != 0, else 1.

    The studies differentiate along ``p = p0 + scale*q`` at ``q = 0``, so the
    IDAS sensitivities are of the size of the states (well scaled for the
    error test) and ``dy/dp = (dy/dq)/scale``.
    """
    values = np.asarray(values, dtype=float)
    return np.where(values != 0.0, np.abs(values), 1.0)


def elasticity(value: float, derivative: float, parameter: float) -> float:
    """(p/y)*(dy/dp) [-]; NaN where the output y is 0."""
    if value == 0.0:
        return math.nan
    return float(parameter * derivative / value)
