"""Reading Project Chrono's TMeasy files, the native TOML format and load_tire."""

from __future__ import annotations

import json
import re
import warnings
from dataclasses import replace
from pathlib import Path

import json5
import pytest

import tmeasy_sym.params.sets
from tmeasy_sym.errors import ParameterError, ParameterFileError
from tmeasy_sym.model.characteristic import force
from tmeasy_sym.params.io_chrono import UnusedParameterWarning, read_chrono_json
from tmeasy_sym.params.io_toml import read_toml, tire_from_dict, tire_to_dict, write_toml
from tmeasy_sym.params.sets import paper_tire
from tmeasy_sym.params.tires import load_tire

DATA = Path(__file__).resolve().parents[1] / "data"
#: Hand-made file in Chrono's format (// comments, trailing commas), values of our own.
FIXTURE = DATA / "chrono_tmeasy_fixture.json"
BUILTIN_CHRONO = ("hmmwv", "hmmwv-converted", "suv-converted")
#: Chrono keys the model does not use (yet): the friction coefficient is left out of
#: the exact list, because its mapping to a model field is a separate change.
FRICTION = "Coefficient of Friction"


def read_quietly(path: Path, **options):
    return read_chrono_json(path, warn_unused=False, **options)


# -- Project Chrono's format, on the project's own fixture ------------------


def test_chrono_file_loads_and_reports_unused_keys() -> None:
    with pytest.warns(UnusedParameterWarning, match="Roundness of Cross Section") as record:
        result = read_chrono_json(FIXTURE)
    ours = [w for w in record if w.category is UnusedParameterWarning]
    assert len(ours) == 1
    message = str(ours[0].message)
    assert FIXTURE.name in message and "\n" not in message  # one line
    assert "warn_unused" not in message  # no advice meant for the API
    tire = result.tire
    assert tire.load_dependent and tire.has_axis("y")
    assert tire.vN == 0.05  # documented default: Chrono files carry no vN
    assert tire.repair == "none" and tire.shape == "cubic"
    assert FRICTION not in result.unused  # read as mu0
    assert (tire.mu0, tire.mu) == (0.8, 0.8)  # the fixture's "Coefficient of Friction": 0.8
    assert not any("Longitudinal/" in u or "Lateral/" in u for u in result.unused)
    assert "Template" not in result.unused and "Name" not in result.unused


def test_chrono_mapping_of_the_fixture() -> None:
    tire = read_quietly(FIXTURE).tire
    # values as typed in tests/data/chrono_tmeasy_fixture.json
    assert tire.name == "Fixture TMeasy Tire"
    assert (tire.FzN, tire.cx, tire.cy, tire.cz1, tire.cz2) == (
        8000.0,
        180000.0,
        160000.0,
        400000.0,
        420000.0,
    )
    assert (tire.dx, tire.dy, tire.dz, tire.r0, tire.width) == (3600, 3400, 3800, 0.45, 0.3)
    assert tire.rD_weight == 0.4
    assert (tire.dFx0, tire.dFx0_2, tire.FxM, tire.FxM_2) == (150000, 240000, 7500, 12800)
    assert (tire.FxS, tire.FxS_2, tire.sxM, tire.sxM_2, tire.sxS, tire.sxS_2) == (
        4600,
        8600,
        0.12,
        0.15,
        0.9,
        0.95,
    )
    assert (tire.dFy0, tire.dFy0_2, tire.FyM, tire.FyM_2) == (50000, 94000, 6600, 12500)
    assert (tire.FyS, tire.FyS_2, tire.syM, tire.syM_2, tire.syS, tire.syS_2) == (
        6000,
        11400,
        0.38,
        0.38,
        0.82,
        0.91,
    )
    # the moment, cap and radius-weight data (docs/model/moments.md), as typed in the file
    assert (tire.rD_weight, tire.rD_weight_2, tire.Fz_cap) == (0.4, 0.7, 28000.0)
    assert (tire.fR, tire.fR_2) == (0.01, 0.01)
    assert (tire.nL0, tire.nL0_2, tire.sy0, tire.sy0_2) == (0.17, 0.18, 0.2, 0.2)
    assert (tire.syE, tire.syE_2) == (0.6, 0.6)


