"""Figures of the contact sweep and the vertical quarter car (matplotlib inside)."""

from __future__ import annotations

import numpy as np

from ..sim.plotting import new_figure, save_figure
from ..sim.results import SimulationResult


def plot_contact_sweep(sweep: dict, path, *, title: str = "") -> None:
    """Road and contact point heights, track normal angle and deflection over x.

    Three panels over the wheel centre's x: (1) the raw road below the
    centre, the track plane height (mean of Q1..Q4) and the height of the
    static contact point Q (which lies ahead of the centre where the plane
    tilts); (2) the track normal's angle against the
    raw road's slope angle; (3) the equivalent deflection dz against the raw
    deflection r0 - (height of the centre above the road below it).
    """
    x = sweep["x [m]"]
    fig = new_figure(figsize=(9, 9))
    ax_h, ax_a, ax_d = fig.subplots(3, 1, sharex=True)
    ax_h.plot(x, sweep["road z [m]"] * 1e3, "k-", lw=1.0, label="raw road below the centre")
    ax_h.plot(x, sweep["track plane z [m]"] * 1e3, "C0-", label="track plane (mean of Q1..Q4)")
    ax_h.plot(x, sweep["Q z [m]"] * 1e3, "C3--", label="static contact point Q")
    ax_h.set_ylabel("height [mm]")
    ax_a.plot(x, sweep["road angle [deg]"], "k-", lw=1.0, label="raw road slope")
    ax_a.plot(x, sweep["track normal angle [deg]"], "C0-", label="track normal (4 points)")
    limit = 1.5 * max(1.0, float(np.max(np.abs(sweep["track normal angle [deg]"]))))
    ax_a.set_ylim(-limit, limit)
    ax_a.set_ylabel("angle [deg]")
    ax_d.plot(x, sweep["raw dz [m]"] * 1e3, "k-", lw=1.0, label="raw: r0 - centre above road")
    ax_d.plot(x, sweep["dz [m]"] * 1e3, "C0-", label="equivalent deflection dz")
    ax_d.set_ylabel("deflection [mm]")
    ax_d.set_xlabel("wheel centre x [m]")
    spacing = f"dx = {sweep['dx [m]'] * 1e3:.1f} mm, dy = {sweep['dy [m]'] * 1e3:.1f} mm"
    fig.suptitle(f"Contact geometry {title} ({spacing})")
    for ax in (ax_h, ax_a, ax_d):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    save_figure(fig, path)


def plot_vertical(result: SimulationResult, path, *, window: tuple | None = None) -> None:
    """Travel and speeds, forces, heave and deflection of the vertical car.

    ``window`` = (t0, t1) [s] limits the time axis (default: all).
    """
    t, out = result.t, result.outputs
    m = np.ones_like(t, dtype=bool) if window is None else (t >= window[0]) & (t <= window[1])
    fig = new_figure(figsize=(9, 11))
    axes = fig.subplots(4, 1, sharex=True)
    panels = [
        ("velocity [m/s]", [("v [m/s]", 1.0, "v"), ("r*Omega [m/s]", 1.0, "rD*Omega")]),
        ("force [kN]", [("Fz [N]", 1e-3, "Fz"), ("Fx [N]", 1e-3, "Fx"), ("Fs [N]", 1e-3, "Fs")]),
        ("heave [mm]", [("zC [m]", 1e3, "chassis zC"), ("zW [m]", 1e3, "wheel zW")]),
        ("deflection [mm]", [("dz [m]", 1e3, "tire dz"), ("wheel travel [m]", 1e3, "zW - zC")]),
    ]
    for ax, (label, series) in zip(axes, panels, strict=True):
        for key, scale, name in series:
            ax.plot(t[m], out[key][m] * scale, label=name)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    axes[-1].set_xlabel("t [s]")
    name = getattr(result.scenario, "name", "")
    fig.suptitle(f"Vertical quarter car: {name}")
    fig.tight_layout()
    save_figure(fig, path)
