"""Results people can use: to_dict (JSON, version), to_pandas, plot (Figure, backend kept)."""

from __future__ import annotations

import json
import sys

import matplotlib
import numpy as np
import pytest
from matplotlib.figure import Figure

import tmeasy_sym as tm
from ocp.problems.braking.baselines import BaselineRun
from ocp.problems.braking.result import BrakingResult
from studies.batch import PointResult
from studies.events import HillEvents
from studies.results import SensitivityResult, output_sensitivity
from studies.sweep import SweepResult
from tmeasy_sym.sim.plotting import plot_hill


@pytest.fixture(scope="module")
def short_run():
    """The hill program shortened to 2 s (roll back, drive, brake, release)."""
    scenario = tm.hill_scenario(drive_start=0.5, brake_start=1.0, release=1.5, end=2.0)
    return tm.simulate(scenario, tire=tm.paper_tire(), car=tm.paper_quarter_car())


def _strict_json(d: dict) -> dict:
    return json.loads(json.dumps(d, allow_nan=False))


def test_simulation_result_to_dict_is_json_with_the_version(short_run):
    d = _strict_json(short_run.to_dict())
    assert d["version"] == tm.__version__
    assert d["success"] is True and d["status"] == "finished"
    assert len(d["t"]) == len(short_run.t) and d["index"] == "t [s]"
    assert set(d["outputs"]) == set(short_run.outputs)
    assert d["outputs"]["x [m]"] == pytest.approx(short_run.outputs["x [m]"].tolist())
    assert d["scenario"]["phases"][1]["TD"] == pytest.approx(932.8)


def test_simulation_result_to_pandas(short_run):
    pytest.importorskip("pandas")
    frame = short_run.to_pandas()
    names = [label.split(" [")[0] for label in short_run.outputs]
    assert list(frame.columns) == ["t", *names] and "Fx" in names and "x" in names
    np.testing.assert_array_equal(frame["Fx"].to_numpy(), short_run.outputs["Fx [N]"])
    np.testing.assert_array_equal(frame["t"].to_numpy(), short_run.t)
    units = frame.attrs["units"]
    assert list(units) == list(frame.columns)  # every column has its unit
    assert units["t"] == "s" and units["x"] == "m" and units["Fx"] == "N"
    assert all(f"{n} [{units[n]}]" in short_run.outputs for n in names)


def test_to_pandas_without_pandas_says_how_to_install(short_run, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)  # makes `import pandas` fail
    with pytest.raises(ImportError, match=r"tmeasy-sym\[pandas\]"):
        short_run.to_pandas()


def test_plot_returns_a_figure_and_leaves_the_backend_alone(short_run):
    before = matplotlib.get_backend()
    fig = short_run.plot()
    assert isinstance(fig, Figure)
    # Default panels: x; v and r*Omega; Fx and Fz; TD and TB.
    assert len(fig.axes) == 4
    assert [line.get_label() for line in fig.axes[1].get_lines()] == ["v [m/s]", "r*Omega [m/s]"]
    one = short_run.plot(["sxN [-]"])
    assert len(one.axes) == 1
    assert matplotlib.get_backend() == before
    with pytest.raises(tm.ParameterError, match="are not outputs"):
        short_run.plot(["no such output"])


def test_plot_hill_writes_atomically(short_run, tmp_path):
    before = matplotlib.get_backend()
    path = tmp_path / "hill.png"
    plot_hill(short_run, path, skip=(0.5, 1.5))
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir()] == ["hill.png"]
    assert matplotlib.get_backend() == before


def test_plot_hill_failure_leaves_no_file(short_run, tmp_path):
    with pytest.raises(ValueError, match="xyz"):
        plot_hill(short_run, tmp_path / "hill.xyz", skip=(0.5, 1.5))
    assert list(tmp_path.iterdir()) == []


def _braking_result() -> BrakingResult:
    t = np.linspace(0.0, 1.0, 5)
    outputs = {"v [m/s]": 10 * (1 - t), "r*Omega [m/s]": 9 * (1 - t), "sxN [-]": -0.1 + 0 * t}
    outputs |= {"Fx [N]": -3000 + 0 * t, "TB [N m]": -900 + 0 * t, "x [m]": 10 * t}
    return BrakingResult(
        status="Solve_Succeeded",
        success=True,
        message="converged",
        stopping_distance_m=5.0,
        stopping_time_s=1.0,
        t=t,
        outputs=outputs,
        iterations=7,
        solve_time_s=0.1,
        nodes=4,
        mesh=t,
        objective=float("nan"),
    )


