"""The engineer's guess from a tire size (tmeasy_sym.params.guess, docs/model/guess.md).

Expectations are the ETRTO tables' published values, hand computations, the
independent transcription of Chrono 8's guess in tests/chrono_guess_reference.py,
and a simulation of the paper's hill whose hold force must balance the slope.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math

import pytest

import tmeasy_sym as tm
from tests import chrono_guess_reference as chrono
from tmeasy_sym.cli.main import main
from tmeasy_sym.params.guess import guess_kind
from tmeasy_sym.params.io_toml import write_toml
from tmeasy_sym.params.parameters import TireParameters
from tmeasy_sym.params.tire_size import LOAD_INDEX_KG, SPEED_SYMBOL_KMH, parse_tire_size

CAR, TRUCK = "205/55 R16 91V", "315/80 R22.5 156/150L"


# -- parsing -------------------------------------------------------------


@pytest.mark.parametrize(
    ("spec", "text", "width", "ratio", "rim_inch", "li", "li2", "speed"),
    [
        (CAR, CAR, 0.205, 0.55, 16.0, 91, None, "V"),
        ("205/55R16 91 V", CAR, 0.205, 0.55, 16.0, 91, None, "V"),
        ("  205 / 55 r16   91v ", CAR, 0.205, 0.55, 16.0, 91, None, "V"),
        (TRUCK, TRUCK, 0.315, 0.80, 22.5, 156, 150, "L"),
        ("315/80R22.5 156/150 L", TRUCK, 0.315, 0.80, 22.5, 156, 150, "L"),
        ("225/45 ZR17 94W", "225/45 ZR17 94W", 0.225, 0.45, 17.0, 94, None, "W"),
        ("215/65 R16C 109/107T", "215/65 R16C 109/107T", 0.215, 0.65, 16.0, 109, 107, "T"),
        ("175/65 R14 82", "175/65 R14 82", 0.175, 0.65, 14.0, 82, None, None),
        ("225/45 R17 94W XL", "225/45 R17 94W", 0.225, 0.45, 17.0, 94, None, "W"),
        ("225/45r17 94w rf", "225/45 R17 94W", 0.225, 0.45, 17.0, 94, None, "W"),
    ],
)
def test_sizes_are_read(spec, text, width, ratio, rim_inch, li, li2, speed):
    size = parse_tire_size(spec)
    assert size.text == text
    assert (size.width, size.aspect_ratio) == (width, ratio)
    assert size.rim_diameter == pytest.approx(rim_inch * 0.0254, rel=1e-15)
    assert (size.load_index, size.dual_load_index, size.speed_symbol) == (li, li2, speed)
    assert size.section_height == pytest.approx(width * ratio, rel=1e-15)


def test_zr_alone_means_above_240_kmh_and_a_symbol_gives_its_speed():
    assert parse_tire_size("225/45 ZR17 94").max_speed_kmh == 240.0
    assert parse_tire_size(CAR).max_speed_kmh == 240.0  # V
    assert parse_tire_size(TRUCK).max_speed_kmh == 120.0  # L
    assert parse_tire_size("175/65 R14 82").max_speed_kmh is None


@pytest.mark.parametrize(
    ("symbol", "kmh"),
    [
        *[("L", 120), ("M", 130), ("N", 140), ("P", 150), ("Q", 160), ("R", 170)],
        *[("S", 180), ("T", 190), ("H", 210), ("V", 240), ("W", 270), ("Y", 300)],
    ],
)
def test_speed_symbols_are_the_standards(symbol, kmh):
    assert SPEED_SYMBOL_KMH[symbol] == kmh


@pytest.mark.parametrize(
    ("spec", "words"),
    [
        ("205/55", "is not a tire size"),
        ("abc", "is not a tire size"),
        ("", "is not a tire size"),
        ("205/55 R16 999Z", "load index 999 is not in the ETRTO table"),
        ("205/55 R16 91Z", "speed symbol 'Z'"),
        ("205/55 R16 91V extra", "is not a tire size"),
        ("205/55 R16 91V XL XL", "is not a tire size"),
        ("205/55 D16 91V", "only radial tires"),
        ("205/55 16 91V", "only radial tires"),
        ("5/55 R16 91V", "width 5 mm"),
        ("205/5 R16 91V", "aspect ratio 5 %"),
        ("205/55 R99 91V", "rim diameter 99 inch"),
        ("315/80 R22.5 156/999L", "load index 999"),
        ("2" * 200 + "/55 R16 91V", "is not a tire size"),
    ],
)
def test_bad_sizes_are_refused_naming_the_rule(spec, words):
    with pytest.raises(tm.ParameterError, match=words) as err:
        parse_tire_size(spec)
    assert err.value.field == "spec" and err.value.value == spec
    with pytest.raises(tm.ParameterError, match=words):
        tm.guess_tire(spec)


def test_a_size_that_is_not_a_str_is_refused():
    with pytest.raises(tm.ParameterError, match="must be a tire size"):
        parse_tire_size(205)


# -- the load index table ------------------------------------------------


@pytest.mark.parametrize(
    ("index", "kg"),
    [
        *[(0, 45), (1, 46.2), (19, 77.5), (50, 190), (82, 475), (91, 615), (94, 670)],
        *[(100, 800), (108, 1000), (121, 1450), (150, 3350), (156, 4000), (169, 5800)],
        *[(170, 6000), (188, 10000), (200, 14000)],
    ],
)
def test_load_index_table_holds_the_published_values(index, kg):
    assert LOAD_INDEX_KG[index] == kg


def test_load_index_table_rises_by_at_most_5_percent_a_step():
    steps = [b / a for a, b in itertools.pairwise(LOAD_INDEX_KG)]
    assert len(LOAD_INDEX_KG) == 201
    assert all(1.0 < q < 1.05 for q in steps)  # about 10**(1/90) = 1.026 per step


# -- the kind and the guess ----------------------------------------------


def test_kind_follows_the_designation():
    assert guess_kind(parse_tire_size(CAR)) == "car"
    assert guess_kind(parse_tire_size(TRUCK)) == "truck"  # two indices and a half-inch rim
    assert guess_kind(parse_tire_size("295/80 R22.5 152M")) == "truck"  # half-inch rim
    assert guess_kind(parse_tire_size("215/65 R16C 106T")) == "truck"  # light truck C
    assert guess_kind(parse_tire_size("275/40 R20 106Y")) == "car"
    assert tm.guess_tire(CAR, kind="truck").dFy0 == pytest.approx(5.948 * 615 * 9.81 / 2)


def test_car_guess_by_hand():
    tire = tm.guess_tire(CAR, mass=9.0)
    load = 615 * 9.81  # LI 91
    height = 0.205 * 0.55
    cz = load / (0.16 * height)
    assert tire.FzN == pytest.approx(load / 2, rel=1e-15)
    assert tire.r0 == pytest.approx(height + 8 * 0.0254, rel=1e-15)
    assert (tire.cz1, tire.cz2) == (pytest.approx(cz, rel=1e-15),) * 2
    assert tire.dz == pytest.approx(2 * 0.5 * math.sqrt(cz * 9.0), rel=1e-14)
    assert tire.dx == pytest.approx(0.5 * math.sqrt(0.9 * cz * 9.0), rel=1e-14)
    assert tire.FxM_2 == pytest.approx(1.072 * load, rel=1e-14)
    assert (tire.mu0, tire.mu, tire.Fz_cap) == (0.8, 0.8, pytest.approx(3.5 * load / 2))


def test_every_value_of_the_guess_is_assumed():
    tire = tm.guess_tire(CAR)
    given = {
        f.name
        for f in dataclasses.fields(TireParameters)
        if getattr(tire, f.name) is not None and "sign" in f.metadata
    }
    # mu follows mu0 and eps_v, eps_s are the model's smoothing, not tire data
    assert given - set(tire.assumed) == {"mu", "eps_v", "eps_s"}
    assert "engineer's guess from 205/55 R16 91V" in tire.source
    assert tire.name == CAR


def test_options_are_checked():
    with pytest.raises(tm.ParameterError, match="kind = 'bus'"):
        tm.guess_tire(CAR, kind="bus")
    with pytest.raises(tm.ParameterError, match="mass = 0"):
        tm.guess_tire(CAR, mass=0)
    with pytest.raises(tm.ParameterError, match="damping_ratio = nan"):
        tm.guess_tire(CAR, damping_ratio=float("nan"))
    with pytest.raises(tm.ParameterError, match="pressure_ratio = 3"):
        tm.guess_tire(CAR, pressure_ratio=3)
    with pytest.raises(tm.ParameterError, match="vN"):
        tm.guess_tire(CAR, vN=-1.0)


# Chrono's coefficient -> our field (the reference keeps Chrono's names).
CHRONO_FIELDS = {
    "pn": "FzN", "pn_max": "Fz_cap", "width": "width", "unloaded_radius": "r0",
    "mu_0": "mu0", "cz_1": "cz1", "cz_2": "cz2", "dz": "dz", "cx": "cx", "dx": "dx",
    "cy": "cy", "dy": "dy", "rrcoeff_pn": "fR", "rrcoeff_p2n": "fR_2",
    "rdynco_pn": "rD_weight", "rdynco_p2n": "rD_weight_2",
    "dfx0_pn": "dFx0", "fxm_pn": "FxM", "sxm_pn": "sxM", "fxs_pn": "FxS", "sxs_pn": "sxS",
    "dfx0_p2n": "dFx0_2", "fxm_p2n": "FxM_2", "sxm_p2n": "sxM_2", "fxs_p2n": "FxS_2",
    "sxs_p2n": "sxS_2",
    "dfy0_pn": "dFy0", "fym_pn": "FyM", "sym_pn": "syM", "fys_pn": "FyS", "sys_pn": "syS",
    "dfy0_p2n": "dFy0_2", "fym_p2n": "FyM_2", "sym_p2n": "syM_2", "fys_p2n": "FyS_2",
    "sys_p2n": "syS_2",
    "nto0_pn": "nL0", "synto0_pn": "sy0", "syntoE_pn": "syE",
    "nto0_p2n": "nL0_2", "synto0_p2n": "sy0_2", "syntoE_p2n": "syE_2",
}  # fmt: skip


@pytest.mark.parametrize(
    ("spec", "reference", "args", "options"),
    [
        (CAR, chrono.guess_pass_car_70, (615 * 9.81, 0.205, 0.55, 16 * 0.0254), {}),
        (
            "185/65 R15 88T",
            chrono.guess_pass_car_70,
            (560 * 9.81, 0.185, 0.65, 15 * 0.0254, 2.5e5, 2.2e5, 0.3),
            {"pressure_ratio": 2.2 / 2.5, "damping_ratio": 0.3},
        ),
        (TRUCK, chrono.guess_truck_80, (4000 * 9.81, 0.315, 0.80, 22.5 * 0.0254), {}),
    ],
)
def test_values_equal_chronos_guess(spec, reference, args, options):
    mass = 8.5
    expected = reference(*args, mass=mass)
    tire = tm.guess_tire(spec, mass=mass, **options)
    assert set(CHRONO_FIELDS) == set(expected)
    for key, name in CHRONO_FIELDS.items():
        assert getattr(tire, name) == pytest.approx(expected[key], rel=1e-12, abs=0), name


# -- the rules, the file and the hill ------------------------------------


@pytest.mark.parametrize("spec", [CAR, TRUCK, "155/80 R13 79T", "275/35 ZR20 102Y"])
def test_guessed_sets_pass_the_rules_and_survive_the_toml_file(spec, tmp_path):
    tire = tm.guess_tire(spec)
    # the rules, once more, on a copy made through the validating constructor
    assert dataclasses.replace(tire) == tire
    path = tmp_path / "guess.toml"
    write_toml(tire, path)
    assert tm.load_tire(path) == tire
    text = path.read_text()
    assert text.count("; assumed") == len(tire.assumed)
    assert "FzN = " in text and "[N] nominal wheel load; assumed" in text


def _hill(tire, car, scale):
    """The paper's hill with the torques scaled to the car and its wheel."""
    scenario = tm.hill_scenario(TD=932.8 * scale, TBmax=2000.0 * scale)
    result = tm.simulate(scenario, tire=tire, car=car)
    return result, tm.hill_summary(result, car, tire=tire)


