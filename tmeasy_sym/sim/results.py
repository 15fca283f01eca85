"""Result objects: frozen, with units in the output names, and one way to use them.

Every result of the project (simulation, braking OCP, baselines, sweeps)
follows :class:`ResultMixin`: it has ``outputs`` (a dict ``"name [unit]"`` ->
ndarray along its index, the time ``t`` [s] for a trajectory), ``success``,
``status`` and ``message``, and offers

- :meth:`~ResultMixin.to_dict`: JSON-able (lists, NaN and inf as None), with
  the library's version under ``"version"``;
- :meth:`~ResultMixin.to_pandas`: a DataFrame of the index and the outputs,
  the columns named plainly (``"x"``), their units in ``df.attrs["units"]``
  (``{"t": "s", "x": "m", ...}``; pandas is the optional extra
  ``tmeasy-sym[pandas]``);
- :meth:`~ResultMixin.plot`: a matplotlib ``Figure`` made without pyplot, so
  the global backend is left alone.
"""

from __future__ import annotations

import csv
import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ParameterError
from ..extras import require_extra
from ..files import atomic_write
from ..version import library_version


def jsonable(value: Any) -> Any:
    """``value`` with arrays as lists, NumPy scalars as Python numbers, NaN/inf as None.

    Dataclasses become dicts of their fields; tuples become lists.
    """
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, np.generic):
        return jsonable(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, (str, int, float, bool)) or value is None:
        return value
    return repr(value)


def split_label(label: str) -> tuple[str, str | None]:
    """``"x [m]"`` -> ``("x", "m")``; a label without a unit -> ``(label, None)``."""
    name, bracket, rest = label.partition(" [")
    if bracket and rest.endswith("]"):
        return name, rest[:-1]
    return label, None


def require_pandas():
    """The pandas module, or MissingExtraError (an ImportError) saying how to install it."""
    return require_extra("pandas", "pandas", "to_pandas()")


class ResultMixin:
    """``to_dict``, ``to_pandas`` and ``plot`` for a result with ``outputs``.

    A class using it provides ``outputs``, ``success``, ``status`` and
    ``message``; trajectories also ``t``.  It may override :meth:`_index`
    (the independent variable, default ``("t [s]", self.t)``),
    :meth:`_extra_dict` (more JSON-able entries) and ``PLOT_PANELS``
    (default panels of :meth:`plot`: tuples of output names).
    """

    __slots__ = ()

    def __post_init__(self) -> None:
        """An empty ``status`` becomes "finished" or "failed", from ``success``."""
        if not getattr(self, "status", "set"):
            object.__setattr__(self, "status", "finished" if self.success else "failed")

    #: Default panels of :meth:`plot` (names missing from ``outputs`` are skipped).
    PLOT_PANELS: tuple[tuple[str, ...], ...] = ()

    def _index(self) -> tuple[str, np.ndarray]:
        return "t [s]", np.asarray(self.t)

    def _extra_dict(self) -> dict[str, Any]:
        return {}

    def to_dict(self) -> dict[str, Any]:
        """A JSON-able dict: version, success, status, message, index, outputs, extras."""
        label, index = self._index()
        out = {
            "version": library_version(),
            "success": bool(self.success),
            "status": self.status,
            "message": self.message,
            "index": label,
            label.split(" [")[0]: index,
            "outputs": dict(self.outputs),
            **self._extra_dict(),
        }
        return jsonable(out)

    def to_pandas(self):
        """A DataFrame with the index column and one column per output, named plainly.

        The columns are the names without their units (``"t"``, ``"x"``,
        ``"Fx"``); ``df.attrs["units"]`` maps each of them to its unit
        (``{"t": "s", "x": "m", "Fx": "N", ...}``; a column whose label has no
        unit, such as a sweep's parameter without one, has no entry).

        Raises
        ------
        ImportError
            pandas is not installed (install the extra ``tmeasy-sym[pandas]``).
        ValueError
            Two outputs have the same name in different units.
        """
        pandas = require_pandas()
        label, index = self._index()
        columns, units = {}, {}
        for text, values in [(label, index), *self.outputs.items()]:
            name, unit = split_label(text)
            if name in columns:
                raise ValueError(f"to_pandas: two columns are named {name!r} ({text!r})")
            columns[name] = np.asarray(values)
            if unit is not None:
                units[name] = unit
        frame = pandas.DataFrame(columns)
        frame.attrs["units"] = units
        return frame

    def plot(self, names: Sequence[str] | None = None, *, title: str | None = None):
        """A figure of the outputs over the index, one panel per name.

        Parameters
        ----------
        names : sequence of str, optional
            Outputs to show, one panel each; default the class's
            ``PLOT_PANELS`` (or every output when it has none), without the
            panels whose outputs are constant.
        title : str, optional
            Figure title (default: what was simulated, and the message of a failure).

        Returns
        -------
        matplotlib.figure.Figure
            Not attached to pyplot: show it in a notebook, or ``fig.savefig``.
        """
        panels = _panels(self.outputs, names, self.PLOT_PANELS)
        return line_figure(self._index(), self.outputs, panels, title or self._title())

    def _title(self) -> str:
        text = type(self).__name__
        return f"{text}: {self.message}" if self.message else text


