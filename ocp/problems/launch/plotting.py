"""Plot a standing start: distance against the point-mass bound, speeds, slip, force, torque."""

from __future__ import annotations

import numpy as np


def launch_figure(result):
    """A :class:`matplotlib.figure.Figure` of ``result`` (a :class:`LaunchResult`); no pyplot.

    Panels: x [m] with the IDAS replay and the point-mass bound a*t^2/2;
    v and r*Omega [m/s]; the slip sxN [-] with sxM/hx; Fx [N] with FxM and
    TD [N m] (drive torque, driving positive) with +-TDmax.
    """
    from matplotlib.figure import Figure

    tr, t, b = result.trajectory, result.t, result.bound
    fig = Figure(figsize=(10, 7), layout="constrained")
    ax = fig.subplots(2, 2, sharex=True)
    tb = np.linspace(0.0, t[-1], 200)
    ax[0, 0].plot(t, tr["x"], "-", label="optimal (NLP)")
    ax[0, 0].plot(result.replay_t, result.replay_x, "--", label="IDAS replay")
    ax[0, 0].plot(tb, 0.5 * b.acceleration * tb**2, ":", color="k",
                  label=f"point-mass bound ({b.limit})")  # fmt: skip
    ax[0, 0].set_ylabel("distance x [m]")
    r = result.radius_m
    ax[0, 1].plot(t, tr["v"], label="v")
    ax[0, 1].plot(t, r * tr["Omega"], "--", label="r*Omega")
    ax[0, 1].plot(tb, b.acceleration * tb, ":", color="k", label="bound a*t")
    ax[0, 1].set_ylabel("speed [m/s]")
    q = result.quantities
    ax[1, 0].plot(t, tr["sxN"], label="sxN")
    ax[1, 0].axhline(q["sxM"] / q["hx"], color="k", ls=":", label="sxM/hx (peak)")
    ax[1, 0].set_ylim(-0.05, min(2.5, max(1.1 * float(np.max(tr["sxN"])), 0.3)))
    ax[1, 0].set_ylabel("slip sxN [-]")
    ax[1, 1].plot(t, tr["Fx"], label="Fx [N]")
    ax[1, 1].plot(t, tr["TD"], label="TD [N m]")
    ax[1, 1].axhline(q["FxM"], color="k", ls=":", label="FxM [N]")
    ax[1, 1].axhline(result.problem.TDmax, color="gray", ls="--", label="TDmax [N m]")
    ax[1, 1].set_ylabel("force [N], torque [N m]")
    for a in ax.ravel():
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8)
    for a in ax[1]:
        a.set_xlabel("time t [s]")
    p = result.problem
    if p.maximize_distance:
        goal = f"max distance in {p.time:g} s"
    else:
        goal = f"min time to {p.distance:g} m"
    fig.suptitle(f"standing start: {goal}, |TD| <= {p.TDmax:g} N m, slope {p.slope_deg:g} deg")
    return fig


def plot_launch(result, path) -> None:
    """Save :func:`launch_figure` to ``path`` atomically (the format from the suffix)."""
    from tmeasy_sym.files import atomic_path

    fig = launch_figure(result)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
