"""The figures show the physics: labelled axes, no empty panel, legends off the data,
the scales that show a law, titles that say what was simulated."""

from __future__ import annotations

import pytest

import tmeasy_sym as tm
from tmeasy_sym.cli.forces import characteristic_curves
from tmeasy_sym.sim.plotting import curves_figure


def _drawn(fig):
    """``fig`` laid out and drawn on an Agg canvas (as savefig would), for its extents."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig).draw()
    return fig


def assert_every_axis_labelled(fig) -> None:
    for ax in fig.axes:
        assert ax.get_lines() or ax.collections, f"empty panel {ax.get_title()!r}"
        for label in (ax.get_xlabel(), ax.get_ylabel()):
            assert "[" in label and "]" in label, f"{ax.get_title()!r}: {label!r} has no unit"


def _overlap(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


@pytest.fixture(scope="module")
def short_run():
    scenario = tm.hill_scenario(drive_start=0.5, brake_start=1.0, release=1.5, end=2.0)
    return tm.simulate(scenario, tire=tm.paper_tire(), car=tm.paper_quarter_car())


def test_result_plot_says_what_was_simulated(short_run):
    fig = short_run.plot()
    title = fig.get_suptitle()
    assert "hill" in title and "'paper'" in title and "15 deg" in title
    assert "SimulationResult" not in title and "integration finished" not in title
    for ax in fig.axes:  # panels of several outputs are labelled with their shared unit
        assert ax.get_ylabel().endswith("]"), ax.get_ylabel()
    assert "Fx, Fz [N]" in [ax.get_ylabel() for ax in fig.axes]


def test_curves_legends_cover_no_axes():
    tire = tm.load_tire("hmmwv")
    fig = _drawn(curves_figure(characteristic_curves(tire, n=101)))
    renderer = fig.canvas.get_renderer()
    legends = [*fig.legends, *(ax.get_legend() for ax in fig.axes if ax.get_legend())]
    assert len(legends) == 2
    for legend in legends:
        box = legend.get_window_extent(renderer)
        for ax in fig.axes:
            assert not _overlap(box, ax.get_window_extent(renderer)), ax.get_title()
    assert_every_axis_labelled(fig)