def _panels(outputs, names, default) -> list[tuple[str, ...]]:
    if names is not None:
        if isinstance(names, str):
            names = (names,)
        unknown = [n for n in names if n not in outputs]
        if unknown:
            raise ParameterError("names", unknown, f"are not outputs; known: {', '.join(outputs)}")
        return [(n,) for n in names]
    panels = [tuple(n for n in p if n in outputs) for p in default] or [(n,) for n in outputs]
    panels = [p for p in panels if p]
    varying = [p for p in panels if not all(_constant(outputs[n]) for n in p)]
    return varying or panels  # a default panel of constant outputs is left out


def _constant(values) -> bool:
    values = np.asarray(values, dtype=float)
    finite = values[np.isfinite(values)]
    return finite.size == 0 or bool(np.ptp(finite) <= 1e-12 * max(1.0, np.max(np.abs(finite))))


def line_figure(index: tuple[str, np.ndarray], outputs: dict, panels, title: str = ""):
    """A ``matplotlib.figure.Figure`` with one panel of lines per tuple of output names."""
    from matplotlib.figure import Figure

    label, x = index
    n = max(1, len(panels))
    fig = Figure(figsize=(8, 1.9 * n + 0.8), layout="constrained")
    axes = np.atleast_1d(fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0])
    for ax, panel in zip(axes, panels, strict=False):
        for name in panel:
            ax.plot(x, np.asarray(outputs[name]), label=name)
        ax.set_ylabel(panel_label(panel))
        if len(panel) > 1:  # beside the axes, where it covers no line
            ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel(label)
    if title:
        fig.suptitle(title)
    return fig


def panel_label(names: Sequence[str]) -> str:
    """The y label of a panel of outputs: ``"Fx, Fz [N]"`` where they share a unit,
    ``"TB (fl, fr) [N m]"`` where they are one quantity of several wheels.

    Names without a shared ``" [unit]"`` suffix are joined whole.
    """
    parts = [name.rsplit(" [", 1) for name in names]
    units = {part[1] for part in parts if len(part) == 2}
    if len(units) == 1 and all(len(part) == 2 for part in parts):
        bases = [part[0].rsplit("_", 1) for part in parts]
        if len(names) > 1 and all(len(b) == 2 for b in bases) and len({b[0] for b in bases}) == 1:
            return f"{bases[0][0]} ({', '.join(b[1] for b in bases)}) [{units.pop()}"
        return f"{', '.join(part[0] for part in parts)} [{units.pop()}"
    return ", ".join(names)


@dataclass(frozen=True, slots=True, kw_only=True)
class TrajectoryResult(ResultMixin):
    """The fields and methods every simulation's result shares: a time grid and outputs.

    Attributes
    ----------
    t : ndarray
        Output time grid [s].
    outputs : dict
        Named outputs with units, e.g. ``"Fx [N]"``, ``"TB [N m]"``.
    stats : dict
        Integrator statistics and the wall time.
    success, message :
        Whether the integration finished, and the solver's words if not.
    scenario :
        The scenario that was run.
    status : str
        ``"finished"`` or ``"failed"`` (from ``success`` unless given).
    """

    t: np.ndarray
    outputs: dict[str, np.ndarray]
    stats: dict[str, Any]
    success: bool
    message: str
    scenario: Any = field(default=None, repr=False)
    status: str = ""

    def at(self, name: str, time: float) -> float:
        """Output ``name`` linearly interpolated at ``time`` [s]."""
        return float(np.interp(time, self.t, self.outputs[name]))

    def write_csv(self, path) -> None:
        """Write ``t [s]`` and every output as columns of a CSV file.

        The file is written atomically (:func:`tmeasy_sym.files.atomic_write`):
        a failure mid-way leaves ``path`` as it was.
        """
        names = list(self.outputs)
        with atomic_write(path, newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(["t [s]", *names])
            columns = [self.t, *(self.outputs[n] for n in names)]
            writer.writerows(zip(*(c.tolist() for c in columns), strict=True))


@dataclass(frozen=True, slots=True, kw_only=True)
class SimulationResult(TrajectoryResult):
    """Result of :func:`tmeasy_sym.sim.simulation.simulate`.

    The fields of :class:`TrajectoryResult` (``t``, ``outputs``, ``stats``
    with the integrator statistics per phase, ``success``, ``message``,
    ``scenario``, ``status``) and

    Attributes
    ----------
    states : dict
        ``x``, ``v``, ``Omega``, ``xe`` along ``t``.
    tire_name : str
        The name of the tire that was simulated (``TireParameters.name``).
    road :
        The road of the vertical quarter car
        (:func:`~tmeasy_sym.sim.vertical_simulation.simulate_vertical`), else None.
    """

    PLOT_PANELS = (
        ("x [m]",),
        ("v [m/s]", "r*Omega [m/s]"),
        ("Fx [N]", "Fz [N]"),
        ("TD [N m]", "TB [N m]"),
    )

    states: dict[str, np.ndarray]
    tire_name: str = ""
    road: Any = field(default=None, repr=False)

    def _extra_dict(self) -> dict[str, Any]:
        return {"states": self.states, "stats": self.stats, "scenario": self.scenario}

    def _title(self) -> str:
        """What was simulated: the car, the scenario and the tire; the message on failure."""
        car = "Vertical quarter car" if "zW" in self.states else "Quarter car"
        text = car
        if self.scenario is not None:
            text += f", {getattr(self.scenario, 'name', '')!s} maneuver"
            slope = getattr(self.scenario, "alpha_deg", 0.0)
            text += f" on a {slope:g} deg slope" if slope else ""
        if self.tire_name:
            text += f", tire '{self.tire_name}'"
        return text if self.success else f"{text}: {self.message}"