def test_chrono_file_without_moment_data_reads_without_them(tmp_path: Path) -> None:
    data = fixture_data()
    del data["Rolling Resistance Coefficients"]
    del data["Parameters"]["Aligning"]
    del data["Parameters"]["Tire Load"]["Maximum Vertical Force [N]"]
    tire = read_quietly(write_json(tmp_path, data)).tire
    assert (tire.fR, tire.nL0, tire.sy0, tire.syE, tire.Fz_cap) == (None,) * 5


def test_chrono_unused_list_is_complete_and_in_file_order() -> None:
    unused = read_quietly(FIXTURE).unused
    assert tuple(u for u in unused if u != FRICTION) == (
        "Design/Mass [kg]",
        "Design/Inertia [kg.m2]",
        "Design/Rim Radius [m]",
        "Design/Roundness of Cross Section",
        "Visualization/Mesh Filename Left",
        "Visualization/Mesh Filename Right",
    )


def test_chrono_warning_can_be_silenced() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert read_chrono_json(FIXTURE, warn_unused=False).unused


def fixture_data() -> dict:
    return json5.loads(FIXTURE.read_text(encoding="utf-8"))


def write_json(tmp_path: Path, data: dict) -> Path:
    path = tmp_path / "tire.json"
    path.write_text(json.dumps(data, indent=2), encoding="utf-8")
    return path


def test_chrono_file_written_from_tire_parameters_reads_back(tmp_path: Path) -> None:
    """A Chrono file written by the test from a TireParameters gives that tire back."""
    # a Chrono file has no torsion values: the set's assumed c_psi, d_psi are left out
    tire = replace(load_tire("hmmwv"), c_psi=None, d_psi=None, assumed=())
    pair = lambda name: [getattr(tire, name), getattr(tire, f"{name}_2")]  # noqa: E731
    data = {
        "Name": "written",
        "Type": "Tire",
        "Template": "TMeasyTire",
        "Design": {"Unloaded Radius [m]": tire.r0, "Width [m]": tire.width},
        "Parameters": {
            "Tire Load": {
                "Nominal Vertical Force [N]": tire.FzN,
                "Maximum Vertical Force [N]": tire.Fz_cap,
            },
            "Tire Stiffness": {
                "Longitudinal [N/m]": tire.cx,
                "Lateral [N/m]": tire.cy,
                "Vertical [N/m]": [tire.cz1, tire.cz2],
            },
            "Tire Damping": {
                "Longitudinal [Ns/m]": tire.dx,
                "Lateral [Ns/m]": tire.dy,
                "Vertical [Ns/m]": tire.dz,
            },
            "Dynamic Radius Weighting Coefficients": pair("rD_weight"),
            "Longitudinal": {
                "Initial Slopes dFx/dsx [N]": pair("dFx0"),
                "Maximum Fx Load [N]": pair("FxM"),
                "Sliding Fx Load [N]": pair("FxS"),
                "Slip sx at Maximum Fx": pair("sxM"),
                "Slip sx where sliding begins": pair("sxS"),
            },
            "Lateral": {
                "Initial Slopes dFy/dsy [N]": pair("dFy0"),
                "Maximum Fy Load [N]": pair("FyM"),
                "Sliding Fy Load [N]": pair("FyS"),
                "Slip sy at Maximum Fy": pair("syM"),
                "Slip sy where sliding begins": pair("syS"),
            },
            "Aligning": {
                "Normalized Trail at Zero Slip sy": pair("nL0"),
                "Slip sy where Trail Changes Sign": pair("sy0"),
                "Slip sy where Trail Tends to Zero": pair("syE"),
            },
        },
        "Coefficient of Friction": tire.mu0,
        "Rolling Resistance Coefficients": pair("fR"),
    }
    read = read_quietly(write_json(tmp_path, data), name=tire.name, source=tire.source)
    assert read.tire == tire
    assert read.unused == ()


