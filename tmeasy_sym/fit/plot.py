"""The figure of a fit: the source's curves and the fitted TMeasy curves per load."""

from __future__ import annotations

import numpy as np

_PANELS = (
    ("pure_x", "Fx", "sx", "Fx [N]"),
    ("pure_y", "Fy", "sy", "Fy [N]"),
    ("pure_y", "Mz", "sy", "Mz [N m]"),
)


def fit_figure(result):
    """Pure-slip Fx(sx), Fy(sy), Mz(sy): source (dots) and fit (lines), one colour per load."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = result.data
    panels = [p for p in _PANELS if p[1] in data.quantities()]
    fig, axes = plt.subplots(1, len(panels), figsize=(5.0 * len(panels), 4.2), squeeze=False)
    x_of = {"sx": data.kappa, "sy": data.alpha}  # a .tir file: its own slips
    x_label = {"sx": "kappa [-]", "sy": "alpha [rad]"} if data.kappa is not None else {}
    colours = plt.cm.viridis(np.linspace(0.0, 0.85, len(data.loads)))
    for ax, (kind, q, slip, label) in zip(axes[0], panels, strict=True):
        for colour, Fz in zip(colours, data.loads, strict=True):
            rows = (data.load == Fz) & (data.kind == kind) & np.isfinite(data.values[q])
            s = getattr(data, slip)[rows] if data.kappa is None else x_of[slip][rows]
            order = np.argsort(s)
            ax.plot(
                s[order],
                data.values[q][rows][order],
                "o",
                ms=3,
                color=colour,
                label=f"source, Fz = {Fz:.0f} N",
            )
            ax.plot(s[order], result.model[q][rows][order], "-", color=colour, label="fit")
        ax.set_xlabel(x_label.get(slip, f"{slip} [-]"))
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[0][0].legend(fontsize=7)
    fig.suptitle(
        f"tmeasy fit, {result.tire.convention} convention: {result.tire.source}", fontsize=9
    )
    fig.tight_layout()
    return fig
