"""Plot a closed-loop stop against the open-loop optimum (a matplotlib Figure, no pyplot)."""

from __future__ import annotations


def plot_abs(run, optimum, path) -> None:
    """Write v, slip, the friction estimate and TB of ``run`` to the image ``path``.

    Parameters
    ----------
    run : AbsRun
        The closed loop (solid).
    optimum : BrakingResult or None
        The open-loop optimum with perfect knowledge (dashed), if solved.
    path : str or Path
        Image file; the format follows the suffix.  Written atomically
        (:func:`tmeasy_sym.files.atomic_path`).
    """
    from matplotlib.figure import Figure

    from tmeasy_sym.files import atomic_path

    fig = Figure(figsize=(10, 7))
    axes = fig.subplots(2, 2, sharex=True)
    o = run.outputs
    label = f"{run.controller} ({run.stopping_distance_m:.3f} m)"
    ax = axes[0, 0]
    ax.plot(run.t, o["v [m/s]"], "-", color="C0", label=label)
    ax.plot(run.t, o["r*Omega [m/s]"], ":", color="C0")
    ax = axes[0, 1]
    ax.plot(run.t, o["sxN [-]"], "-", color="C0", label=label)
    axes[1, 0].plot(run.t, o["mu [-]"], "-", color="k", label="road")
    axes[1, 0].plot(run.t, o["mu estimate [-]"], "-", color="C0", label="estimate")
    axes[1, 1].plot(run.t, o["TB [N m]"], "-", color="C0", label=label)
    if optimum is not None and optimum.t.size:
        name = f"open-loop optimum ({optimum.stopping_distance_m:.3f} m)"
        oo = optimum.outputs
        axes[0, 0].plot(optimum.t, oo["v [m/s]"], "--", color="C1", label=name)
        axes[0, 0].plot(optimum.t, oo["r*Omega [m/s]"], ":", color="C1")
        axes[0, 1].plot(optimum.t, oo["sxN [-]"], "--", color="C1", label=name)
        axes[1, 1].plot(optimum.t, oo["TB [N m]"], "--", color="C1", label=name)
    for ax, text in zip(
        axes.ravel(), ("v [m/s] (dotted r*Omega)", "sxN [-]", "mu [-]", "TB [N m]"), strict=True
    ):
        ax.set_ylabel(text)
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend()
    axes[1, 0].legend()
    axes[0, 1].set_ylim(-0.5, 0.05)
    axes[1, 0].set_xlabel("t [s]")
    axes[1, 1].set_xlabel("t [s]")
    fig.suptitle(
        f"Closed-loop braking ({run.controller}, sample {1e3 * run.options.sample_s:g} ms,"
        f" horizon {run.options.horizon_s:g} s): {run.stopping_distance_m:.3f} m,"
        f" held: {run.held}"
    )
    fig.tight_layout()
    with atomic_path(path) as temp:
        fig.savefig(temp, dpi=110)
