"""Sweeps of one tire or car value: hill outputs, closed forms and optimal braking.

:func:`sweep` evaluates, for each value of the swept parameter, the hill
outputs with their derivative along the parameter (:mod:`studies.batch`),
the linearized hold (:mod:`studies.linear`), the closed-form predictions
(:mod:`studies.analytic`) and, if asked, the optimal stopping distance with
its post-optimal derivative (:mod:`studies.braking`).  The result holds one
column per quantity and writes CSV and JSON.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from tmeasy_sym.errors import ParameterError
from tmeasy_sym.sim.hill import hill_scenario
from tmeasy_sym.sim.results import ResultMixin, jsonable

from .analytic import hold_prediction
from .batch import hill_batch
from .finite_differences import with_value
from .hill_outputs import OUTPUT_UNITS
from .hill_sensitivity import hold_phase
from .linear import LINEAR_UNITS, linearized_hold
from .options import SensitivityOptions, model_names

#: The sweeps of the study: vN log spaced [m/s], cx [N/m].
VN_VALUES = tuple(np.logspace(-3.0, 0.0, 13))
CX_VALUES = tuple(np.linspace(50e3, 500e3, 10))


@dataclass(frozen=True, slots=True, kw_only=True)
class SweepResult(ResultMixin):
    """One column per quantity along the swept values.

    A result like the others (:class:`tmeasy_sym.sim.results.ResultMixin`),
    indexed by the swept values instead of time: ``outputs`` names each
    column with its unit, ``to_pandas`` has one row per value, ``plot``
    one panel per column (or the given ones) over the parameter.

    Attributes
    ----------
    parameter : str
        Swept model value.
    values : ndarray
        Its values.
    columns : dict
        Name -> ndarray: the hill outputs (``OUTPUT_UNITS``), their
        derivatives ``d_<output>_d<parameter>``, the linearized hold
        (``LINEAR_UNITS``), the closed forms (``predicted_*``), and
        ``stopping_distance_m`` with ``d_stopping_distance_m_d<parameter>``
        when braking was swept.
    units : dict
        Column name -> unit; also the parameter's unit under its name, where
        it has one.
    success, status, message :
        A sweep that ran; a point that fails raises instead.
    """

    parameter: str
    values: np.ndarray
    columns: dict[str, np.ndarray]
    units: dict[str, str]
    success: bool = True
    status: str = "finished"
    message: str = ""

    @property
    def outputs(self) -> dict[str, np.ndarray]:
        """Column ``"name [unit]"`` -> values along :attr:`values` (``to_pandas``:
        the plain names, their units in ``df.attrs["units"]``)."""
        return {f"{n} [{self.units[n]}]": np.asarray(v) for n, v in self.columns.items()}

    def _index(self) -> tuple[str, np.ndarray]:
        unit = self.units.get(self.parameter)
        label = f"{self.parameter} [{unit}]" if unit else self.parameter
        return label, np.asarray(self.values)

    def write_csv(self, path) -> None:
        """One row per value; the header names carry the units."""
        names = list(self.columns)
        with open(path, "w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow([self.parameter, *(f"{n} [{self.units[n]}]" for n in names)])
            for i, value in enumerate(self.values):
                writer.writerow(
                    [repr(float(value)), *(repr(float(self.columns[n][i])) for n in names)]
                )

    def _extra_dict(self) -> dict:
        return {
            "parameter": self.parameter,
            "values": self.values,
            "columns": self.columns,
            "units": self.units,
        }

    def to_dict(self) -> dict:
        """JSON-able: version, parameter, values, columns (NaN as None), units, outputs."""
        out = ResultMixin.to_dict(self)
        out["values"] = jsonable(np.asarray(self.values, dtype=float))
        return out

    def as_dict(self) -> dict:
        """The same as :meth:`to_dict` (the former name)."""
        return self.to_dict()

    def write_json(self, path) -> None:
        """:meth:`to_dict` as a JSON file."""
        with open(path, "w") as handle:
            json.dump(self.as_dict(), handle, indent=1)


def _predictions(tire, car, alpha_deg) -> dict[str, float]:
    try:
        p = hold_prediction(tire, car, alpha_deg=alpha_deg)
    except ParameterError:
        return dict.fromkeys(PREDICTION_UNITS, math.nan)
    return {
        "predicted_creep_velocity_mm_s": p.creep_velocity_mm_s,
        "standstill_time_constant_s": p.standstill_time_constant_s,
        "predicted_frequency_hz": p.frequency_hz,
        "predicted_decay_rate_1_s": p.decay_rate_1_s,
        "sticking_frequency_hz": p.sticking_frequency_hz,
    }


PREDICTION_UNITS = {
    "predicted_creep_velocity_mm_s": "mm/s",
    "standstill_time_constant_s": "s",
    "predicted_frequency_hz": "Hz",
    "predicted_decay_rate_1_s": "1/s",
    "sticking_frequency_hz": "Hz",
}


def sweep(
    parameter: str,
    values: Sequence[float],
    *,
    tire,
    car,
    scenario=None,
    braking: Callable | None = None,
    options: SensitivityOptions | None = None,
    progress: bool = True,
) -> SweepResult:
    """Hill outputs, closed forms and (optionally) optimal braking along ``values``.

    Parameters
    ----------
    parameter : str
        A tire or car model value (:func:`studies.options.model_names`).
    values : sequence of float
        Its values, in its unit.
    tire, car : the base parameter sets
    scenario : Scenario, optional
        The hill maneuver (default :func:`tmeasy_sym.sim.hill.hill_scenario`).
    braking : callable, optional
        ``braking(points, parameter, progress) -> (distances, derivatives)``
        (:func:`studies.braking_sweep.braking_sweep`); None skips braking.
    options : SensitivityOptions, optional
    progress : bool
        tqdm progress bars.
    """
    if parameter not in model_names(tire):
        raise ParameterError("parameter", parameter, f"known: {', '.join(model_names(tire))}")
    scenario = scenario or hill_scenario()
    values = np.asarray(values, dtype=float)
    points = [with_value(tire, car, parameter, float(v)) for v in values]
    hill = hill_batch(
        points, scenario=scenario, parameters=(parameter,), options=options, progress=progress
    )
    TBmax = hold_phase(scenario).TBmax
    rows = [
        _row(t, c, point, parameter, scenario.alpha_deg, TBmax)
        for (t, c), point in zip(points, hill, strict=True)
    ]
    units = {**OUTPUT_UNITS, **LINEAR_UNITS, **PREDICTION_UNITS}
    unit = _unit(tire, car, parameter)
    units[parameter] = unit
    for k in OUTPUT_UNITS:
        units[f"d_{k}_d{parameter}"] = f"{OUTPUT_UNITS[k]}/({unit})"
    columns = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    if braking is not None:
        distance, derivative = braking(points, parameter, progress)
        columns["stopping_distance_m"] = np.asarray(distance)
        columns[f"d_stopping_distance_m_d{parameter}"] = np.asarray(derivative)
        units["stopping_distance_m"] = "m"
        units[f"d_stopping_distance_m_d{parameter}"] = f"m/({unit})"
    return SweepResult(parameter=parameter, values=values, columns=columns, units=units)


def _row(tire, car, point, parameter, alpha_deg, TBmax) -> dict[str, float]:
    """One sweep row: hill outputs, their derivatives, linearized hold, closed forms."""
    row = {
        **point.values,
        **{f"d_{k}_d{parameter}": v[0] for k, v in point.derivatives.items()},
    }
    lin, _ = linearized_hold(tire, car, alpha_deg=alpha_deg, TBmax=TBmax, parameters=(parameter,))
    row.update(lin)
    row.update(_predictions(tire, car, alpha_deg))
    return row


def _unit(tire, car, name: str) -> str:
    for obj in (tire, car):
        for f in type(obj).__dataclass_fields__.values():
            if f.name == name:
                return f.metadata.get("unit", "-")
    return "-"
