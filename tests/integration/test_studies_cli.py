"""The studies' commands end to end: sensitivity, sweep (small) and the sweep's files."""

from __future__ import annotations

import csv
import json

import matplotlib
import pytest

from tmeasy_sym.cli.main import main

HILL_KEYS = {
    "creep_velocity_mm_s",
    "hold_force_N_at_90s",
    "stop_position_m",
    "oscillation_frequency_hz",
}


def run_json(capsys, *argv):
    assert main([*argv, "--json"]) == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1
    return json.loads(out)


def test_sensitivity_json_hill_part(capsys):
    summary = run_json(capsys, "sensitivity", "--no-braking")
    assert set(summary) == {"hill", "braking", "version", "wall_time_s"}
    assert HILL_KEYS <= set(summary["hill"])
    for out in summary["hill"].values():
        assert {"value", "d_dvN", "d_dcx"} <= set(out)
    creep = summary["hill"]["creep_velocity_mm_s"]
    assert creep["value"] == pytest.approx(0.581, abs=2e-3)
    # creep = vN * s*: the elasticity in vN is 1 (to the fading oscillation at 10 s).
    assert creep["elasticity_vN"] == pytest.approx(1.0, abs=1e-3)
    assert summary["hill"]["oscillation_frequency_hz"]["elasticity_cx"] == pytest.approx(
        0.5, abs=0.05
    )


def test_sensitivity_by_name_with_overrides(capsys):
    summary = run_json(capsys, "sensitivity", "--no-braking", "--wrt", "m,dx", "--set", "vN=0.01")
    creep = summary["hill"]["creep_velocity_mm_s"]
    assert set(creep) >= {"d_dm", "d_ddx"} and "d_dvN" not in creep
    assert creep["value"] == pytest.approx(0.1162, rel=2e-3)
    assert summary["hill"]["hold_force_N_at_90s"]["elasticity_m"] == pytest.approx(1.0)


def test_sensitivity_refuses_an_unknown_parameter(capsys):
    assert main(["sensitivity", "--no-braking", "--wrt", "vN,bogus"]) == 2
    assert "bogus" in capsys.readouterr().err


def test_small_sweep_end_to_end(capsys, tmp_path):
    table, figure = tmp_path / "sweep.csv", tmp_path / "sweep.png"
    # The plot must leave the caller's backend alone: set one that is not Agg (the
    # headless default, which a matplotlib.use("Agg") would not visibly change).
    original = matplotlib.get_backend()
    matplotlib.use("svg")
    try:
        summary = run_json(
            capsys,
            "sweep",
            "--param",
            "cx",
            "--values",
            "100000,300000",
            "--no-braking",
            "--csv",
            str(table),
            "--plot",
            str(figure),
        )
        assert matplotlib.get_backend() == "svg"
    finally:
        matplotlib.use(original)
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []
    columns = summary["columns"]
    assert summary["values"] == [100000.0, 300000.0]
    f, stick = columns["oscillation_frequency_hz"], columns["sticking_frequency_hz"]
    assert f[1] > f[0] and all(a < b for a, b in zip(f, stick, strict=True))
    assert columns["linearized_frequency_hz"] == pytest.approx(columns["predicted_frequency_hz"])
    with table.open() as handle:
        rows = list(csv.reader(handle))
    assert rows[0][0] == "cx" and "creep_velocity_mm_s [mm/s]" in rows[0]
    assert not [name for name in rows[0] if "min" in name.split("[")[-1]]  # creep in mm/s only
    assert len(rows) == 3
    assert figure.stat().st_size > 30_000


def test_quick_study_writes_its_report(capsys, tmp_path):
    pytest.importorskip("ocp.problems.braking.solve")
    summary = run_json(capsys, "study", "--out", str(tmp_path), "--quick")
    for name in ("report.md", "sweep_vN.png", "sweep_cx.csv", "sensitivities_braking.json"):
        assert (tmp_path / name).is_file()
    # creep = 1000 vN s* [mm/s]: 1/60 mm/s (1 mm/min) is reached at vN = 1/(60 000 s*)
    # = 1.43e-3 m/s.
    assert summary["creep_limit_mm_s"] == pytest.approx(1 / 60)
    assert summary["largest_vN_for_creep_limit_m_s"] == pytest.approx(1.43e-3, rel=0.01)
    # road friction scales FxM, FxS (and the slips): mu's elasticity is about FxM's plus
    # FxS's, mu0's its negative, so they rank with FxM right after m
    ranking = summary["braking_ranking"]
    assert ranking[0] == "m" and set(ranking[1:4]) == {"mu0", "mu", "FxM"}
    assert summary["frequency_hz_at_cx_max"] > summary["frequency_hz_at_cx_min"]
    text = (tmp_path / "report.md").read_text()
    assert "largest vN that keeps the creep under 0.01667 mm/s (1 mm per minute)" in text
    assert "mm/min" not in text  # creep in mm/s, as in every output
    assert "Parameters ranked by the elasticity of the optimal stopping distance" in text


def test_failing_study_leaves_the_old_report_intact(capsys, tmp_path, monkeypatch):
    import studies.report

    out = tmp_path / "study"
    out.mkdir()
    (out / "report.md").write_text("old report")

    def half_written(folder, *args):
        (folder / "sweep_vN.csv").write_text("vN,creep\n0.001,")  # cut mid-row
        raise KeyboardInterrupt  # the user stops the study half-way

    monkeypatch.setattr(studies.report, "hill_sensitivities", lambda **kw: None)
    monkeypatch.setattr(studies.report, "braking_hook", lambda options: (None, "off"))
    monkeypatch.setattr(studies.report, "_sweeps", half_written)
    assert main(["study", "--out", str(out), "--quick", "--json"]) == 130
    assert [p.name for p in out.iterdir()] == ["report.md"]
    assert (out / "report.md").read_text() == "old report"
    assert [p.name for p in tmp_path.iterdir()] == ["study"]  # no temporary folder left
    assert "interrupted" in capsys.readouterr().err
