"""The figure of the parking maneuver (matplotlib without pyplot, saved atomically)."""

from __future__ import annotations

import numpy as np

from .parking import ParkingResult
from .plotting import new_figure, save_figure


def parking_figure(result: ParkingResult):
    """The bore-torque loop over the steering angle and the creep under a held torque.

    Returns
    -------
    matplotlib.figure.Figure
        Left: Mb over psi (the loop); right: the steering angle of the creep run,
        with the steady creep of the closed form drawn through its end.
    """
    fig = new_figure(figsize=(11, 4.5))
    ax_loop, ax_creep = fig.subplots(1, 2)
    out, fig_values = result.outputs, result.figures
    ax_loop.plot(out["psi [deg]"], out["Mb [N m]"], lw=1.2)
    ax_loop.set_xlabel("steering angle psi [deg]")
    ax_loop.set_ylabel("bore torque Mb [N m]")
    ax_loop.set_title(
        f"Steer loop at stand-still: |Mb| <= {fig_values['bore_torque_max_Nm']:.1f} N m,"
        f" area {fig_values['loop_area_Nm_rad']:.1f} N m rad",
        fontsize=9,
    )
    ax_loop.grid(True, alpha=0.3)
    t, psi = result.hold_t, result.hold_outputs["psi [deg]"]
    ax_creep.plot(t, psi, label="psi (IDAS)")
    rate = fig_values["steer_creep_closed_form_deg_s"]
    ax_creep.plot(t, psi[-1] + rate * (t - t[-1]), "--", lw=1, label="closed-form creep rate")
    ax_creep.set_xlabel("t [s]")
    ax_creep.set_ylabel("steering angle psi [deg]")
    ax_creep.set_title(
        f"Held by Ts = {fig_values['hold_torque_Nm']:.1f} N m: creep"
        f" {fig_values['steer_creep_deg_s']:.4g} deg/s (vN = {fig_values['vN_m_s']:g} m/s)",
        fontsize=9,
    )
    ax_creep.set_ylim(min(0.0, float(np.min(psi))), 1.1 * float(np.max(psi)) + 1e-9)
    ax_creep.legend(fontsize=8)
    ax_creep.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig


def plot_parking(result: ParkingResult, path) -> None:
    """Write :func:`parking_figure` to ``path`` atomically (:func:`.plotting.save_figure`)."""
    save_figure(parking_figure(result), path)
