"""Plot the optimal braking against the baselines (a matplotlib Figure, no pyplot)."""

from __future__ import annotations

from collections.abc import Sequence

from .baselines import BaselineRun
from .result import PANELS, BrakingResult


def plot_braking(result: BrakingResult, baselines: Sequence[BaselineRun], path) -> None:
    """Write a figure of the optimal trajectories and the baselines to ``path``.

    The figure is a :class:`matplotlib.figure.Figure` (matplotlib's global
    backend is left alone) saved atomically (:func:`tmeasy_sym.files.atomic_path`).

    Parameters
    ----------
    result : BrakingResult
        The optimal solution (solid lines).
    baselines : sequence of BaselineRun
        Simulated runs (dashed), e.g. locked wheel and slip controller.
    path : str or Path
        Image file; the format follows the suffix (e.g. ``.png``).
    """
    from matplotlib.figure import Figure

    from tmeasy_sym.files import atomic_path

    fig = Figure(figsize=(10, 7))
    axes = fig.subplots(2, 2, sharex=True)
    runs = [("optimal", result.t, result.outputs, "-")]
    runs += [(b.name, b.t, b.outputs, "--") for b in baselines]
    for ax, (key, label) in zip(axes.ravel(), PANELS, strict=True):
        for i, (name, t, out, style) in enumerate(runs):
            ax.plot(t, out[key], style, color=f"C{i}", label=name)
            if key == "v [m/s]":
                ax.plot(t, out["r*Omega [m/s]"], ":", color=f"C{i}")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[1, 0].set_xlabel("t [s]")
    axes[1, 1].set_xlabel("t [s]")
    axes[0, 0].legend(title="dotted: r*Omega")
    axes[0, 1].set_ylim(-0.6, 0.05)
    p = result.problem
    axes[1, 1].set_ylim(-1.1 * p.TBmax, 0.05 * p.TBmax)
    road = ""
    if getattr(p, "friction", None) is not None:
        f = p.friction
        road = f", mu factor {' -> '.join(f'{v:g}' for v in f.factors)} at x = {f.x[0]:g} m"
    fig.suptitle(
        f"Minimum-distance braking, v0 = {p.v0:g} m/s, slope = {p.slope_deg:g} deg{road}: "
        f"{result.stopping_distance_m:.3f} m (N = {result.nodes})"
    )
    fig.tight_layout()
    with atomic_path(path) as temp:
        fig.savefig(temp, dpi=120)
