"""The ``tmeasy`` command line: hill, forces, curves and the common options."""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tmeasy_sym.cli.main import main

CHRONO = Path(__file__).resolve().parents[3] / "shared" / "data" / "chrono"
HILL_KEYS = {
    "stop_time_s",
    "stop_position_m",
    "oscillation_frequency_hz",
    "hold_force_N_at_10s",
    "hold_force_N_at_90s",
    "position_m_at_10s",
    "position_m_at_90s",
    "creep_velocity_mm_s",
    "velocity_m_s_at_100s",
    "integration_wall_time_s",
}


def run_json(capsys, *argv):
    assert main([*argv, "--json"]) == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1  # one JSON object and nothing else
    return json.loads(out)


def test_hill_json_plot_and_csv(capsys, tmp_path):
    plot, table = tmp_path / "hill.png", tmp_path / "hill.csv"
    summary = run_json(capsys, "hill", "--plot", str(plot), "--csv", str(table))
    assert HILL_KEYS <= set(summary)
    assert 0.45 <= summary["creep_velocity_mm_s"] <= 0.7
    assert plot.stat().st_size > 50_000
    with table.open() as handle:
        rows = list(csv.reader(handle))
    assert rows[0][:3] == ["t [s]", "x [m]", "v [m/s]"]
    assert "Fx [N]" in rows[0] and "TB [N m]" in rows[0] and "r*Omega [m/s]" in rows[0]
    assert len(rows) == 20_002  # header + 100 s at 5 ms


def test_set_overrides_tire_and_scenario_values(capsys):
    base = run_json(capsys, "hill")
    slow = run_json(capsys, "hill", "--set", "vN=0.02", "--set", "cx=120000")
    assert slow["creep_velocity_mm_s"] < 0.5 * base["creep_velocity_mm_s"]
    assert slow["oscillation_frequency_hz"] < base["oscillation_frequency_hz"]
    flat = run_json(capsys, "hill", "--set", "alpha_deg=0", "--set", "release=99")
    assert abs(flat["hold_force_N_at_90s"]) < 1.0


def test_forces_json(capsys):
    assert run_json(capsys, "forces", "--sx", "0.1") == {"Fx_N": 3200.0, "Fy_N": 0.0}
    parabolic = run_json(capsys, "forces", "--sx", "0.2", "--shape", "parabolic")
    cubic = run_json(capsys, "forces", "--sx", "0.2")
    assert parabolic["Fx_N"] != cubic["Fx_N"]
    assert cubic["Fx_N"] == pytest.approx(3200 - 100 * (1 / 3) ** 2 * (3 - 2 / 3), rel=1e-14)


@pytest.mark.skipif(not CHRONO.is_dir(), reason="shared/data/chrono is not beside the repository")
def test_curves_with_a_chrono_tire(capsys, tmp_path):
    plot = tmp_path / "curves.png"
    with pytest.warns(UserWarning, match="not used"):
        summary = run_json(
            capsys, "curves", "--tire", str(CHRONO / "HMMWV_TMeasyTire.json"), "--plot", str(plot)
        )
    assert summary["Fz_8563_N"]["FxM_N"] == pytest.approx(7575.3614, rel=1e-4)
    assert plot.stat().st_size > 30_000


def test_bad_input_is_reported_with_field_value_and_rule(capsys):
    assert main(["hill", "--set", "vN=-1"]) == 2
    assert "vN = -1.0: must be > 0" in capsys.readouterr().err
    assert main(["hill", "--set", "mu_road=0.8"]) == 2
    assert "mu_road = '0.8': is not a known name" in capsys.readouterr().err
    assert main(["forces", "--sx", "0.1", "--set", "cx=abc"]) == 2
    assert "cx = 'abc': must be a number" in capsys.readouterr().err
    assert main(["forces", "--sx", "0.1", "--tire", "nonsense"]) == 2
    assert "not a built-in tire" in capsys.readouterr().err


@pytest.mark.skipif(shutil.which("tmeasy") is None, reason="the console script is not installed")
def test_console_script_prints_one_json_object():
    done = subprocess.run(
        ["tmeasy", "forces", "--sx", "-0.3", "--json"], capture_output=True, text=True, check=True
    )
    assert json.loads(done.stdout)["Fx_N"] < -3100
    module = subprocess.run(
        [sys.executable, "-m", "tmeasy_sym.cli.main", "forces", "--sx", "0", "--json"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert json.loads(module.stdout) == {"Fx_N": 0.0, "Fy_N": 0.0}
