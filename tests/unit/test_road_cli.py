"""``tmeasy contact --road SPEC``: the step smoothing from the command line."""

from __future__ import annotations

import json
import math

import pytest

from tmeasy_sym.cli.main import main


def _run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_contact_on_a_step(capsys, tmp_path):
    png, csv = tmp_path / "step.png", tmp_path / "step.csv"
    code, out, _ = _run(
        capsys, "contact", "--road", "step:0.05@2.0", "--points", "801", "--plot", str(png),
        "--csv", str(csv), "--json",
    )  # fmt: skip
    assert code == 0
    summary = json.loads(out)
    dx = summary["dx_m"]
    assert summary["tilt_length_m"] == pytest.approx(2 * dx, abs=3e-3)
    assert summary["max_track_normal_angle_deg"] == pytest.approx(
        math.degrees(math.atan(0.05 / (2 * dx))), abs=1e-6
    )
    assert summary["max_road_angle_deg"] > 85
    assert png.stat().st_size > 10_000
    header = csv.read_text().splitlines()[0]
    assert header.startswith("x [m],centre z [m],road z [m]")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["step.csv", "step.png"]  # no temporary


def test_contact_text_output(capsys):
    code, out, _ = _run(capsys, "contact", "--road", "slope:15+bump:0.02,0.3@1", "--points", "51")
    assert code == 0
    assert "tilt_range_m" in out and "dx_m" in out


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--road", "stair:0.05@2"], "unknown road 'stair'"),
        (["--road", "step:0.05@2", "--set", "cz1=None", "--set", "cz2=None"], "no vertical"),
        (["--road", "flat", "--set", "wings=2"], "wings = '2': is not a known name"),
        (["--road", "flat", "--start", "3", "--end", "1"], "end = 1.0: must be > start"),
    ],
)
def test_contact_errors(capsys, argv, words):
    code, _, err = _run(capsys, "contact", *argv)
    assert code == 2
    assert words in err
