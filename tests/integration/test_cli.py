"""The ``tmeasy`` command line: hill, forces, curves and the common options."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from importlib.metadata import version
from pathlib import Path

import pytest

import tmeasy_sym
from tmeasy_sym.cli.main import main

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
    "build_wall_time_s",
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
    # the creep balance of the paper tire (tests/integration/test_hill.py): 0.58105 mm/s
    assert summary["creep_velocity_mm_s"] == pytest.approx(0.58105, rel=1e-3)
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


def test_forces_json_paper_tire(capsys):
    # The paper's tire is isotropic (no lateral data): hx = hy = 1, sxN = sx.
    forces = run_json(capsys, "forces", "--sx", "0.1")
    assert forces == {
        "Fx_N": 3200.0,
        "Fy_N": 0.0,
        "sx": 0.1,
        "sy": 0.0,
        "sxN": 0.1,
        "syN": 0.0,
        "hx": 1.0,
        "hy": 1.0,
        "Fz_N": pytest.approx(3790.292942358304),
        "shape": "cubic",
        # no moment data (no trail, no rolling resistance, no vertical stiffness): zeros
        "Mz_Nm": 0.0,
        "Mx_Nm": 0.0,
        "My_Nm": 0.0,
        "Fy_camber_N": 0.0,
        "trail_m": 0.0,
        "contact_length_m": 0.0,
        "camber_deg": 0.0,
        "rolling": "forward",
        "convention": "paper",
        "version": tmeasy_sym.__version__,  # every JSON output records the version
        "wall_time_s": pytest.approx(0.5, abs=0.5),  # and the run's wall time
    }
    parabolic = run_json(capsys, "forces", "--sx", "0.2", "--shape", "parabolic")
    cubic = run_json(capsys, "forces", "--sx", "0.2")
    assert parabolic["Fx_N"] != cubic["Fx_N"]
    assert cubic["Fx_N"] == pytest.approx(3200 - 100 * (1 / 3) ** 2 * (3 - 2 / 3), rel=1e-14)


# Values of the built-in set "hmmwv", typed in from Project Chrono's
# data/vehicle/hmmwv/tire/HMMWV_TMeasyTire.json (at FzN).
HMMWV = dict(FzN=8562.8266, dFx0=151447.29, FxM=7575.3614, sxM=0.12)
HMMWV.update(dFy0=50931.693, FyM=6615.0404, syM=0.38786)


def hmmwv_factors() -> tuple[float, float]:
    """hx, hy at FzN (Rill & Hirschberg 2009, section 4), from the typed-in values."""
    rx, ry = HMMWV["FxM"] / HMMWV["dFx0"], HMMWV["FyM"] / HMMWV["dFy0"]
    total = HMMWV["sxM"] + HMMWV["syM"]
    return HMMWV["sxM"] / total + rx / (rx + ry), HMMWV["syM"] / total + ry / (rx + ry)


@pytest.mark.parametrize("shape", ["cubic", "parabolic"])
def test_forces_at_the_maxima_of_a_chrono_set_are_the_maxima(capsys, shape):
    # Physical slips: F(sxM) = FxM and F(syM) = FyM at FzN, whatever the shape.
    x = run_json(capsys, "forces", "--tire", "hmmwv", "--sx", "0.12", "--shape", shape)
    assert x["Fx_N"] == pytest.approx(HMMWV["FxM"], rel=1e-12)
    assert x["Fy_N"] == 0.0 and x["Fz_N"] == HMMWV["FzN"]
    y = run_json(capsys, "forces", "--tire", "hmmwv", "--sx", "0", "--sy", "0.38786")
    assert y["Fy_N"] == pytest.approx(HMMWV["FyM"], rel=1e-12)


def test_forces_json_of_an_anisotropic_tire(capsys):
    hx, hy = hmmwv_factors()
    assert abs(hx - 1) > 0.4  # anisotropic: physical and normalized slips differ
    forces = run_json(capsys, "forces", "--tire", "hmmwv", "--sx", "0.05", "--sy", "0.1")
    assert forces["hx"] == pytest.approx(hx, rel=1e-12)
    assert forces["hy"] == pytest.approx(hy, rel=1e-12)
    assert (forces["sx"], forces["sy"]) == (0.05, 0.1)
    assert forces["sxN"] == pytest.approx(0.05 / hx, rel=1e-12)
    assert forces["syN"] == pytest.approx(0.1 / hy, rel=1e-12)
    assert forces["Fz_N"] == HMMWV["FzN"]
    normalized = run_json(
        capsys,
        "forces",
        "--tire",
        "hmmwv",
        "--normalized",
        "--sx",
        repr(0.05 / hx),
        "--sy",
        repr(0.1 / hy),
    )
    assert normalized["sx"] == pytest.approx(0.05, rel=1e-12)
    assert normalized["Fx_N"] == pytest.approx(forces["Fx_N"], rel=1e-12)
    assert normalized["Fy_N"] == pytest.approx(forces["Fy_N"], rel=1e-12)
    # the combined force points along the normalized slip (eq. 6)
    assert forces["Fy_N"] / forces["Fx_N"] == pytest.approx((0.1 / hy) / (0.05 / hx))


def test_forces_at_another_load(capsys):
    # FxM at 2*FzN is FxM_2 = 12808.276 N at sxM_2 = 0.15 (HMMWV_TMeasyTire.json).
    forces = run_json(capsys, "forces", "--tire", "hmmwv", "--sx", "0.15", "--fz", "17125.6532")
    assert forces["Fx_N"] == pytest.approx(12808.276, rel=1e-12)
    assert forces["Fz_N"] == 17125.6532


def test_curves_with_a_chrono_tire(capsys, tmp_path):
    plot = tmp_path / "curves.png"
    summary = run_json(capsys, "curves", "--tire", "hmmwv", "--plot", str(plot))
    assert summary["Fz_8563_N"]["FxM_N"] == pytest.approx(7575.3614, rel=1e-4)
    assert summary["Fz_8563_N"]["FyM_N"] == pytest.approx(6615.0404, rel=1e-4)
    assert plot.stat().st_size > 30_000
    assert [p.name for p in tmp_path.iterdir()] == ["curves.png"]  # no temporary left
    table = summary["table"]
    assert table["slip"] == "sx = sy" and table["slips"][:3] == [0.0, 0.05, 0.1]
    assert table["loads_N"] == pytest.approx([4281.4133, 8562.8266, 17125.6532])
    assert table["Fx_N"][1][0] == 0.0
    assert max(table["Fx_N"][1]) <= 7575.3614 + 1e-9


def test_curves_table_over_normalized_slips(capsys):
    hx, _ = hmmwv_factors()
    physical = run_json(capsys, "curves", "--tire", "hmmwv")["table"]
    normalized = run_json(capsys, "curves", "--tire", "hmmwv", "--normalized")["table"]
    assert normalized["slip"] == "sxN = syN"
    # at sxN = 0.05: sx = hx*0.05; the cubic's first segment (Rill & Hirschberg 2009, eq. 1)
    sx = hx * 0.05
    sigma = sx / HMMWV["sxM"]
    expected = HMMWV["dFx0"] * sx / (1 + sigma * (sigma + HMMWV["dFx0"] * 0.12 / 7575.3614 - 2))
    assert normalized["Fx_N"][1][1] == pytest.approx(expected, rel=1e-12)
    assert physical["Fx_N"][1][1] != pytest.approx(expected, rel=1e-3)


def test_curves_prints_a_table(capsys):
    assert main(["curves"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == ["sx", "=", "sy", "Fx@3790N", "Fy@3790N"]
    assert len(lines) == 22  # header and 21 slips 0, 0.05, ..., 1
    slip, Fx, Fy = (float(v) for v in lines[3].split())  # sx = 0.1 = sxM of the paper
    assert (slip, Fx, Fy) == (0.1, 3200.0, 3200.0)


def test_tires_lists_every_builtin_set(capsys):
    tires = run_json(capsys, "tires")["tires"]
    assert [t["name"] for t in tires] == ["paper", "hmmwv", "hmmwv-converted", "suv-converted"]
    paper, hmmwv = tires[0], tires[1]
    assert (paper["load_dependent"], paper["lateral"]) == (False, False)
    assert (hmmwv["load_dependent"], hmmwv["lateral"]) == (True, True)
    assert "Rill" in paper["source"] and "HMMWV_TMeasyTire.json" in hmmwv["source"]
    assert main(["tires"]) == 0
    text = capsys.readouterr().out
    assert "suv_TMeasy_converted.json" in text and "hmmwv-converted" in text


def test_notes_are_one_line_and_quiet_silences_them(capsys):
    fixture = Path(__file__).resolve().parents[1] / "data" / "chrono_tmeasy_fixture.json"
    assert main(["forces", "--sx", "0.1", "--tire", str(fixture)]) == 0
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("tmeasy forces: note: ")
    assert "values not used by the model" in err and "warn_unused" not in err
    assert main(["forces", "--sx", "0.1", "--tire", str(fixture), "--quiet"]) == 0
    assert capsys.readouterr().err == ""
    # a set without load data has one characteristic, at its FzN: no other load
    for fz in ("2000", "0"):
        assert main(["forces", "--sx", "0.1", "--fz", fz, "--quiet"]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and f"--fz = {float(fz)}: tire 'paper' has no load data" in err
        assert "FzN = 3790.292942 N only" in err
    assert main(["forces", "--sx", "0.1", "--fz", "3790.292942358304"]) == 0
    assert capsys.readouterr().err == ""
    assert main(["forces", "--sx", "0.1", "--tire", "hmmwv", "--fz", "3000"]) == 0
    assert capsys.readouterr().err == ""  # a load-dependent set within its range: no note
    # hmmwv's range starts at FzN/4 = 8562.8266/4 = 2140.71 N
    assert main(["forces", "--sx", "0.1", "--tire", "hmmwv", "--fz", "1000"]) == 0
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--fz = 1000 N is below the validated load range" in err
    assert "[2140.71, 17125.7] N" in err


def test_bad_input_is_reported_with_field_value_and_rule(capsys):
    assert main(["hill", "--set", "vN=-1"]) == 2
    assert "vN = -1.0: must be > 0" in capsys.readouterr().err
    assert main(["hill", "--set", "mu_road=0.8"]) == 2
    assert "mu_road = '0.8': is not a known name" in capsys.readouterr().err
    assert main(["forces", "--sx", "0.1", "--set", "cx=abc"]) == 2
    assert "cx = 'abc': must be a number" in capsys.readouterr().err
    assert main(["forces", "--sx", "0.1", "--tire", "nonsense"]) == 2
    assert "not a built-in tire" in capsys.readouterr().err


def test_console_script_prints_one_json_object():
    script = Path(sys.executable).parent / "tmeasy"
    done = subprocess.run(
        [str(script), "forces", "--sx", "-0.3", "--json"], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["Fx_N"] < -3100
    module = subprocess.run(
        [sys.executable, "-m", "tmeasy_sym.cli.main", "forces", "--sx", "0", "--json"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert json.loads(module.stdout)["Fx_N"] == 0.0


def test_version_and_help_show_defaults():
    script = Path(sys.executable).parent / "tmeasy"
    done = subprocess.run([str(script), "--version"], capture_output=True, text=True)
    assert done.returncode == 0
    assert done.stdout == f"tmeasy {version('tmeasy-sym')}\n"
    # one help through the console script; the others from the parser it builds (one
    # interpreter start each cost about a second)
    text = subprocess.run(
        [str(script), "hill", "--help"], capture_output=True, text=True, check=True
    ).stdout
    helps = {"hill": text}
    from tests.unit.test_cli_help import subcommands

    parsers = subcommands()
    for command in ("forces", "curves", "tires", "codegen", "sweep", "braking"):
        helps[command] = parsers[command].format_help()
    for command, text in helps.items():
        assert "(default: paper)" in text, command  # --tire
        assert "``" not in text and ":mod:" not in text and ":func:" not in text, command


def test_every_option_has_help_with_its_default():
    import argparse

    from tmeasy_sym.cli.main import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    ours = ("hill", "forces", "curves", "tires", "contact", "ride", "codegen")
    for name in (*ours, "sweep", "study", "sensitivity", "braking"):
        for action in sub.choices[name]._actions:
            assert action.help, f"{name} {action.option_strings} has no help"
            formatter = sub.choices[name]._get_formatter()
            shown = formatter._get_help_string(action)
            if action.default not in (None, False, [], argparse.SUPPRESS) and not action.required:
                assert "default" in shown, f"{name} {action.option_strings}: {shown}"


def test_forces_json_moments_of_a_chrono_set(capsys):
    """Mz, Mx, My of steady rolling (docs/model/moments.md), against hand formulas."""
    import math

    forward = run_json(capsys, "forces", "--tire", "hmmwv", "--sx", "0", "--sy", "0.1")
    backward = run_json(
        capsys, "forces", "--tire", "hmmwv", "--sx", "0", "--sy", "0.1", "--rolling", "backward"
    )
    FzN, r0, cz = HMMWV["FzN"], 0.4699, 411121.0  # HMMWV_TMeasyTire.json, a linear spring
    dz = FzN / cz
    L = 2 * math.sqrt(r0 * dz)  # Chrono's contact length
    w = 0.40726 / 0.82534
    u = 0.1 / 0.40726
    nL = 0.178 * ((1 - w) * (1 - u) + w * (1 - (3 - 2 * u) * u * u))  # Rill's trail
    assert forward["contact_length_m"] == pytest.approx(L, rel=1e-12)
    assert forward["Mz_Nm"] == pytest.approx(-nL * L * forward["Fy_N"], rel=1e-12)
    assert forward["My_Nm"] == pytest.approx(-0.015 * FzN * (r0 - dz), rel=1e-12)
    assert backward["My_Nm"] == pytest.approx(-forward["My_Nm"], rel=1e-15)
    assert forward["Mx_Nm"] == 0.0 and forward["Fy_camber_N"] == 0.0
    cambered = run_json(
        capsys, "forces", "--tire", "hmmwv", "--sx", "0", "--sy", "0", "--camber-deg", "1"
    )
    g = math.radians(1)
    # both edges on the road: Mx = -cz*b^2/12*sin(gamma)*cos(gamma) (Chrono's -cz*b^2/12*gamma)
    expected = -cz * 0.3175**2 / 12 * math.sin(g) * math.cos(g)
    assert cambered["Mx_Nm"] == pytest.approx(expected, rel=1e-12)
    assert cambered["Fy_camber_N"] < 0 and cambered["Fy_N"] == cambered["Fy_camber_N"]


def test_hill_method_rodas_follows_idas_and_the_vertical_car_refuses_it(capsys):
    from tmeasy_sym.codegen.generate import find_compiler

    idas = run_json(capsys, "hill")
    if find_compiler() is not None:  # RODAS is compiled C
        rodas = run_json(capsys, "hill", "--method", "rodas")
        for key in ("stop_position_m", "position_m_at_10s", "position_m_at_90s"):
            assert rodas[key] == pytest.approx(idas[key], abs=1e-6), key
    assert main(["hill", "--vertical", "--method", "rodas"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--method" in err and "idas" in err
