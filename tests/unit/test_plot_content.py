"""The figures show the physics: labelled axes, no empty panel, legends off the data,
the scales that show a law, titles that say what was simulated."""

from __future__ import annotations

import numpy as np
import pytest

import tmeasy_sym as tm
from studies.plots import law_axes, sweep_figure
from studies.sweep import SweepResult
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


def _sweep(values, **columns):
    units = {"d_stop_time_s_dvN": "s/(m/s)"}
    return SweepResult(parameter="vN", values=np.asarray(values), columns=columns, units=units)


def test_sweep_axes_show_the_laws():
    vN = np.array([0.005, 0.01, 0.02, 0.05, 0.1])  # a factor 20: the range that misled
    creep = 700.0 / 60.0 * vN  # proportional to vN [mm/s]
    tau = 0.01 + 0.5 / vN  # Tx, a power law with exponent ~ -1 over this range [s]
    sweep = _sweep(
        vN,
        creep_velocity_mm_s=creep * 1.001,
        predicted_creep_velocity_mm_s=creep,
        decay_rate_1_s=np.full(vN.size, 1.6),
        standstill_time_constant_s=tau,
        stop_position_m=32.6 - 0.01 * vN,
    )
    fig = sweep_figure(sweep)
    axes = {ax.get_title(): ax for ax in fig.axes}
    # No panel without data: the braking OCP (not computed) and the frequency are left out.
    assert set(axes) == {
        "Creep on the hill",
        "Hold decay and stand-still time constant",
        "Stop on the hill",
    }
    creep_ax = axes["Creep on the hill"]
    assert (creep_ax.get_xscale(), creep_ax.get_yscale()) == ("linear", "linear")
    assert creep_ax.get_xlim()[0] == 0.0 and creep_ax.get_ylim()[0] == 0.0
    labels = [line.get_label() for line in creep_ax.get_lines()]
    assert "creep balance: proportional to vN" in labels
    decay_ax = axes["Hold decay and stand-still time constant"]
    assert (decay_ax.get_xscale(), decay_ax.get_yscale()) == ("log", "log")
    assert any("vN^-1.00" in line.get_label() for line in decay_ax.get_lines())
    for ax in fig.axes:  # never one log axis over one linear axis where a law is drawn
        if ax is not axes["Stop on the hill"]:
            assert ax.get_xscale() == ax.get_yscale()
    assert_every_axis_labelled(fig)


def test_law_axes_tells_power_laws_from_others():
    x = np.geomspace(0.01, 1.0, 6)
    assert law_axes(x, 3.0 * x) == ("linear", pytest.approx(1.0))
    assert law_axes(x, 2.0 * x**-0.5) == ("log", pytest.approx(-0.5))
    assert law_axes(x, np.full(x.size, 35.0)) == ("linear", pytest.approx(0.0))  # cx on creep
    assert law_axes(x, 1.0 + x) == ("linear", None)  # not straight in log-log
    assert law_axes(x, x - 0.5) == ("linear", None)  # values <= 0


@pytest.fixture(scope="module")
def hill_run():
    """The paper's Fig. 5 program, 100 s."""
    car = tm.paper_quarter_car()
    result = tm.simulate(tm.hill_scenario(), tire=tm.paper_tire(), car=car)
    return result, tm.hill_summary(result, car)


def test_hill_figure_labels_every_axis_and_draws_the_creep(hill_run):
    result, summary = hill_run
    fig = tm.hill_figure(result)
    assert_every_axis_labelled(fig)
    for ax in fig.axes:
        if len(ax.get_lines()) > 1:
            assert ax.get_legend() is not None, ax.get_ylabel()
    right = [ax for ax in fig.axes if ax.get_xlim() == (90.0, 100.0)]
    assert len(right) == 4 and all(ax.get_ylabel() for ax in right)
    (creep,) = [ax for ax in fig.axes if "creep velocity" in ax.get_ylabel()]
    assert "[mm/s]" in creep.get_ylabel()
    simulated = np.asarray(creep.get_lines()[0].get_ydata())
    # The data are the creep velocity in mm/s: the summary's mean, 0.58 mm/s.
    assert np.median(simulated) == pytest.approx(summary["creep_velocity_mm_s"], rel=1e-3)
    (crept,) = [ax for ax in fig.axes if "crept" in ax.get_ylabel()]
    assert "[mm]" in crept.get_ylabel()
    distance = np.asarray(crept.get_lines()[0].get_ydata())
    assert distance[-1] == pytest.approx(80.0 * summary["creep_velocity_mm_s"], rel=1e-2)


