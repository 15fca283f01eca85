"""Figure of a vehicle maneuver: the path seen from above and the signals over time.

Only the panels with content for the maneuver are drawn: a signal that stays
constant (the steering of a straight maneuver, the slips of held wheels) gets
no panel.  A parked vehicle (every phase brakes, none drives or steers: the
side slope) is shown by its creep instead: the distance crept downhill [mm]
and the creep velocity [mm/s] over the creep window, beside the lateral tire
forces that hold it and the brake torques.  Lengths and torques are given in
the unit that suits their size (mm or m, N m or kN m), and the path has an
equal aspect, so that its shape is the true one.

Made without pyplot (:func:`tmeasy_sym.sim.plotting.new_figure`) and saved
atomically (:func:`tmeasy_sym.sim.plotting.save_figure`).
"""

from __future__ import annotations

import math

import numpy as np

from ..laws.vehicle_loads import WHEELS
from .plotting import new_figure, save_figure
from .vehicle_simulation import VehicleResult

#: Time [s] after which the parked vehicle's start-up transient has settled
#: (as :func:`~tmeasy_sym.sim.vehicle_summary.side_slope_summary`: at most half the run).
CREEP_SETTLE = 10.0


def vehicle_figure(result: VehicleResult, *, title: str = ""):
    """Top view of the path (equal aspect) and the panels with content for the maneuver.

    Driving maneuvers: speed, steering angle, normalized longitudinal slips
    and the wheel torques.  A parked vehicle (:func:`parked`): the distance
    crept downhill and the creep velocity, the lateral tire forces and the
    brake torques.  Panels whose signals are constant are left out.
    """
    panels = _creep_panels(result) if parked(result) else _drive_panels(result)
    panels = [p for p in panels if p is not None]
    X, Y = np.ptp(result.outputs["X [m]"]), np.ptp(result.outputs["Y [m]"])
    wide = X > 2.0 * Y  # a long path gets the full width; a short or tall one a cell
    cells = panels if wide else [_path, *panels]
    rows = int(wide) + -(-len(cells) // 2)
    fig = new_figure(figsize=(10, 2.9 * rows + 0.6), layout="constrained")
    grid = fig.add_gridspec(rows, 2)
    if wide:
        _path(fig.add_subplot(grid[0, :]), result)
    for k, draw in enumerate(cells):
        row = int(wide) + k // 2
        alone = k == len(cells) - 1 and len(cells) % 2 == 1
        ax = fig.add_subplot(grid[row, :] if alone else grid[row, k % 2])
        if draw is _path:
            _path(ax, result)
            continue
        draw(ax)
        ax.grid(True, alpha=0.3)
        if len(ax.get_lines()) > 1:
            ax.legend(fontsize=7, loc="best")
    name = getattr(result.scenario, "name", "")
    fig.suptitle(title or f"Two-track vehicle, {name} maneuver")
    return fig


def plot_vehicle(result: VehicleResult, path, *, title: str = "") -> None:
    """Write :func:`vehicle_figure` to ``path`` (format from the suffix), atomically."""
    save_figure(vehicle_figure(result, title=title), path)


def parked(result: VehicleResult) -> bool:
    """Whether every phase holds the brakes with neither drive, steering nor controllers."""
    phases = getattr(result.scenario, "phases", ())
    return bool(phases) and all(
        p.TBmax > 0 and p.TD == 0 and p.delta == 0 and not (p.driver or p.abs) and p.speed is None
        for p in phases
    )


def _constant(*series) -> bool:
    values = np.concatenate([np.asarray(s, dtype=float).ravel() for s in series])
    return bool(np.ptp(values) <= 1e-9 * max(1.0, float(np.max(np.abs(values)))))


def _scale(values, unit: str, big: str, factor: float = 1e3) -> tuple[float, str]:
    """(scale, unit): ``big`` (values/factor) where |values| reach ``factor``, else ``unit``."""
    peak = max(float(np.max(np.abs(np.asarray(v, dtype=float)))) for v in values)
    return (1.0 / factor, big) if peak >= factor else (1.0, unit)


def _path(ax, result: VehicleResult) -> None:
    """The centre of gravity's path from above, in m or mm, with equal aspect."""
    out = result.outputs
    X, Y = np.asarray(out["X [m]"]), np.asarray(out["Y [m]"])
    extent = max(float(np.ptp(X)), float(np.ptp(Y)))
    scale, unit = (1e3, "mm") if extent < 1.0 else (1.0, "m")
    ax.plot(X * scale, Y * scale, label="centre of gravity")
    if result.scenario is not None and result.scenario.path == "circle":
        R = result.scenario.radius
        phi = np.linspace(0.0, max(1e-3, float(np.max(X)) / R * 1.2), 200)
        ax.plot(R * np.sin(phi) * scale, R * (1 - np.cos(phi)) * scale, "k--", lw=0.8,
                label="reference path")  # fmt: skip
    ax.plot(X[-1] * scale, Y[-1] * scale, "o", color="C0", ms=4, label="end")
    ax.set_aspect("equal", adjustable="datalim")
    ax.ticklabel_format(useOffset=False, style="plain")
    ax.set_xlabel(f"X [{unit}]")
    ax.set_ylabel(f"Y [{unit}]")
    ax.set_title("path, seen from above (equal scales)", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="best")


def _lines(ylabel, series, t, *, scale=1.0):
    """A panel drawer of ``series`` ((values, label), ...) over t."""

    def draw(ax):
        for values, label in series:
            ax.plot(t, np.asarray(values) * scale, label=label)
        ax.set_ylabel(ylabel)
        ax.set_xlabel("t [s]")

    return draw


def _wheels(out, name: str):
    return [(out[f"{name}_{w} [{'-' if name == 'sxN' else 'N m' if name == 'TB' else 'N'}]"], w)
            for w in WHEELS]  # fmt: skip


def _torques(result: VehicleResult):
    """The brake torques of the wheels, with the drive torque where there is one."""
    out, t = result.outputs, result.t
    series, name = _wheels(out, "TB"), "brake torque TB"
    if not _constant(out["TD [N m]"]):
        series = [(out["TD [N m]"], "drive TD (each)"), *((v, f"TB {w}") for v, w in series)]
        name = "torques TD, TB"
    if _constant(*(v for v, _ in series)):
        return None
    scale, unit = _scale([v for v, _ in series], "N m", "kN m")
    return _lines(f"{name} [{unit}]", series, t, scale=scale)


def _drive_panels(result: VehicleResult) -> list:
    out, t = result.outputs, result.t
    speed = [(out["vx [m/s]"], "vx"), (out["vy [m/s]"], "vy")]
    panels = [_lines("speed [m/s]", speed, t)]
    if not _constant(out["delta [rad]"]):
        panels.append(_lines("steering delta [deg]", [(out["delta [rad]"], "delta")], t,
                             scale=180.0 / math.pi))  # fmt: skip
    slips = _wheels(out, "sxN")
    if not _constant(*(v for v, _ in slips)):
        panels.append(_lines("longitudinal slip sxN [-]", slips, t))
    panels.append(_torques(result))
    return panels


def creep_window(result: VehicleResult) -> tuple[float, float]:
    """(start, end) [s] of the parked vehicle's creep: after :data:`CREEP_SETTLE`."""
    end = float(result.t[-1])
    return min(CREEP_SETTLE, end / 2), end


def _creep_panels(result: VehicleResult) -> list:
    """Distance crept downhill, creep velocity, lateral forces and brake torques."""
    out, t = result.outputs, result.t
    beta = getattr(result.scenario, "beta_deg", 0.0)
    downhill = -1.0 if beta >= 0 else 1.0  # gravity pulls towards -Y for beta > 0
    side = "-Y" if downhill < 0 else "+Y"
    a, b = creep_window(result)
    Y = np.asarray(out["Y [m]"])
    crept = downhill * (Y - Y[0]) * 1e3
    Y_a, Y_b = (float(np.interp(time, t, Y)) for time in (a, b))
    mean = downhill * (Y_b - Y_a) / (b - a) * 1e3
    text = f"mean {mean:.4g} mm/s ({a:g} - {b:g} s)"

    def distance(ax):
        ax.plot(t, crept, label="simulated")
        span = np.array([a, b])
        ax.plot(span, downhill * (Y_a - Y[0]) * 1e3 + mean * (span - a), "k--", lw=1, label=text)
        ax.set_ylabel(f"crept downhill ({side}) [mm]")
        ax.set_xlabel("t [s]")
        ax.set_title("distance crept", fontsize=10)

    def velocity(ax):
        m = (t >= a) & (t <= b)
        ax.plot(t[m], downhill * np.asarray(out["vy [m/s]"])[m] * 1e3, label="simulated vy")
        ax.axhline(mean, color="k", ls="--", lw=1, label=text)
        ax.set_ylim(min(0.0, 1.3 * mean), max(0.0, 1.3 * mean))  # from rest: the creep's size
        ax.set_ylabel("creep velocity downhill [mm/s]")
        ax.set_xlabel(f"t [s]  (creep window {a:g} - {b:g} s)")
        ax.set_title("creep velocity", fontsize=10)

    forces = [(out[f"Fy_{w} [N]"], w) for w in WHEELS]
    scale, unit = _scale([v for v, _ in forces], "N", "kN")
    lateral = _lines(f"lateral tire force Fy [{unit}]", forces, t, scale=scale)
    return [distance, velocity, lateral, _torques(result)]
