"""Plot the two-track vehicle's optimal stop (a matplotlib Figure, no pyplot).

Four panels: the top view of the path with the lane's edges, the four slips,
the four brake torques and the steering angle.
"""

from __future__ import annotations

import numpy as np

from tmeasy_sym.model.vehicle_loads import WHEELS


def plot_vehicle_braking(result, path) -> None:
    """Write the figure of ``result`` (:class:`.solve.VehicleBrakingResult`).

    Saved atomically (:func:`tmeasy_sym.files.atomic_path`); the format
    follows the suffix of ``path`` (e.g. ``.png``).
    """
    from matplotlib.figure import Figure

    from tmeasy_sym.files import atomic_path

    out, t, p = result.outputs, result.t, result.problem
    fig = Figure(figsize=(11, 7))
    axes = fig.subplots(2, 2)
    top = axes[0, 0]
    top.plot(out["X [m]"], out["Y [m]"], "-", color="C0", label="centre of gravity")
    half = 0.5 * p.lane_width
    if p.curve_radius is None:
        x = np.array([out["X [m]"].min(), out["X [m]"].max()])
        for side in (-half, half):
            top.plot(x, [side, side], "k--", lw=0.8)
    else:
        R = p.curve_radius
        theta = np.linspace(0.0, max(np.arctan2(out["X [m]"], R - out["Y [m]"])) * 1.05, 200)
        for radius in (R - half, R + half):
            top.plot(radius * np.sin(theta), R - radius * np.cos(theta), "k--", lw=0.8)
    top.set_xlabel("X [m]")
    top.set_ylabel("Y [m]")
    top.legend(title="dashed: lane edges")
    panels = ((axes[0, 1], "sxN_{} [-]", "slip sxN [-]"), (axes[1, 0], "TB_{} [N m]", "TB [N m]"))
    for ax, key, label in panels:
        for i, w in enumerate(WHEELS):
            ax.plot(t, out[key.format(w)], color=f"C{i}", label=w)
        ax.set_ylabel(label)
        ax.set_xlabel("t [s]")
        ax.legend(ncols=2)
    axes[1, 1].plot(t, np.degrees(out["delta [rad]"]), color="C0")
    axes[1, 1].set_ylabel("steering angle delta [deg]")
    axes[1, 1].set_xlabel("t [s]")
    for ax in axes.ravel():
        ax.grid(True, alpha=0.3)
    fig.suptitle(
        f"Two-track minimum-distance stop, v0 = {p.v0:g} m/s, mu {p.mu_left:g} left /"
        f" {p.mu_right:g} right: {result.stopping_distance_m:.3f} m (N = {result.nodes})"
    )
    fig.tight_layout()
    with atomic_path(path) as temp:
        fig.savefig(temp, dpi=120)