def test_chrono_unknown_keys_are_reported(tmp_path: Path) -> None:
    data = fixture_data()
    data["Parameters"]["Longitudinal"]["Relaxation Length [m]"] = 0.5
    data["New Section"] = {"a": 1, "b": [1, 2]}
    unused = read_quietly(write_json(tmp_path, data)).unused
    assert "Parameters/Longitudinal/Relaxation Length [m]" in unused
    assert "New Section/a" in unused and "New Section/b" in unused


def test_chrono_options_and_overrides() -> None:
    tire = read_quietly(FIXTURE, vN=0.01, shape="parabolic", Fz_max=20_000.0, name="h").tire
    assert (tire.vN, tire.shape, tire.Fz_max, tire.name) == (0.01, "parabolic", 20_000.0, "h")
    with pytest.raises(ParameterError, match="cx_override"):
        read_quietly(FIXTURE, cx_override=1.0)


def drop(data: dict, *keys: str) -> dict:
    node = data
    for key in keys[:-1]:
        node = node[key]
    del node[keys[-1]]
    return data


def put(data: dict, value: object, *keys: str) -> dict:
    node = data
    for key in keys[:-1]:
        node = node[key]
    node[keys[-1]] = value
    return data


BROKEN = [
    (
        lambda d: drop(d, "Parameters", "Longitudinal", "Maximum Fx Load [N]"),
        "Parameters/Longitudinal/Maximum Fx Load [N]: expected this key (it is required)",
    ),
    (lambda d: drop(d, "Parameters"), "Parameters/Tire Load/Nominal Vertical Force [N]: expected"),
    (lambda d: drop(d, "Design", "Width [m]"), "Design/Width [m]: expected this key"),
    (
        lambda d: put(d, "185004", "Parameters", "Tire Stiffness", "Longitudinal [N/m]"),
        "Parameters/Tire Stiffness/Longitudinal [N/m]: expected a number, got '185004'",
    ),
    (
        lambda d: put(d, [0.1, 0.2, 0.3], "Parameters", "Lateral", "Slip sy at Maximum Fy"),
        "Parameters/Lateral/Slip sy at Maximum Fy: expected a list of 2 numbers",
    ),
    (
        lambda d: put(d, 7575.0, "Parameters", "Longitudinal", "Maximum Fx Load [N]"),
        "Parameters/Longitudinal/Maximum Fx Load [N]: expected a list of 2 numbers",
    ),
    (
        lambda d: put(d, [0.1, "x"], "Parameters", "Longitudinal", "Slip sx at Maximum Fx"),
        "Parameters/Longitudinal/Slip sx at Maximum Fx[1]: expected a number, got 'x'",
    ),
    (lambda d: put(d, 3, "Parameters", "Tire Load"), "Parameters/Tire Load: expected a JSON"),
    (lambda d: put(d, "Pac02Tire", "Template"), "Template: expected 'TMeasyTire'"),
    (lambda d: drop(d, "Template"), "Template: expected this key"),
    (lambda d: put(d, "Wheel", "Type"), "Type: expected 'Tire'"),
]


@pytest.mark.parametrize(("edit", "expected"), BROKEN)
def test_broken_chrono_file_is_refused(tmp_path: Path, edit, expected: str) -> None:
    path = write_json(tmp_path, edit(fixture_data()))
    with pytest.raises(ParameterFileError, match=re.escape(f"{path}: {expected}")):
        read_chrono_json(path)


@pytest.mark.parametrize("text", ["{ not json", "[1, 2]"])
def test_non_json_or_non_object_is_refused(tmp_path: Path, text: str) -> None:
    path = tmp_path / "tire.json"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ParameterFileError, match=re.escape(str(path))):
        read_chrono_json(path)


def test_chrono_rule_violation_is_a_parameter_error(tmp_path: Path) -> None:
    data = put(fixture_data(), [0.95, 0.99], "Parameters", "Longitudinal", "Slip sx at Maximum Fx")
    # first load checked: FzN/4, where sM = 0.95 + 0.04*(0.25 - 1) = 0.92, sS = 0.8625
    rule = r"sxM = 0\.95: gives sM = 0\.92, must be < sxS = 0\.8625 \(at Fz = 2000 N\)"
    with pytest.raises(ParameterError, match=rule):
        read_quietly(write_json(tmp_path, data))


