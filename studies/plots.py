"""Figures of the sweeps.

Each figure is a ``matplotlib.figure.Figure`` made without pyplot, so neither
the global backend nor pyplot's figure list is touched, and the file is
written atomically (:func:`tmeasy_sym.files.atomic_path`).
"""

from __future__ import annotations

import numpy as np

from tmeasy_sym.files import atomic_path

from .sweep import SweepResult

#: Panels of :func:`plot_sweep`: title, y label, (column, label, style) series, log y.
PANELS = (
    (
        "Creep on the hill",
        "creep [mm/s]",
        (
            ("creep_velocity_mm_s", "simulated, mean 10-90 s", "o-"),
            ("predicted_creep_velocity_mm_s", "creep balance", "k--"),
        ),
        True,
    ),
    (
        "Hold oscillation frequency",
        "f [Hz]",
        (
            ("oscillation_frequency_hz", "simulated (crossings)", "o-"),
            ("linearized_frequency_hz", "linearized", "s-"),
            ("predicted_frequency_hz", "closed form", "k--"),
            ("sticking_frequency_hz", "sqrt(cx/m)/(2 pi)", "k:"),
        ),
        False,
    ),
    (
        "Hold decay and stand-still time constant",
        "time [s]",
        (
            ("decay_time_s", "1/decay rate (linearized)", "o-"),
            ("standstill_time_constant_s", "Tx = dx/cx + dF0/(vN cx)", "k--"),
        ),
        True,
    ),
    (
        "Stop on the hill",
        "x(t_s) [m]",
        (("stop_position_m", "stop position", "o-"),),
        False,
    ),
    (
        "Hold force at 90 s",
        "Fx [N]",
        (("hold_force_N_at_90s", "Fx(90 s)", "o-"),),
        False,
    ),
    (
        "Optimal braking from 20 m/s",
        "stopping distance [m]",
        (("stopping_distance_m", "OCP optimum", "o-"),),
        False,
    ),
)


def plot_sweep(result: SweepResult, path, *, threshold_mm_s: float | None = None) -> None:
    """Six panels of the sweep with the analytical predictions overlaid.

    Parameters
    ----------
    result : SweepResult
    path : str or Path
        PNG file to write.
    threshold_mm_s : float, optional
        Draw this creep limit [mm/s] in the creep panel.
    """
    from matplotlib.figure import Figure

    columns = dict(result.columns)
    if "decay_rate_1_s" in columns:
        columns["decay_time_s"] = 1.0 / np.asarray(columns["decay_rate_1_s"])
    x = result.values
    logx = x.min() > 0 and x.max() / x.min() > 20
    fig = Figure(figsize=(15, 8.5))
    axes = fig.subplots(2, 3)
    for ax, (title, ylabel, series, logy) in zip(axes.ravel(), PANELS, strict=True):
        drawn = False
        for name, label, style in series:
            if name in columns and np.any(np.isfinite(columns[name])):
                ax.plot(x, columns[name], style, label=label, markersize=4)
                drawn = True
        if title.startswith("Creep") and threshold_mm_s is not None:
            ax.axhline(threshold_mm_s, color="C3", lw=1, label="limit")
        if not drawn:
            ax.text(0.5, 0.5, "not computed", ha="center", va="center", transform=ax.transAxes)
        ax.set_xscale("log" if logx else "linear")
        ax.ticklabel_format(axis="y", useOffset=False, style="plain")
        if logy and drawn and _decades(ax) > 1.0:
            ax.set_yscale("log")
        ax.set_title(title, fontsize=10)
        ax.set_ylabel(ylabel)
        ax.set_xlabel(f"{result.parameter} [{_unit(result)}]")
        ax.grid(True, which="both", alpha=0.3)
        if drawn:
            ax.legend(fontsize=7, loc="best")
    fig.suptitle(f"Sweep of {result.parameter}: the paper's hill (15 deg) and optimal braking")
    fig.tight_layout()
    with atomic_path(path) as temp:
        fig.savefig(temp, dpi=100)


def _decades(ax) -> float:
    """Decades spanned by the positive data of the axes' lines."""
    data = np.concatenate([np.asarray(line.get_ydata(), dtype=float) for line in ax.get_lines()])
    data = data[np.isfinite(data) & (data > 0)]
    return float(np.log10(data.max() / data.min())) if data.size else 0.0


def _unit(result: SweepResult) -> str:
    for key, unit in result.units.items():
        if key.startswith("d_stop_time_s_d"):
            return unit.split("/(", 1)[1].rstrip(")")
    return "-"
