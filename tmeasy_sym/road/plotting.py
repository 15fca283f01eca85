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
    """Write :func:`vertical_figure` to ``path`` (atomically)."""
    save_figure(vertical_figure(result, window=window), path)


def vertical_figure(result: SimulationResult, *, window: tuple | None = None, road=None):
    """The road under the wheel, speed, forces, heave and deflection of the vertical car.

    Five panels over t: (1) the road's height under the wheel centre and the
    lowest point of the undeformed tire (zW - r0, with r0 = rS + dz), both
    above the base plane along its normal, the wheel's flights (Fz = 0)
    shaded; (2) the car's speed v and the wheel's rD*Omega; (3) the forces;
    (4) chassis and wheel heave; (5) tire deflection and wheel travel.

    Parameters
    ----------
    result : SimulationResult
        Of :func:`~tmeasy_sym.sim.vertical_simulation.simulate_vertical`.
    window : (t0, t1), optional
        Limits of the time axis [s] (default: all).
    road : Road, optional
        The road (default ``result.road``); without one the first panel
        shows the tire alone.
    """
    t, out = result.t, result.outputs
    m = np.ones_like(t, dtype=bool) if window is None else (t >= window[0]) & (t <= window[1])
    fig = new_figure(figsize=(11, 13), layout="constrained")
    axes = fig.subplots(5, 1, sharex=True, height_ratios=(1.2, 1, 1, 1, 1))
    _road_panel(axes[0], result, m, road if road is not None else result.road)
    panels = [
        ("speed [m/s]", [("v [m/s]", 1.0, "car v"), ("r*Omega [m/s]", 1.0, "wheel rD Omega")]),
        ("force [kN]", [("Fz [N]", 1e-3, "Fz"), ("Fx [N]", 1e-3, "Fx"), ("Fs [N]", 1e-3, "Fs")]),
        ("heave [mm]", [("zC [m]", 1e3, "chassis zC"), ("zW [m]", 1e3, "wheel zW")]),
        ("deflection [mm]", [("dz [m]", 1e3, "tire dz"), ("wheel travel [m]", 1e3, "zW - zC")]),
    ]
    for ax, (label, series) in zip(axes[1:], panels, strict=True):
        for key, scale, name in series:
            ax.plot(t[m], out[key][m] * scale, label=name)
        ax.set_ylabel(label)
    for ax in axes:
        ax.set_xlabel("t [s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))  # off the data
    fig.suptitle(result._title())
    return fig


def _road_panel(ax, result: SimulationResult, m, road) -> None:
    """Road under the wheel centre and the undeformed tire's lowest point [mm], flights shaded."""
    t, out = result.t[m], {k: np.asarray(v)[m] for k, v in result.outputs.items()}
    bottom = (out["zW [m]"] - out["rS [m]"] - out["dz [m]"]) * 1e3  # zW - r0, r0 = rS + dz
    if road is not None:
        alpha = getattr(result.scenario, "alpha", 0.0)
        X = out["x [m]"] * np.cos(alpha) - out["zW [m]"] * np.sin(alpha)  # below the centre
        z = np.asarray(road.height(X, 0.0), dtype=float).ravel()
        z = (z - np.asarray(road.base_height(X, 0.0), dtype=float).ravel()) * np.cos(alpha)
        floor = min(float(np.min(z * 1e3)), float(np.min(bottom))) - 5.0
        ax.fill_between(t, floor, z * 1e3, color="0.8", label="road under the\nwheel centre")
        ax.plot(t, z * 1e3, color="0.35", lw=1.0)
    ax.plot(t, bottom, "C0", label="undeformed tire's\nlowest point (zW - r0)")
    air = out["Fz [N]"] <= 0.0
    if np.any(air):
        span = ax.get_xaxis_transform()  # x in data, y over the full height of the axes
        ax.fill_between(t, 0, 1, where=air, color="C3", alpha=0.15, transform=span,
                        label="wheel in the air\n(Fz = 0)")  # fmt: skip
    ax.set_ylabel("height above the base plane [mm]")
    x = out["x [m]"]
    if x.size > 1 and np.all(np.diff(x) > 0):  # rolling one way: where on the road, on top
        te, xe = _extended(t, x)
        top = ax.secondary_xaxis(
            "top", functions=(lambda s: np.interp(s, te, xe), lambda d: np.interp(d, xe, te))
        )
        top.set_xlabel("travel x [m]")
    else:
        ax.set_title("road and wheel", fontsize=10)


def _extended(t, x, span: float = 1e3):
    """(t, x) extended by ``span`` [s] each side at the end speeds, so that
    interpolation maps the margins of the time axis one-to-one."""
    v0 = (x[1] - x[0]) / (t[1] - t[0])
    v1 = (x[-1] - x[-2]) / (t[-1] - t[-2])
    te = np.concatenate([[t[0] - span], t, [t[-1] + span]])
    return te, np.concatenate([[x[0] - v0 * span], x, [x[-1] + v1 * span]])