def test_chrono_repair_is_passed_through(tmp_path: Path) -> None:
    # dF0 = 100000 N < 2*FM/sM = 2*7500/0.12 = 125000 N at FzN: Chrono would
    # silently raise dF0; we refuse unless repair="chrono" is asked for.
    slopes = [100_000.0, 240000.0]
    data = put(fixture_data(), slopes, "Parameters", "Longitudinal", "Initial Slopes dFx/dsx [N]")
    path = write_json(tmp_path, data)
    with pytest.raises(ParameterError, match=r"dFx0 = 100000\.0: gives dF0 = .* must be >= 2\*"):
        read_quietly(path)
    tire = read_quietly(path, repair="chrono").tire
    assert (tire.repair, tire.dFx0) == ("chrono", 100_000.0)


# -- the built-in set "hmmwv" against Chrono's file -------------------------


def test_builtin_hmmwv_holds_the_values_of_chronos_file() -> None:
    # Typed in from Project Chrono's data/vehicle/hmmwv/tire/HMMWV_TMeasyTire.json.
    tire = load_tire("hmmwv")
    assert tire.name == "hmmwv"
    assert tire.source == (
        "Project Chrono (BSD-3-Clause), data/vehicle/hmmwv/tire/HMMWV_TMeasyTire.json"
    )
    assert (tire.FzN, tire.cx, tire.cy, tire.cz1, tire.cz2) == (
        8562.8266,
        185004.42,
        164448.37,
        411121.0,
        411121.0,
    )
    assert (tire.dx, tire.dy, tire.dz, tire.r0, tire.width) == (3700, 3488, 3900, 0.4699, 0.3175)
    assert tire.rD_weight == 0.375
    assert (tire.dFx0, tire.dFx0_2, tire.FxM, tire.FxM_2) == (
        151447.29,
        236412.79,
        7575.3614,
        12808.276,
    )
    assert (tire.FxS, tire.FxS_2, tire.sxM, tire.sxM_2, tire.sxS, tire.sxS_2) == (
        4657.9208,
        8625.3352,
        0.12,
        0.15,
        0.9,
        0.95,
    )
    assert (tire.dFy0, tire.dFy0_2, tire.FyM, tire.FyM_2) == (
        50931.693,
        94293.847,
        6615.0404,
        12509.947,
    )
    assert (tire.FyS, tire.FyS_2, tire.syM, tire.syM_2, tire.syS, tire.syS_2) == (
        6091.5092,
        11443.875,
        0.38786,
        0.38786,
        0.82534,
        0.91309,
    )
    assert (tire.vN, tire.shape, tire.repair) == (0.05, "cubic", "none")  # reader defaults


