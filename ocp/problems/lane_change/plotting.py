"""Plot a double lane change (a matplotlib Figure, no pyplot).

Panels: the course at equal scale (lanes, cones, the centre of gravity's
path and the body's outline every OUTLINE_EVERY seconds); the same with the
Y axis stretched (the lanes are 61 m long and a few metres wide), the IDAS
replay's path dashed; speed and lateral acceleration along X; steering
angle and brake torques along X.
"""

from __future__ import annotations

import numpy as np

from tmeasy_sym.model.vehicle_loads import WHEELS

#: Time [s] between two outlines of the body.
OUTLINE_EVERY = 0.4


def _course(ax, result) -> None:
    from matplotlib.patches import Rectangle

    for lane in result.course.lanes:
        ax.add_patch(Rectangle((lane.x_start, lane.y_right), lane.length, lane.width,
                               facecolor="0.9", edgecolor="0.6", lw=0.6, zorder=0))  # fmt: skip
        cones = lane.cones()
        ax.plot(cones[:, 0], cones[:, 1], "^", color="darkorange", ms=4, zorder=3,
                label="cones" if lane is result.course.lanes[0] else None)  # fmt: skip
        ax.text(0.5 * (lane.x_start + lane.x_end), lane.y_left + 0.15, lane.name,
                ha="center", va="bottom", fontsize=8)  # fmt: skip


def _path(ax, result, outlines: bool) -> None:
    out, t = result.outputs, result.t
    ax.plot(out["X [m]"], out["Y [m]"], "-", color="C0", lw=1.2, label="centre of gravity")
    if "states" in result.replay:
        X = result.replay["states"]
        ax.plot(X[0], X[1], "--", color="C3", lw=0.9, label="IDAS replay")
    if outlines:
        for time in np.arange(0.0, t[-1], OUTLINE_EVERY):
            pose = [np.interp(time, t, out[n]) for n in ("X [m]", "Y [m]", "psi [rad]")]
            corners = result.body.outline(*pose)
            ring = np.vstack([corners, corners[:1]])
            ax.plot(ring[:, 0], ring[:, 1], "-", color="C2", lw=0.7)
        ax.plot([], [], "-", color="C2", lw=0.7, label=f"body every {OUTLINE_EVERY:g} s")


def plot_lane_change(result, path) -> None:
    """Write the figure of ``result`` (:class:`~.solve.LaneChangeResult`) to ``path``.

    Saved atomically (:func:`tmeasy_sym.files.atomic_path`); the format
    follows the suffix of ``path`` (e.g. ``.png``).
    """
    from matplotlib.figure import Figure

    from tmeasy_sym.files import atomic_path

    out = result.outputs
    fig = Figure(figsize=(13, 11), layout="constrained")
    grid = fig.add_gridspec(4, 1, height_ratios=[1.1, 2.0, 1.2, 1.2])
    equal, zoom = fig.add_subplot(grid[0]), fig.add_subplot(grid[1])
    speed, inputs = fig.add_subplot(grid[2]), fig.add_subplot(grid[3])
    x_lo, x_hi = out["X [m]"][0] - 1.0, out["X [m]"][-1] + 1.0
    top = max(lane.y_left for lane in result.course.lanes)
    for ax, outlines in ((equal, True), (zoom, True)):
        _course(ax, result)
        _path(ax, result, outlines)
        ax.set_xlim(x_lo, x_hi)
        ax.set_ylim(-1.5, top + 1.0)
        ax.set_xlabel("X [m]")
        ax.set_ylabel("Y [m]")
    equal.set_aspect("equal")
    equal.set_title("ISO 3888-2 double lane change, equal scale", fontsize=10)
    zoom.set_title(f"the same, Y stretched; {_headline(result)}", fontsize=10)
    zoom.legend(loc="lower left", fontsize=8, ncol=4)
    X = out["X [m]"]
    speed.plot(X, out["vx [m/s]"], color="C0", label="vx [m/s]")
    speed.set_ylabel("vx [m/s]")
    speed.set_xlabel("X [m]")
    lateral = speed.twinx()
    lateral.plot(X, out["ay [m/s^2]"], color="C1", label="ay [m/s^2]")
    lateral.set_ylabel("ay [m/s^2]")
    speed.legend(loc="upper right", fontsize=8)
    lateral.legend(loc="lower right", fontsize=8)
    inputs.step(X, np.degrees(out["delta [rad]"]), where="post", color="k", label="delta [deg]")
    inputs.set_ylabel("delta [deg]")
    inputs.set_xlabel("X [m]")
    brakes = inputs.twinx()
    for w in WHEELS:
        brakes.step(X, out[f"TB_{w} [N m]"], where="post", lw=0.8, label=f"TB_{w}")
    brakes.set_ylabel("brake torque [N m]")
    brakes.legend(loc="lower right", fontsize=8, ncol=4)
    inputs.legend(loc="upper right", fontsize=8)
    for ax in (speed, inputs):
        ax.set_xlim(x_lo, x_hi)
        ax.grid(alpha=0.3)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)


def _headline(result) -> str:
    if result.objective == "max-entry-speed":
        what = f"largest entry speed {result.entry_speed_m_s:.3f} m/s"
    else:
        what = f"entry {result.entry_speed_m_s:.3f} m/s, time {result.time_s:.3f} s"
    return (
        f"{what}, status {result.status}, replay's largest gate violation"
        f" {result.replay_max_gate_violation_m * 1000:.1f} mm"
    )
