"""``tmeasy parking`` and tmeasy_sym.sim.parking: the steer loop and the creep at stand-still."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import matplotlib
import pytest

import tmeasy_sym
from tmeasy_sym.cli.main import main
from tmeasy_sym.params.sets import paper_tire
from tmeasy_sym.params.tires import load_tire
from tmeasy_sym.sim.parking import ParkingScenario, creep_closed_form, simulate_parking

KEYS = {"bore_torque_max_Nm", "loop_area_Nm_rad", "steer_amplitude_deg", "steer_creep_deg_s"}


def paper_creep_by_hand(vN: float, fraction: float = 0.5) -> float:
    """Creep rate [deg/s] of the paper tire held by fraction*RB*FM, by bisection.

    Isotropic, no load dependence: at pure bore slip the characteristic is the
    paper's (dF0 = 100 kN, FM = 3200 N at sM = 0.1).  Steady creep needs
    F(s) = Ts/RB = fraction*FM with s = RB*psi_dot/vN (docs/model/bore.md#creep).
    """
    RB = (0.116 + 0.2) / 6

    def F(s):  # first segment, s <= sM
        sigma = s / 0.1
        return 1e5 * s / (1 + sigma * (sigma + 1e5 * 0.1 / 3200 - 2))

    lo, hi = 0.0, 0.1
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if F(mid) < fraction * 3200 else (lo, mid)
    return math.degrees(vN * 0.5 * (lo + hi) / RB)


@pytest.fixture(scope="module")
def paper_runs():
    tire = paper_tire()
    return {vN: simulate_parking(replace(tire, vN=vN)) for vN in (0.05, 0.025, 0.0125)}


def test_creep_matches_the_closed_form_and_scales_with_vN(paper_runs):
    for vN, result in paper_runs.items():
        creep = result.figures["steer_creep_deg_s"]
        assert creep == pytest.approx(paper_creep_by_hand(vN), rel=1e-6)
        assert result.figures["steer_creep_closed_form_deg_s"] == pytest.approx(
            paper_creep_by_hand(vN), rel=1e-12
        )
    rates = [paper_runs[vN].figures["steer_creep_deg_s"] for vN in (0.05, 0.025, 0.0125)]
    # halving vN halves the creep: the creep slip s* does not depend on vN
    assert rates[0] / rates[1] == pytest.approx(2.0, rel=1e-5)
    assert rates[1] / rates[2] == pytest.approx(2.0, rel=1e-5)


def test_loop_is_bounded_by_the_sliding_torque_and_dissipates(paper_runs):
    figures = paper_runs[0.05].figures
    RB = (0.116 + 0.2) / 6
    # |Mb| never exceeds RB*FM; at the fastest steering (sB = 0.66 > sS = 0.4) it slides
    assert RB * 3100 * 0.95 < figures["bore_torque_max_Nm"] <= RB * 3200
    # a loop inside the rectangle 2*A x 2*max|Mb|, traversed clockwise (energy spent)
    A = math.radians(30.0)
    assert 0 < figures["loop_area_Nm_rad"] < 4 * A * figures["bore_torque_max_Nm"]
    assert figures["steer_amplitude_deg"] == 30.0
    result = paper_runs[0.05]
    assert result.t[-1] == pytest.approx(10.0) and result.to_dict()["success"]


def test_a_smaller_amplitude_sticks_more():
    # at 2 deg the rim turns slowly (|sB| <= RB*A*2*pi*f/vN = 0.046 < sM = 0.1):
    # the torque stays well below RB*FM
    small = simulate_parking(paper_tire(), ParkingScenario(amplitude_deg=2.0, hold_duration=3.0))
    assert small.figures["bore_torque_max_Nm"] < 0.9 * (0.316 / 6) * 3200


def test_creep_of_a_load_dependent_tire_against_its_closed_form():
    tire = load_tire("hmmwv")
    result = simulate_parking(tire, ParkingScenario(Fz=1.3 * tire.FzN, hold_fraction=0.3))
    figures = result.figures
    assert figures["Fz_N"] == pytest.approx(1.3 * tire.FzN)
    expected = creep_closed_form(
        tire, figures["Fz_N"], figures["patch_length_m"], figures["hold_torque_Nm"]
    )
    assert figures["steer_creep_deg_s"] == pytest.approx(math.degrees(expected), rel=1e-6)


def test_scenario_rules():
    for kw, words in (
        ({"hold_fraction": 1.0}, "hold_fraction = 1.0: must be < 1"),
        ({"cycles": 1.5}, "cycles = 1.5: must be a whole number"),
        ({"Fz": -5.0}, "Fz = -5.0: must be a load > 0 N"),
        ({"Fz": 0.0}, "Fz = 0.0: must be a load > 0 N"),
        ({"creep_window": 20.0}, "creep_window = 20.0: must be < hold_duration"),
        ({"steer_inertia": 0.0}, "steer_inertia = 0.0: must be > 0"),
    ):
        with pytest.raises(tmeasy_sym.ParameterError, match=words):
            ParkingScenario(**kw)


def test_parking_json_and_plot(capsys, tmp_path):
    plot = tmp_path / "parking.png"
    before = matplotlib.get_backend()
    matplotlib.use("svg")  # not Agg, so that a switch to Agg would show
    try:
        assert main(["parking", "--tire", "hmmwv", "--plot", str(plot), "--json"]) == 0
        assert matplotlib.get_backend() == "svg"
    finally:
        matplotlib.use(before)
    assert plot.read_bytes()[:4] == b"\x89PNG"
    out = capsys.readouterr().out
    assert out.count("\n") == 1
    summary = json.loads(out)
    assert KEYS <= set(summary) and summary["version"] == tmeasy_sym.__version__
    assert summary["assumed"] == ["c_psi", "d_psi"] and summary["tire"] == "hmmwv"
    assert plot.stat().st_size > 20_000
    assert [p.name for p in tmp_path.iterdir()] == ["parking.png"]  # no temporary left


def test_parking_set_changes_load_and_vN(capsys):
    def run(*argv):
        assert main(["parking", "--json", *argv]) == 0
        return json.loads(capsys.readouterr().out)

    base, slow = run(), run("--set", "vN=0.025", "--set", "c_psi=1000")
    assert slow["steer_creep_deg_s"] == pytest.approx(0.5 * base["steer_creep_deg_s"], rel=1e-5)
    assert "c_psi" not in slow["assumed"]  # the user's value is not the set's assumption
    assert run("--set", "Fz=2000")["Fz_N"] == 2000.0


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--set", "hold_fraction=1.5"], "hold_fraction = 1.5: must be < 1"),
        (["--set", "wings=2"], "wings = '2': is not a known name"),
        (["--tire", "hmmwv", "--set", "c_psi=none"], "c_psi = None: the bore torque needs"),
        (["--set", "patch_length=none"], "patch_length = None: tire 'paper' gives neither"),
        (["--tire", "hmmwv", "--set", "Fz=20000"], "Fz = 20000.0: is above the validated"),
    ],
)
def test_parking_errors_exit_2_with_one_line(capsys, argv, words):
    assert main(["parking", *argv]) == 2
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1
