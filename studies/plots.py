"""Figures of the sweeps.

Each figure is a ``matplotlib.figure.Figure`` made without pyplot, so neither
the global backend nor pyplot's figure list is touched, and the file is
written atomically (:func:`tmeasy_sym.files.atomic_path`).
"""

from __future__ import annotations

import numpy as np

from tmeasy_sym.files import atomic_path

from .sweep import SweepResult

#: Panels of :func:`plot_sweep`: title, y label, (column, label, style) series, and the
#: index in the series of the panel's closed-form law (None: a panel without one).
PANELS = (
    (
        "Creep on the hill",
        "creep [mm/s]",
        (
            ("creep_velocity_mm_s", "simulated, mean 10-90 s", "o-"),
            ("predicted_creep_velocity_mm_s", "creep balance", "k--"),
        ),
        1,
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
        None,
    ),
    (
        "Hold decay and stand-still time constant",
        "time [s]",
        (
            ("decay_time_s", "1/decay rate (linearized)", "o-"),
            ("standstill_time_constant_s", "Tx = dx/cx + dF0/(vN cx)", "k--"),
        ),
        1,
    ),
    (
        "Stop on the hill",
        "x(t_s) [m]",
        (("stop_position_m", "stop position", "o-"),),
        None,
    ),
    (
        "Hold force at 90 s",
        "Fx [N]",
        (("hold_force_N_at_90s", "Fx(90 s)", "o-"),),
        None,
    ),
    (
        "Optimal braking from 20 m/s",
        "stopping distance [m]",
        (("stopping_distance_m", "OCP optimum", "o-"),),
        None,
    ),
)


def plot_sweep(result: SweepResult, path, *, threshold_mm_s: float | None = None) -> None:
    """Write :func:`sweep_figure` to ``path`` (PNG), atomically."""
    fig = sweep_figure(result, threshold_mm_s=threshold_mm_s)
    with atomic_path(path) as temp:
        fig.savefig(temp, dpi=100)


def sweep_figure(result: SweepResult, *, threshold_mm_s: float | None = None):
    """The panels of :data:`PANELS` that have data, with the closed-form laws overlaid.

    A panel with a law is drawn on the axes that show it (:func:`law_axes`):
    log-log where the law is a power law over the swept range (its exponent
    in the law's label), linear-linear from the origin where it is
    proportional or no power law.  Panels without a law use a linear y axis
    and a log x axis where the values span more than a factor 20.  Panels
    with no computed data (e.g. the braking OCP under ``--no-braking``) are
    left out.

    Parameters
    ----------
    result : SweepResult
    threshold_mm_s : float, optional
        Draw this creep limit [mm/s] in the creep panel.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    columns = dict(result.columns)
    if "decay_rate_1_s" in columns:
        columns["decay_time_s"] = 1.0 / np.asarray(columns["decay_rate_1_s"])
    x = np.asarray(result.values, dtype=float)
    drawn = [panel for panel in PANELS if any(_has_data(columns, n) for n, _, _ in panel[2])]
    ncols = min(3, max(1, len(drawn)))
    nrows = -(-len(drawn) // ncols) if drawn else 1
    fig = Figure(figsize=(5 * ncols, 4.25 * nrows + 0.5), layout="constrained")
    axes = np.atleast_1d(fig.subplots(nrows, ncols, squeeze=False).ravel())
    xlabel = f"{result.parameter} [{_unit(result)}]"
    for ax, (title, ylabel, series, law) in zip(axes, drawn, strict=False):
        _sweep_panel(ax, x, columns, series, law, result.parameter)
        if title.startswith("Creep") and threshold_mm_s is not None:
            ax.axhline(threshold_mm_s, color="C3", lw=1, label="limit")
        ax.set_title(title, fontsize=10)
        ax.set_ylabel(ylabel)
        ax.set_xlabel(xlabel)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    for ax in axes[len(drawn) :]:
        ax.remove()
    if not drawn:
        fig.text(0.5, 0.5, "nothing computed", ha="center", va="center")
    fig.suptitle(f"Sweep of {result.parameter}: the paper's hill (15 deg) and optimal braking")
    return fig


def _has_data(columns: dict, name: str) -> bool:
    return name in columns and bool(np.any(np.isfinite(np.asarray(columns[name], dtype=float))))


def _sweep_panel(ax, x, columns, series, law, parameter) -> None:
    """Draw the ``series`` of one panel on the axes its law asks for.

    A constant law (independent of the parameter) takes the x axis of a
    panel without a law; its y axis starts at zero, as a proportional law's
    axes both do.
    """
    lines = [(n, label, style) for n, label, style in series if _has_data(columns, n)]
    law_name = series[law][0] if law is not None else None
    if law_name is not None and not _has_data(columns, law_name):
        law_name = None
    scale, exponent = "linear", None
    if law_name is not None:
        scale, exponent = law_axes(x, np.asarray(columns[law_name], dtype=float))
    constant = exponent is not None and abs(exponent) < 0.02
    if (law_name is None or constant) and x.min() > 0 and x.max() / x.min() > 20:
        ax.set_xscale("log")
    for name, label, style in lines:
        if name == law_name:
            label = f"{label}: {_law_text(parameter, exponent)}"
        ax.plot(x, columns[name], style, label=label, markersize=4)
    if scale == "log":
        ax.set_xscale("log")
        ax.set_yscale("log")
    elif law_name is not None:  # a law on linear axes: from zero, where it starts
        if not constant:
            ax.set_xlim(left=min(0.0, float(np.nanmin(x))))
        data = np.concatenate([np.asarray(columns[n], dtype=float) for n, _, _ in lines])
        top = max(ax.get_ylim()[1], 1.08 * float(np.nanmax(data)))
        ax.set_ylim(min(0.0, ax.get_ylim()[0]), top)
    if scale == "linear":
        ax.ticklabel_format(axis="y", useOffset=False, style="plain")


def law_axes(x, y, *, straightness: float = 0.01) -> tuple[str, float | None]:
    """The axes that show the law y(x): ("log", exponent) or ("linear", exponent or None).

    The law is a power law y = a*x**n where its points lie on a straight line
    in log-log (no point further than ``straightness`` decades from the
    least-squares line); n is that line's slope.  A proportional law
    (|n - 1| < 0.02) is drawn linear-linear (a straight line through the
    origin shows it best), as is a constant one (|n| < 0.02), another power
    law log-log; a law that is no power law (or has non-positive values, or
    one point) linear-linear.
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if x.size < 2 or np.any(x <= 0) or np.any(y <= 0) or np.ptp(np.log10(x)) == 0:
        return "linear", None
    lx, ly = np.log10(x), np.log10(y)
    n, c = np.polyfit(lx, ly, 1)
    if np.max(np.abs(ly - (n * lx + c))) > straightness:
        return "linear", None
    return ("linear" if abs(n - 1.0) < 0.02 or abs(n) < 0.02 else "log"), float(n)


def _law_text(parameter: str, exponent: float | None) -> str:
    if exponent is None:
        return "no power law"
    if abs(exponent - 1.0) < 0.02:
        return f"proportional to {parameter}"
    if abs(exponent) < 0.02:
        return f"independent of {parameter}"
    return f"~ {parameter}^{exponent:.2f} (log-log slope)"


def _unit(result: SweepResult) -> str:
    for key, unit in result.units.items():
        if key.startswith("d_stop_time_s_d"):
            return unit.split("/(", 1)[1].rstrip(")")
    return "-"
