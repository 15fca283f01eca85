"""The Magic Formula model against an independent float transcription, on the four
shipped .tir files of Project Chrono (tests/tir_reference.py)."""

from __future__ import annotations

import itertools

import casadi as ca
import numpy as np
import pytest

from tests import tir_reference as ref
from tests.conftest import central_difference_jacobian
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.model.magic_formula import mf_forces, mf_function
from tmeasy_sym.notes import notes_to
from tmeasy_sym.params.io_tir import parse_tir, read_tir, tir_path

FILES = (
    "HMMWV_Pac02Tire.tir",
    "335_65R22_5_G275MSA_40psi.tir",
    "mf_185_80R14.tir",
    "Sedan_Pac02Tire.tir",
)
QUANTITIES = ("Fx", "Fy", "Mz")


def _quiet_read(name):
    lines = []
    with notes_to(lines.append):
        tir = read_tir(tir_path(name))
    return tir, lines


def grid(tir):
    """kappa, alpha, Fz, gamma over the file's ranges: 9 x 9 x 4 x 4 points."""
    kappa = np.linspace(*tir.range("LONG_SLIP_RANGE", "KPUMIN", "KPUMAX"), 9)
    alpha = np.linspace(*tir.range("SLIP_ANGLE_RANGE", "ALPMIN", "ALPMAX"), 9)
    low, high = tir.range("VERTICAL_FORCE_RANGE", "FZMIN", "FZMAX")
    nominal = tir.value("VERTICAL", "FNOMIN")
    loads = np.clip(np.array([0.5, 0.9, 1.3, 2.0]) * nominal, low, high)
    cmin, cmax = tir.range("INCLINATION_ANGLE_RANGE", "CAMMIN", "CAMMAX")
    gamma = np.array([cmin, 0.37 * cmin, 0.0, cmax])
    return np.array(list(itertools.product(kappa, alpha, loads, gamma)))


def worst_relative(name, combined):
    """Per quantity: max |model - reference| / max |reference| over the grid."""
    tir, _ = _quiet_read(name)
    coefficients = ref.load(tir_path(name))
    points = grid(tir)
    F = mf_function(tir, combined=combined).map(len(points))
    model = np.vstack([np.asarray(v).ravel() for v in F(*points.T)]).T
    expected = np.array(
        [ref.forces(coefficients, *map(float, p), combined=combined) for p in points]
    )
    scale = np.max(np.abs(expected), axis=0)
    worst = np.max(np.abs(model - expected), axis=0) / scale
    return dict(zip(QUANTITIES, worst, strict=True)), expected


@pytest.mark.parametrize("combined", [True, False], ids=["combined", "pure"])
@pytest.mark.parametrize("name", FILES)
def test_model_equals_the_transcription(name, combined):
    worst, expected = worst_relative(name, combined)
    for quantity, value in worst.items():
        assert value < 1e-9, (name, quantity, value)
    # The grid reaches the saturated part of both curves: not a test of zeros.
    assert np.max(np.abs(expected[:, 0])) > 0.5 * np.max(expected[:, 0])
    assert np.ptp(expected[:, 1]) > 0


@pytest.mark.parametrize("name", FILES)
def test_floats_and_mx_give_the_same_numbers(name):
    tir, _ = _quiet_read(name)
    p = ref.load(tir_path(name))
    point = (-0.07, 0.04, 1.1 * tir.value("VERTICAL", "FNOMIN"), 0.02)
    floats = mf_forces(tir, *point)
    assert all(isinstance(v, float) for v in floats)
    np.testing.assert_allclose(floats, ref.forces(p, *point), rtol=1e-12)
    symbols = [ca.MX.sym(n) for n in "kaFg"]
    F = ca.Function("f", symbols, list(mf_forces(tir, *symbols)))
    np.testing.assert_allclose([float(v) for v in F(*point)], floats, rtol=1e-12)


@pytest.mark.parametrize("name", FILES)
def test_pure_slip_signs(name):
    tir, _ = _quiet_read(name)
    p = ref.load(tir_path(name))
    Fz = p["FNOMIN"] * p.get("LFZO", 1.0)  # the scaled nominal load: dfz = 0
    F = mf_function(tir)
    peak = max(abs(float(F(k, 0, Fz, 0)[0])) for k in np.linspace(-0.8, 0.0, 41))
    # At zero slip Fx is only the shifts' share, small against the peak.
    assert abs(float(F(0, 0, Fz, 0)[0])) < 0.05 * peak
    # At kappa = -SHx it is SVx exactly.
    shx = p.get("PHX1", 0.0) * p.get("LHX", 1.0)
    svx = Fz * p.get("PVX1", 0.0) * p.get("LVX", 1.0) * p.get("LMUX", 1.0)
    assert float(F(-shx, 0, Fz, 0)[0]) == pytest.approx(svx, abs=1e-9 * peak)
    for kappa in (0.03, 0.1, 0.3):
        if kappa <= tir.value("LONG_SLIP_RANGE", "KPUMAX"):
            assert float(F(kappa, 0, Fz, 0)[0]) > 0
        assert float(F(-kappa, 0, Fz, 0)[0]) < 0
    # Fy opposes the slip angle alpha = atan(vy/|vx|) (these files: PKY1 < 0).
    for alpha in (0.05, 0.1, 0.2):
        assert float(F(0, alpha, Fz, 0)[1]) < 0 < float(F(0, -alpha, Fz, 0)[1])


