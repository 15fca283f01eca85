"""Figures; matplotlib is imported here only, so the model needs no display.

Every figure is a ``matplotlib.figure.Figure`` made without pyplot, so
neither the global backend nor pyplot's figure list is touched, and every
file is written atomically (:func:`save_figure`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..files import atomic_path
from .hill import creep_window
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


#: Panels of :func:`hill_figure`: y label and (output, scale, legend label) series.
HILL_PANELS = (
    ("position x [m]", (("x [m]", 1.0, "x"),)),
    ("torque [kN m]", (("TD [N m]", 1e-3, "drive TD"), ("TB [N m]", 1e-3, "brake TB"))),
    ("velocity [m/s]", (("v [m/s]", 1.0, "car v"), ("r*Omega [m/s]", 1.0, "wheel r Omega"))),
    ("longitudinal force Fx [kN]", (("Fx [N]", 1e-3, "Fx"),)),
)


def hill_figure(result: SimulationResult, *, skip=(10.0, 90.0)):
    """The paper's Fig. 5 (position, torques, v and r*Omega, Fx) and the creep, as a Figure.

    Each of the four rows shows 0 - 10 s (left) and 90 - 100 s (right), the
    hold in between skipped, as in the paper.  The bottom row shows the hold
    that is skipped above: the distance the held car creeps downhill [mm]
    and its creep velocity [mm/s], with the mean creep velocity over the
    creep window (:func:`~tmeasy_sym.sim.hill.creep_window`) where the car
    stands still.
    """
    t, out = result.t, result.outputs
    left, right = (0.0, skip[0]), (skip[1], float(t[-1]))
    fig = new_figure(figsize=(10, 14), layout="constrained")
    grid = fig.add_gridspec(5, 2, height_ratios=(1, 1, 1, 1, 1.15))
    for row, (ylabel, series) in enumerate(HILL_PANELS):
        ax_l, ax_r = fig.add_subplot(grid[row, 0]), fig.add_subplot(grid[row, 1])
        for key, scale, label in series:
            _broken_time(ax_l, ax_r, t, out[key] * scale, left, right, label=label)
        ax_r.yaxis.tick_right()
        ax_r.yaxis.set_label_position("right")
        for ax, (a, b) in ((ax_l, left), (ax_r, right)):
            ax.set_ylabel(ylabel)
            ax.set_xlabel(f"t [s]  ({a:g} - {b:g} s)")
            ax.grid(True, alpha=0.3)
            if len(series) > 1:
                ax.legend(loc="best", fontsize=8)
    _plot_creep(fig.add_subplot(grid[4, 0]), fig.add_subplot(grid[4, 1]), result, skip)
    fig.suptitle("Driving and braking on a hill (Rill & Hirschberg 2009, Fig. 5)")
    return fig


def _plot_creep(ax_x, ax_v, result: SimulationResult, skip) -> None:
    """The skipped hold: distance crept downhill [mm] and creep velocity [mm/s].

    Downhill is -x on an uphill slope (alpha > 0).  Where the car stands
    still the mean creep velocity over the creep window is drawn as a line.
    """

    t, out = result.t, result.outputs
    downhill = -1.0 if getattr(result.scenario, "alpha_deg", 1.0) >= 0 else 1.0
    hold = (t >= skip[0]) & (t <= skip[1])
    x0 = float(np.interp(skip[0], t, out["x [m]"]))
    crept = downhill * (out["x [m]"][hold] - x0) * 1e3
    ax_x.plot(t[hold], crept, label="simulated")
    ax_v.plot(t[hold], downhill * out["v [m/s]"][hold] * 1e3, label="simulated")
    window = creep_window(result)
    if not isinstance(window, str):
        a, b = window
        x_a, x_b = (float(np.interp(time, t, out["x [m]"])) for time in (a, b))
        mean = downhill * (x_b - x_a) / (b - a) * 1e3
        text = f"mean {mean:.3g} mm/s ({a:g} - {b:g} s)"
        span = np.array([a, b])
        ax_x.plot(span, downhill * (x_a - x0) * 1e3 + mean * (span - a), "k--", lw=1, label=text)
        ax_v.axhline(mean, color="k", ls="--", lw=1, label=text)
    ax_x.set_ylabel("crept downhill [mm]")
    ax_x.set_title("hold: distance crept", fontsize=10)
    ax_v.set_ylabel("creep velocity downhill [mm/s]")
    ax_v.set_title("hold: creep velocity", fontsize=10)
    ax_v.yaxis.tick_right()
    ax_v.yaxis.set_label_position("right")
    for ax in (ax_x, ax_v):
        ax.set_xlabel(f"t [s]  ({skip[0]:g} - {skip[1]:g} s, the hold)")
        ax.ticklabel_format(axis="y", useOffset=False)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)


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
