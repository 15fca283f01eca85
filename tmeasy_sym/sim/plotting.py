"""Figures; matplotlib is imported here only, so the model needs no display.

Every figure is a ``matplotlib.figure.Figure`` made without pyplot, so
neither the global backend nor pyplot's figure list is touched, and every
file is written atomically (:func:`save_figure`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .results import SimulationResult


def new_figure(**kw):
    """A ``matplotlib.figure.Figure`` (not registered with pyplot)."""
    from matplotlib.figure import Figure

    return Figure(**kw)


def save_figure(fig, path, *, dpi: int = 110) -> None:
    """Write ``fig`` to ``path`` atomically (:func:`tmeasy_sym.files.atomic_path`).

    The format follows the suffix of ``path`` (e.g. ``.png``, ``.pdf``); an
    interrupted or failed write leaves no partial file at ``path``.
    """
    from ..files import atomic_path

    path = Path(path)
    with atomic_path(path) as temp:
        fig.savefig(temp, dpi=dpi, format=path.suffix[1:] or None)


def _broken_time(ax_left, ax_right, t, y, left, right, **kw):
    for ax, (a, b) in ((ax_left, left), (ax_right, right)):
        m = (t >= a) & (t <= b)
        ax.plot(t[m], y[m], **kw)
        ax.set_xlim(a, b)


def plot_hill(result: SimulationResult, path, *, skip=(10.0, 90.0)) -> None:
    """Write :func:`hill_figure` to ``path`` (atomically, :func:`save_figure`)."""
    save_figure(hill_figure(result, skip=skip), path)


def hill_figure(result: SimulationResult, *, skip=(10.0, 90.0)):
    """The paper's Fig. 5: position, torques, v and r*Omega, Fx, as a Figure.

    Each panel shows 0 - 10 s and 90 - 100 s (the hold in between skipped,
    as in the paper), with a zoom of the hold beside the position.
    """
    t, out = result.t, result.outputs
    left, right = (0.0, skip[0]), (skip[1], float(t[-1]))
    fig = new_figure(figsize=(10, 13))
    grid = fig.add_gridspec(5, 2)
    axes = [[fig.add_subplot(grid[row, col]) for col in range(2)] for row in range(4)]
    panels = [
        ("Vehicle position [m]", [("x [m]", 1.0, "x")]),
        ("Torques [kN m]", [("TD [N m]", 1e-3, "TD"), ("TB [N m]", 1e-3, "TB")]),
        ("Velocities [m/s]", [("v [m/s]", 1.0, "v"), ("r*Omega [m/s]", 1.0, "r Omega")]),
        ("Longitudinal force [kN]", [("Fx [N]", 1e-3, "Fx")]),
    ]
    for row, (title, series) in enumerate(panels):
        ax_l, ax_r = axes[row]
        for key, scale, label in series:
            _broken_time(ax_l, ax_r, t, out[key] * scale, left, right, label=label)
        ax_l.set_ylabel(title)
        ax_r.yaxis.tick_right()
        ax_l.legend(loc="best", fontsize=8)
        for ax in (ax_l, ax_r):
            ax.grid(True, alpha=0.3)
    axes[-1][0].set_xlabel("t [s]  (0 - 10 s)")
    axes[-1][1].set_xlabel(f"t [s]  ({skip[1]:g} - {t[-1]:g} s)")
    _plot_hold(fig.add_subplot(grid[4, :]), result, skip)
    fig.suptitle("Driving and braking on a hill (Rill & Hirschberg 2009, Fig. 5)")
    fig.tight_layout()
    return fig


def _plot_hold(ax, result: SimulationResult, skip) -> None:
    """The hold zoomed: position and Fx while the brake holds the car."""
    t, out = result.t, result.outputs
    hold = (t >= skip[0]) & (t <= skip[1])
    ax.plot(t[hold], out["x [m]"][hold], label="x [m]")
    ax.set_ylabel("x [m] (hold, zoomed)")
    ax.set_xlabel("t [s]")
    ax.grid(True, alpha=0.3)
    twin = ax.twinx()
    twin.plot(t[hold], out["Fx [N]"][hold], color="C3", label="Fx [N]")
    twin.set_ylabel("Fx [N]")
    lines = ax.get_lines() + twin.get_lines()
    ax.legend(lines, [line.get_label() for line in lines], loc="upper right", fontsize=8)


def plot_curves(curves: dict, path) -> None:
    """Write :func:`curves_figure` to ``path`` (atomically, :func:`save_figure`)."""
    save_figure(curves_figure(curves), path)


def curves_figure(curves: dict):
    """Fx(sx), Fy(sy) at several loads and the combined-slip force map, as a Figure.

    The legends sit outside the axes (the loads' one below the two pure-slip
    panels, the map's levels right of the map), so that none covers a curve.
    """
    fig = new_figure(figsize=(15, 5.2), layout="constrained")
    ax_x, ax_y, ax_c = fig.subplots(1, 3, width_ratios=(1.0, 1.0, 1.25))
    s = curves["slip"]
    for Fz, (Fx, Fy) in curves["pure"].items():
        ax_x.plot(s, Fx, label=f"Fz = {Fz:.0f} N")
        ax_y.plot(s, Fy, label=f"Fz = {Fz:.0f} N")
    for ax, axis in ((ax_x, "x"), (ax_y, "y")):
        ax.set_title(f"F{axis}(s{axis}), pure slip")
        ax.set_xlabel(f"s{axis} [-]")
        ax.set_ylabel(f"F{axis} [N]")
        ax.grid(True, alpha=0.3)
    handles, labels = ax_x.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower left", ncols=min(len(labels), 6), fontsize=8)
    for level, (Fx, Fy) in curves["map"].items():
        ax_c.plot(Fx, Fy, label=f"{level:g}")
    ax_c.set_aspect("equal")
    ax_c.set_title(f"Combined forces at Fz = {curves['map_load']:.0f} N (friction ellipse)")
    ax_c.set_xlabel("Fx [N]")
    ax_c.set_ylabel("Fy [N]")
    ax_c.grid(True, alpha=0.3)
    ax_c.legend(title="|(sxN, syN)| [-]", fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    return fig


def unit_circle(n: int = 181) -> tuple[np.ndarray, np.ndarray]:
    """cos and sin of n angles around the circle."""
    phi = np.linspace(0.0, 2.0 * np.pi, n)
    return np.cos(phi), np.sin(phi)