@pytest.mark.parametrize("name", FILES)
def test_derivatives_finite_at_zero_slip_and_match_differences(name):
    tir, _ = _quiet_read(name)
    Fz = tir.value("VERTICAL", "FNOMIN")
    x = ca.SX.sym("x", 4)
    F = mf_function(tir)
    y = ca.vertcat(*F(x[0], x[1], x[2], x[3]))
    J = ca.Function("J", [x], [ca.jacobian(y, x)])
    # alpha = -SHt: the equivalent slip angle of the trail is exactly 0 at kappa = 0.
    c = ref.load(tir_path(name))
    Fz0 = c["FNOMIN"] * c.get("LFZO", 1.0)
    alpha_t0 = -(c.get("QHZ1", 0.0) + c.get("QHZ2", 0.0) * (Fz - Fz0) / Fz0)
    points = (
        [0, 0, Fz, 0],
        [0.1, 0, Fz, 0],
        [0, 0.1, Fz, 0],
        [0, 0, Fz, 0.05],
        [0, alpha_t0, Fz, 0],
    )
    for point in points:
        assert np.all(np.isfinite(np.asarray(J(point)))), point
    value = ca.Function("y", [x], [y])
    rng = np.random.default_rng(28)
    for _ in range(3):
        point = np.array(
            [rng.uniform(-0.3, -0.01), rng.uniform(0.01, 0.15), Fz * rng.uniform(0.8, 1.2), 0.03]
        )
        numeric = central_difference_jacobian(
            lambda z: np.asarray(value(z)).ravel(), point, np.array([1e-5, 1e-5, 1e-2, 1e-5])
        )
        exact = np.asarray(J(point))
        scale = np.max(np.abs(exact), axis=1, keepdims=True)
        assert np.max(np.abs(exact - numeric) / scale) < 1e-5


def test_pressure_terms():
    text = tir_path("HMMWV_Pac02Tire.tir").read_text(encoding="utf-8")
    tir = parse_tir(text, name="hmmwv")
    base = mf_forces(tir, 0.05, 0.05, 30000.0, 0.0)
    # The file's pressure terms are all zero: the pressure changes nothing.
    assert mf_forces(tir, 0.05, 0.05, 30000.0, 0.0, pressure=9.6e5) == pytest.approx(base)
    changed = text.replace("PPX1                       = 0.0", "PPX1                       = 0.4")
    changed = changed.replace(
        "PPY3                       = 0.0", "PPY3                       = -0.3"
    )
    assert changed != text
    tir = parse_tir(changed, name="hmmwv-p")
    p = ref.numbers(changed)
    point = (0.05, 0.05, 30000.0, 0.01)
    np.testing.assert_allclose(
        mf_forces(tir, *point, pressure=9.6e5), ref.forces(p, *point, dpi=0.2), rtol=1e-12
    )
    assert mf_forces(tir, *point, pressure=9.6e5)[0] != pytest.approx(mf_forces(tir, *point)[0])
    sedan, _ = _quiet_read("Sedan_Pac02Tire.tir")
    with pytest.raises(ParameterError, match="no pressure terms"):
        mf_forces(sedan, 0.0, 0.0, 4000.0, 0.0, pressure=2.2e5)
    with pytest.raises(ParameterError, match=r"Fz = 0\.0: the wheel load"):
        mf_forces(sedan, 0.0, 0.0, 0.0, 0.0)


def test_unused_keys_are_one_note():
    tir, lines = _quiet_read("Sedan_Pac02Tire.tir")
    assert len(lines) == 1
    assert "[MODEL] USE_MODE" in lines[0] and "[SHAPE] (table)" in lines[0]
    assert "[LONGITUDINAL_COEFFICIENTS] PCX1" not in lines[0]
    assert len(tir.unused) == int(lines[0].split(": ")[1].split()[0])


def test_reader_reads_the_format():
    tir, _ = _quiet_read("mf_185_80R14.tir")
    assert tir.format == "PAC2002"
    assert tir.value("VERTICAL", "VERTICAL_STIFFNESS") == 1.75e5
    assert tir.sections["UNITS"]["LENGTH"] == "meter"
    assert tir.tables["SHAPE"][3] == (0.9, 1.0)
    goodyear, _ = _quiet_read("335_65R22_5_G275MSA_40psi.tir")
    assert goodyear.format == "MF_05" and goodyear.value("MODEL", "FITTYP") == 5
    assert goodyear.value("LONGITUDINAL_COEFFICIENTS", "PVX1") == 0.0  # written -0.0000e+000
    text = "[MODEL]\nproperty_file_format = 'PAC2002' $ inline\n" + _REST
    assert parse_tir(text).value("LATERAL_COEFFICIENTS", "PKY1") == -10.0