def test_braking_result_follows_the_same_names():
    result = _braking_result()
    d = _strict_json(result.to_dict())
    assert d["version"] == tm.__version__ and d["status"] == "Solve_Succeeded"
    assert d["stopping_distance_m"] == 5.0 and d["objective"] is None  # NaN -> null
    assert d["outputs"]["x [m]"] == pytest.approx([0.0, 2.5, 5.0, 7.5, 10.0])
    with pytest.warns(DeprecationWarning, match="use BrakingResult.outputs"):
        assert result.trajectories is result.outputs
    before = matplotlib.get_backend()
    fig = result.plot()
    assert isinstance(fig, Figure) and len(fig.axes) == 4
    assert matplotlib.get_backend() == before


def test_baseline_run_follows_the_same_names():
    t = np.linspace(0.0, 1.0, 3)
    run = BaselineRun(
        name="locked wheel",
        stopping_distance_m=4.0,
        stopping_time_s=1.0,
        t=t,
        outputs={"v [m/s]": 1 - t, "x [m]": t},
    )
    d = _strict_json(run.to_dict())
    assert d["version"] == tm.__version__ and d["name"] == "locked wheel" and d["success"]
    assert isinstance(run.plot(), Figure)
    pytest.importorskip("pandas")
    frame = run.to_pandas()
    assert list(frame.columns) == ["t", "v", "x"]
    assert frame.attrs["units"] == {"t": "s", "v": "m/s", "x": "m"}


def test_sweep_result_is_indexed_by_the_parameter():
    sweep = SweepResult(
        parameter="vN",
        values=np.array([0.01, 0.1]),
        columns={"creep_velocity_mm_s": np.array([0.1, np.nan])},
        units={"creep_velocity_mm_s": "mm/s"},
    )
    d = _strict_json(sweep.to_dict())
    assert d["version"] == tm.__version__ and d["index"] == "vN"
    assert d["columns"]["creep_velocity_mm_s"] == [0.1, None]
    assert d["outputs"]["creep_velocity_mm_s [mm/s]"] == [0.1, None]
    assert sweep.as_dict() == sweep.to_dict()
    assert isinstance(sweep.plot(), Figure)
    pytest.importorskip("pandas")
    frame = sweep.to_pandas()
    assert list(frame.columns) == ["vN", "creep_velocity_mm_s"]
    assert frame.attrs["units"] == {"creep_velocity_mm_s": "mm/s"}  # vN without a unit
    with_unit = SweepResult(
        parameter="vN",
        values=sweep.values,
        columns=sweep.columns,
        units={**sweep.units, "vN": "m/s"},
    )
    assert with_unit.to_dict()["index"] == "vN [m/s]" and "vN" in with_unit.to_dict()
    assert with_unit.to_pandas().attrs["units"] == {"vN": "m/s", "creep_velocity_mm_s": "mm/s"}


def test_to_pandas_refuses_two_columns_of_one_name():
    pytest.importorskip("pandas")
    run = BaselineRun(
        name="twice",
        stopping_distance_m=1.0,
        stopping_time_s=1.0,
        t=np.zeros(2),
        outputs={"x [m]": np.zeros(2), "x [mm]": np.zeros(2)},
    )
    with pytest.raises(ValueError, match="two columns are named 'x'"):
        run.to_pandas()


def test_sensitivity_and_point_results_carry_the_version():
    out = output_sensitivity(2.0, "Hz", [0.5, -1.0], ("vN", "cx"), {"vN": 0.1, "cx": 1e5})
    # elasticity = p/y * dy/dp: 0.1/2*0.5 = 0.025 and 1e5/2*(-1) = -5e4.
    assert out.elasticities == {"vN": pytest.approx(0.025), "cx": pytest.approx(-5e4)}
    result = SensitivityResult(
        parameters={"vN": 0.1, "cx": 1e5}, outputs={"f": out}, method="forward"
    )
    d = _strict_json(result.to_dict())
    assert d["version"] == tm.__version__ and d["status"] == "finished"
    assert d["outputs"]["f"]["d_dcx"] == -1.0
    assert isinstance(result.plot(), Figure)
    events = HillEvents(labels=("stop",), times=np.array([6.0]), crossings=0, newton_iterations=3)
    point = PointResult(values={"stop_time_s": 6.0}, derivatives={}, events=events)
    p = _strict_json(point.to_dict())
    assert p["version"] == tm.__version__ and p["events"]["times"] == [6.0]
    assert isinstance(point.plot(), Figure)
    pytest.importorskip("pandas")
    assert list(result.to_pandas().loc["f", ["value", "unit"]]) == [2.0, "Hz"]
    assert point.to_pandas()["stop_time_s"].tolist() == [6.0]