@pytest.mark.parametrize("name", BUILTIN_CHRONO)
def test_builtin_chrono_sets_load_by_name(name: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a built-in set loads without notes
        tire = load_tire(name)
    assert tire.name == name and tire.load_dependent and tire.has_axis("y")
    assert tire.source.startswith("Project Chrono (BSD-3-Clause), data/vehicle/")
    assert tire.source.endswith(".json")


def test_builtin_sets_ship_with_the_license_and_a_header() -> None:
    sets = Path(tmeasy_sym.params.sets.__file__).parent
    assert "Project Chrono" in (sets / "LICENSE-chrono").read_text(encoding="utf-8")
    for name in BUILTIN_CHRONO:
        text = (sets / f"{name}.toml").read_text(encoding="utf-8")
        assert text.startswith(f"# Built-in tire set '{name}'")
        assert "LICENSE-chrono" in text.split("[tire]")[0]


def test_hmmwv_longitudinal_load_dependence_by_hand() -> None:
    tire = load_tire("hmmwv")
    FzN = 8562.8266
    # Y(q) = q*(2*Y1 - Y2/2 - (Y1 - Y2/2)*q): Y(1) = Y1, Y(2) = Y2 and
    # Y(1.5) = 1.5*(0.5*Y1 + 0.25*Y2) = 0.75*Y1 + 0.375*Y2.
    # X(q) = X1 + (X2 - X1)*(q - 1): X(1.5) = (X1 + X2)/2.
    expected = {
        1.0: (151447.29, 7575.3614, 0.12, 4657.9208, 0.9),
        1.5: (
            113585.4675 + 88654.79625,  # dF0 = 0.75*151447.29 + 0.375*236412.79
            5681.52105 + 4803.1035,  # FM = 0.75*7575.3614 + 0.375*12808.276
            0.135,  # sM = (0.12 + 0.15)/2
            3493.4406 + 3234.5007,  # FS = 0.75*4657.9208 + 0.375*8625.3352
            0.925,  # sS = (0.9 + 0.95)/2
        ),
        2.0: (236412.79, 12808.276, 0.15, 8625.3352, 0.95),
    }
    for q, values in expected.items():
        assert tire.characteristic_at("x", q * FzN) == pytest.approx(values, rel=1e-12)


def cubic_reference(s: float, dF0: float, FM: float, sM: float, FS: float, sS: float) -> float:
    """docs/model/characteristic.md#cubic, written out independently of the package."""
    if s < 0:
        return -cubic_reference(-s, dF0, FM, sM, FS, sS)
    if s <= sM:
        sigma = s / sM
        return dF0 * s / (1 + sigma * (sigma + dF0 * sM / FM - 2))
    if s <= sS:
        tau = (s - sM) / (sS - sM)
        return FM - (FM - FS) * tau**2 * (3 - 2 * tau)
    return FS


@pytest.mark.parametrize("q", [1.0, 1.5, 2.0])
def test_hmmwv_steady_force_against_independent_formula(q: float) -> None:
    tire = load_tire("hmmwv")
    values = tire.characteristic_at("x", q * tire.FzN)
    sM, sS = values[2], values[4]
    for s in (0.0, 1e-4, 0.03, sM, 0.3, 0.6, sS, 1.5, -0.05, -0.5, -2.0):
        expected = cubic_reference(s, *values)
        assert float(force(s, *values)) == pytest.approx(expected, rel=1e-12, abs=1e-9)
    assert float(force(sM, *values)) == pytest.approx(values[1], rel=1e-12)  # F(sM) = FM
    assert float(force(5.0, *values)) == pytest.approx(values[3], rel=1e-12)  # sliding


# -- native TOML -----------------------------------------------------------


def assert_round_trip(tires, tmp_path: Path) -> None:
    for i, tire in enumerate(tires):
        path = tmp_path / f"tire{i}.toml"
        write_toml(tire, path)
        back = read_toml(path)
        assert back == tire
        assert [getattr(back, n) for n in back.field_names()] == [
            getattr(tire, n) for n in tire.field_names()
        ]
        assert tire_from_dict(tire_to_dict(tire)) == tire


def test_toml_round_trip_is_lossless(tmp_path: Path) -> None:
    extreme = replace(paper_tire(), vN=0.1 + 0.2, cx=1e6 / 3, dx=1.0000000000000002e7)
    assert_round_trip([paper_tire(), extreme, replace(paper_tire(), eps_s=5e-324)], tmp_path)


def test_toml_round_trip_of_chrono_tires_is_lossless(tmp_path: Path) -> None:
    tires = [load_tire(name) for name in BUILTIN_CHRONO]
    tires.append(read_quietly(FIXTURE, Fz_min=3000.0, shape="parabolic", repair="chrono").tire)
    assert_round_trip(tires, tmp_path)


def test_toml_layout(tmp_path: Path) -> None:
    path = tmp_path / "paper.toml"
    write_toml(paper_tire(), path)
    text = path.read_text(encoding="utf-8")
    assert 'format = "tmeasy-sym tire"' in text and "version = 1" in text and "[tire]" in text
    assert "cx = 180000.0  # [N/m]" in text
    table = tire_to_dict(paper_tire())
    assert "dFy0" not in table and "Fz_min" not in table  # None fields are left out
    assert list(table)[:3] == ["name", "source", "FzN"]


def toml_file(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "tire.toml"
    path.write_text(text, encoding="utf-8")
    return path


def paper_toml(tmp_path: Path) -> str:
    write_toml(paper_tire(), tmp_path / "paper.toml")
    return (tmp_path / "paper.toml").read_text(encoding="utf-8")


@pytest.mark.parametrize(
    ("edit", "expected"),
    [
        (lambda t: t + "mu_road = 0.8\n", "[tire] mu_road = 0.8: unknown key"),
        (lambda t: "comment = 'x'\n" + t, "comment = 'x': unknown top-level key"),
        (lambda t: t.replace('"tmeasy-sym tire"', '"tire"'), "format = 'tire': expected"),
        (lambda t: t.replace("version = 1", "version = 2"), "version = 2: expected 1"),
        (lambda t: t.replace("version = 1", "version = true"), "version = True: expected 1"),
        (lambda t: t.split("[tire]")[0], "tire = None: expected a [tire] table"),
        (lambda t: t.replace('name = "paper"', "name = 3"), "[tire] name = 3: expected a string"),
        (lambda t: t + "cx = 1.0\n", "not a valid TOML file"),
    ],
)
def test_bad_toml_is_refused(tmp_path: Path, edit, expected: str) -> None:
    path = toml_file(tmp_path, edit(paper_toml(tmp_path)))
    with pytest.raises(ParameterFileError, match=re.escape(f"{path}: {expected}")):
        read_toml(path)


def test_toml_integers_and_rule_violations(tmp_path: Path) -> None:
    text = paper_toml(tmp_path).replace("cx = 180000.0", "cx = 180000")
    tire = read_toml(toml_file(tmp_path, text))
    assert tire == paper_tire() and isinstance(tire.cx, float)
    text = paper_toml(tmp_path).replace("cx = 180000.0", "cx = -1.0")
    with pytest.raises(ParameterError, match=r"cx = -1\.0: must be > 0"):
        read_toml(toml_file(tmp_path, text))
    with pytest.raises(ParameterFileError, match=r"<dict>: \[tire\] mu_road = 0\.8: unknown key"):
        tire_from_dict({**tire_to_dict(paper_tire()), "mu_road": 0.8})


# -- load_tire ---------------------------------------------------------------


def test_load_tire(tmp_path: Path) -> None:
    assert load_tire("paper") == paper_tire()
    with pytest.warns(UnusedParameterWarning):
        chrono = load_tire(FIXTURE)
    assert chrono == read_quietly(FIXTURE).tire
    write_toml(chrono, tmp_path / "fixture.toml")
    assert load_tire(str(tmp_path / "fixture.toml")) == chrono
    names = r"\(paper, hmmwv, hmmwv-converted, suv-converted\)"
    with pytest.raises(ParameterFileError, match=rf"'?nonsense'?: not a built-in tire {names}"):
        load_tire("nonsense")
    with pytest.raises(ParameterFileError, match="not a built-in tire"):
        load_tire(tmp_path / "tire.tir")


def binary_file(folder: Path, name: str) -> Path:
    path = folder / name
    path.write_bytes(b"\x89PNG\r\n\x1a\n\xff\x00")  # a PNG header: not UTF-8 text
    return path


def folder(parent: Path, name: str) -> Path:
    (parent / name).mkdir()
    return parent / name


@pytest.mark.parametrize(
    ("make", "words"),
    [
        (lambda tmp: tmp / "missing.json", "missing.json: tire file not found"),
        (lambda tmp: tmp / "missing.toml", "missing.toml: tire file not found"),
        (lambda tmp: folder(tmp, "dir.json"), "dir.json: is a folder, not a tire file"),
        (lambda tmp: binary_file(tmp, "bin.toml"), "not a text tire file (byte 0 is not UTF-8)"),
        (lambda tmp: binary_file(tmp, "bin.json"), "not a text tire file (byte 0 is not UTF-8)"),
    ],
)
def test_unreadable_tire_files_are_one_line_errors(tmp_path: Path, make, words: str) -> None:
    path = make(tmp_path)
    with pytest.raises(ParameterFileError, match=re.escape(words)) as info:
        load_tire(path)
    assert "\n" not in str(info.value) and str(path) in str(info.value)