_REST = """[DIMENSION]
UNLOADED_RADIUS = 0.3
[VERTICAL]
FNOMIN = 4000   ! nominal load
[LONGITUDINAL_COEFFICIENTS]
PCX1 = 1.6
PDX1 = 1.1
PKX1 = 20
[LATERAL_COEFFICIENTS]
PCY1 = 1.3
PDY1 = 0.9
PKY1 = -10
PKY2 = 1.5
[ALIGNING_COEFFICIENTS]
QBZ1 = 9
QCZ1 = 1.1
QDZ1 = 0.1
"""
_GOOD = "[MODEL]\nPROPERTY_FILE_FORMAT = 'PAC2002'\n" + _REST


@pytest.mark.parametrize(
    ("old", "new", "names"),
    [
        ("[LATERAL_COEFFICIENTS]\n", "", r"\[LATERAL_COEFFICIENTS\]"),
        ("PKX1 = 20\n", "", r"\[LONGITUDINAL_COEFFICIENTS\] PKX1"),
        ("PDX1 = 1.1", "PDX1 = nan", r"\[LONGITUDINAL_COEFFICIENTS\] PDX1 = 'nan'"),
        ("PDX1 = 1.1", "PDX1 = 1e999", r"\[LONGITUDINAL_COEFFICIENTS\] PDX1 = '1e999'"),
        ("PDX1 = 1.1", "PDX1 = 1.1.2", r"\[LONGITUDINAL_COEFFICIENTS\] PDX1 = '1.1.2'"),
        ("PDX1 = 1.1", "PDX1 = 'high'", r"\[LONGITUDINAL_COEFFICIENTS\] PDX1 = 'high'"),
        ("PDX1 = 1.1", "PDX1 = 1.1\npdx1 = 1.2", r"\[LONGITUDINAL_COEFFICIENTS\] PDX1 .*twice"),
        ("PDX1 = 1.1", "PDX1 1.1", r"\[LONGITUDINAL_COEFFICIENTS\] line 9"),
        ("FNOMIN = 4000", "FNOMIN = -4000", r"\[VERTICAL\] FNOMIN = -4000.0: must be > 0"),
        ("'PAC2002'", "'MF_61'", r"\[MODEL\] PROPERTY_FILE_FORMAT = 'MF_61'"),
        ("[DIMENSION]", "[UNITS]\nANGLE = 'degree'\n[DIMENSION]", r"\[UNITS\] ANGLE = 'degree'"),
        ("[MODEL]\n", "", "before the first"),
    ],
)
def test_reader_errors_name_section_and_key(old, new, names):
    assert old in _GOOD
    parse_tir(_GOOD)  # the unchanged text is read
    with pytest.raises(ParameterError, match=names):
        parse_tir(_GOOD.replace(old, new, 1))


def test_reader_refuses_binary_and_huge_files(tmp_path):
    from tmeasy_sym.errors import ParameterFileError

    binary = tmp_path / "binary.tir"
    binary.write_bytes(b"[MODEL]\n\xff\xfe\x00\x01")
    with pytest.raises(ParameterFileError, match="not a text"):
        read_tir(binary)
    nul = tmp_path / "nul.tir"
    nul.write_bytes(_GOOD.encode() + b"\x00\x00")
    with pytest.raises(ParameterError, match="line 20"):
        read_tir(nul)
    huge = tmp_path / "huge.tir"
    with open(huge, "wb") as handle:
        handle.truncate(10 * 1024 * 1024 + 1)
    with pytest.raises(ParameterFileError, match="limit"):
        read_tir(huge)


def test_public_face():
    import tmeasy_sym as tm

    assert tm.read_tir is read_tir and tm.mf_forces is mf_forces and tm.mf_function is mf_function
    F = tm.mf_function(_quiet_read("mf_185_80R14.tir")[0])
    assert F.name_in() == ["kappa", "alpha", "Fz", "gamma"] and F.name_out() == ["Fx", "Fy", "Mz"]


def test_mutated_files_are_read_or_refused_in_one_line():
    """Random damage to a real file: read, or a one-line ParameterError; nothing else."""
    lines = tir_path("Sedan_Pac02Tire.tir").read_text(encoding="utf-8").splitlines()
    rng = np.random.default_rng(28)
    damage = (
        "",
        "= 1",
        "[",
        "PCX1 = 2",
        "KEY = 'open",
        "1 2 3",
        "X = 1e+",
        "\t",
        "= =",
        "[UNITS]",
    )
    refused = 0
    for _ in range(300):
        text = list(lines)
        i = int(rng.integers(len(text)))
        how = int(rng.integers(3))
        piece = damage[int(rng.integers(len(damage)))]
        if how == 0:
            text[i] = piece
        elif how == 1:
            text.insert(i, piece)
        else:
            text[i] = text[i][: int(rng.integers(len(text[i]) + 1))]
        try:
            parse_tir("\n".join(text), name="damaged")
        except ParameterError as err:
            refused += 1
            assert "\n" not in str(err) and str(err).startswith("damaged")
    assert 0 < refused < 300