@pytest.mark.parametrize("spec", [CAR, TRUCK])
def test_guessed_sets_stop_and_hold_the_car_on_the_papers_hill(spec):
    tire = tm.guess_tire(spec)
    car = tm.load_car("paper")
    scale = 1.0
    if spec == TRUCK:  # a heavier quarter car on the truck wheel, loads within the range
        scale = 5.0 * tire.r0 / car.r
        car = dataclasses.replace(car, m=5.0 * car.m, Theta=5.0 * car.Theta, r=tire.r0)
    Fz = car.m * car.g * math.cos(math.radians(15.0))
    lo, hi = tire.load_range
    assert lo <= Fz <= hi
    result, summary = _hill(tire, car, scale)
    assert result.success
    assert 4.505 < summary["stop_time_s"] < 10.0  # braking starts at 4.505 s
    # held: the tire force balances the downhill force at 90 s
    assert summary["hold_force_N_at_90s"] == pytest.approx(summary["downhill_force_N"], rel=1e-4)
    assert abs(summary["creep_velocity_mm_s"]) < 10.0


# -- the command line ----------------------------------------------------


def test_cli_prints_writes_and_the_file_loads(tmp_path, capsys):
    out = tmp_path / "car.toml"
    assert main(["tires", "--guess", CAR, "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)["guess"]
    assert (summary["spec"], summary["kind"], summary["load_index"]) == (CAR, "car", 91)
    assert (summary["max_load_kg"], summary["speed_symbol"], summary["max_speed_kmh"]) == (
        615.0,
        "V",
        240.0,
    )
    tire = tm.load_tire(out)
    assert tire == tm.guess_tire(CAR)
    assert summary["tire"]["FzN"] == tire.FzN
    header = out.read_text().splitlines()[:8]
    assert any("Every value is ASSUMED" in line for line in header)
    assert main(["tires", "--guess", TRUCK]) == 0
    text = capsys.readouterr().out
    assert "315/80 R22.5 156/150L" in text and "GuessTruck80Par" in text
    assert "FzN" in text and "19620" in text


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--guess", "205/55"], "--guess = '205/55': is not a tire size"),
        (["--guess", "abc"], "--guess = 'abc': is not a tire size"),
        (["--guess", "205/55 R16 999Z"], "--guess = '205/55 R16 999Z': load index 999"),
        (["--out", "x.toml"], "--out = 'x.toml': writes the set of --guess"),
        (["--guess", CAR, "--out", "x.txt"], "--out = 'x.txt': must end in .toml"),
    ],
)
def test_cli_refuses_bad_specs_in_one_line(argv, words, tmp_path, capsys, monkeypatch):
    # in this process (tests/integration/test_cli_errors.py runs user errors through
    # the console script, a second interpreter start per case)
    monkeypatch.chdir(tmp_path)
    assert main(["tires", *argv]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and words in lines[0], captured.err
    assert "Traceback" not in captured.err and captured.out == ""
    assert not (tmp_path / "x.toml").exists() and not (tmp_path / "x.txt").exists()