def test_side_slope_figure_shows_the_creep_on_an_equal_aspect_path():
    from tmeasy_sym.sim.vehicle_plotting import vehicle_figure

    result, summary = tm.run_vehicle_maneuver(
        "side-slope", tire=tm.load_tire("hmmwv"), vehicle=tm.load_vehicle("hmmwv"), duration=20.0
    )
    fig = _drawn(vehicle_figure(result))
    assert_every_axis_labelled(fig)
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert not any("sxN" in label or "delta" in label for label in labels)  # held, not steered
    (path,) = [ax for ax in fig.axes if ax.get_xlabel().startswith("X")]
    assert path.get_aspect() == 1.0 and path.get_xlabel() == "X [mm]"
    for axis in (path.xaxis, path.yaxis):
        assert axis.get_major_formatter().get_offset() == ""  # no 1e-5 above the axis
    (crept,) = [ax for ax in fig.axes if "crept" in ax.get_ylabel()]
    assert crept.get_ylabel().endswith("[mm]")
    t, distance = (np.asarray(v) for v in crept.get_lines()[0].get_data())
    a, b = summary["creep_window_s"]
    rate = (np.interp(b, t, distance) - np.interp(a, t, distance)) / (b - a)
    assert rate == pytest.approx(summary["lateral_creep_velocity_mm_s"], rel=1e-6)  # mm/s
    (velocity,) = [ax for ax in fig.axes if "creep velocity" in ax.get_ylabel()]
    assert velocity.get_ylabel().endswith("[mm/s]")
    assert np.median(velocity.get_lines()[0].get_ydata()) == pytest.approx(rate, rel=1e-3)
    (torque,) = [ax for ax in fig.axes if "TB" in ax.get_ylabel()]
    assert torque.get_ylabel().endswith("[N m]")  # a few N m, not 0.005 kN m
    # The generic result.plot(): titled by the maneuver, the constant steering left out,
    # the legends beside the axes.
    generic = _drawn(result.plot())
    assert generic.get_suptitle() == "Two-track vehicle, side-slope maneuver"
    assert [ax.get_ylabel() for ax in generic.axes][-1] == "TB (fl, fr, rl, rr) [N m]"
    renderer = generic.canvas.get_renderer()
    for ax in generic.axes:
        if ax.get_legend():
            box = ax.get_legend().get_window_extent(renderer)
            assert not _overlap(box, ax.get_window_extent(renderer)), ax.get_ylabel()


def test_braking_figure_keeps_the_panels_with_content():
    from tmeasy_sym.sim.vehicle_plotting import vehicle_figure

    result, _ = tm.run_vehicle_maneuver(
        "mu-split-abs", tire=tm.load_tire("hmmwv"), vehicle=tm.load_vehicle("hmmwv"), v0=8.0
    )
    fig = vehicle_figure(result)
    assert_every_axis_labelled(fig)
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert labels == [
        "Y [m]",
        "speed [m/s]",
        "steering delta [deg]",
        "longitudinal slip sxN [-]",
        "brake torque TB [kN m]",
    ]
    assert fig.axes[0].get_aspect() == 1.0


def test_ride_figure_shows_the_road_under_the_wheel_and_the_speed():
    from tmeasy_sym.cli.road import vertical_set
    from tmeasy_sym.road.plotting import vertical_figure
    from tmeasy_sym.sim.vertical_scenarios import maneuver
    from tmeasy_sym.sim.vertical_simulation import simulate_vertical

    jump = maneuver("jump", duration=0.4)
    result = simulate_vertical(
        jump.scenario, jump.road, tire=vertical_set.tire(), car=vertical_set.car(),
        rolling_start=True,
    )  # fmt: skip
    assert result.road is jump.road
    fig = vertical_figure(result)
    assert_every_axis_labelled(fig)
    road_ax = fig.axes[0]
    assert road_ax.get_ylabel() == "height above the base plane [mm]"
    road = road_ax.get_lines()[0]  # the road's outline under the wheel centre
    t, z = (np.asarray(v) for v in road.get_data())
    assert np.max(z) == pytest.approx(50.0, rel=0.02)  # the 5 cm bump, in mm
    assert np.interp(3.0 / 15.0, t, z) == pytest.approx(50.0, rel=0.05)  # under it at x = 3 m
    assert any("in the air" in c.get_label() for c in road_ax.collections)
    (speed,) = [ax for ax in fig.axes if ax.get_ylabel() == "speed [m/s]"]
    car_v = np.asarray(speed.get_lines()[0].get_ydata())
    assert np.median(car_v) == pytest.approx(15.0, rel=0.01)
    assert "jump" in fig.get_suptitle()
    renderer = _drawn(fig).canvas.get_renderer()
    for ax in fig.axes:  # the legends sit beside the panels, off the road and the lines
        if ax.get_legend():
            box = ax.get_legend().get_window_extent(renderer)
            assert not _overlap(box, ax.get_window_extent(renderer)), ax.get_ylabel()


def test_sweep_draws_a_constant_law_from_zero():
    cx = np.array([1e5, 4e5, 1.6e6, 3.2e6])
    sweep = _sweep(
        cx, creep_velocity_mm_s=np.full(4, 0.58), predicted_creep_velocity_mm_s=np.full(4, 0.58)
    )
    (ax,) = sweep_figure(sweep).axes
    assert ax.get_yscale() == "linear" and ax.get_ylim()[0] == 0.0
    assert ax.get_ylim()[1] > 0.58 * 1.05  # the line is not on the frame
    assert any("independent of vN" in line.get_label() for line in ax.get_lines())
