"""Figure of a vehicle maneuver: the path seen from above and the signals over time.

Made without pyplot (:func:`tmeasy_sym.sim.plotting.new_figure`) and saved
atomically (:func:`tmeasy_sym.sim.plotting.save_figure`).
"""

from __future__ import annotations

import numpy as np

from ..model.vehicle_loads import WHEELS
from .plotting import new_figure, save_figure
from .vehicle_simulation import VehicleResult


def vehicle_figure(result: VehicleResult, *, title: str = ""):
    """Top view of the path (X, Y), speed, the four slips, brake torques and steering."""
    out, t = result.outputs, result.t
    fig = new_figure(figsize=(10, 8), layout="constrained")
    grid = fig.add_gridspec(3, 2)
    top = fig.add_subplot(grid[0, :])
    top.plot(out["X [m]"], out["Y [m]"], label="centre of gravity")
    if result.scenario is not None and result.scenario.path == "circle":
        R = result.scenario.radius
        phi = np.linspace(0.0, max(1e-3, float(np.max(out["X [m]"])) / R * 1.2), 200)
        top.plot(R * np.sin(phi), R * (1 - np.cos(phi)), "k--", lw=0.8, label="path")
    top.set_xlabel("X [m]")
    top.set_ylabel("Y [m]")
    top.set_title("path, seen from above")
    top.legend(fontsize=8)
    panels = [
        ("speed [m/s]", [("vx [m/s]", "vx"), ("vy [m/s]", "vy")], 1.0),
        ("delta [deg]", [("delta [rad]", "delta")], 180.0 / np.pi),
        ("sxN [-]", [(f"sxN_{w} [-]", w) for w in WHEELS], 1.0),
        ("TB [kN m]", [(f"TB_{w} [N m]", w) for w in WHEELS], 1e-3),
    ]
    for k, (label, series, scale) in enumerate(panels):
        ax = fig.add_subplot(grid[1 + k // 2, k % 2])
        for key, name in series:
            ax.plot(t, np.asarray(out[key]) * scale, label=name)
        ax.set_ylabel(label)
        ax.set_xlabel("t [s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    for ax in fig.axes:
        ax.grid(True, alpha=0.3)
    fig.suptitle(title or f"two-track vehicle: {getattr(result.scenario, 'name', '')}")
    return fig


def plot_vehicle(result: VehicleResult, path, *, title: str = "") -> None:
    """Write :func:`vehicle_figure` to ``path`` (format from the suffix), atomically."""
    save_figure(vehicle_figure(result, title=title), path)
