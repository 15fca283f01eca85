"""tmeasy fit / tmeasy_sym.fit.fit_tire: TMeasy parameters fitted by IPOPT (docs/model/fit.md)."""

from __future__ import annotations

import json
import re
import shutil

import numpy as np
import pytest

import tmeasy_sym as tm
from tmeasy_sym.cli.main import main
from tmeasy_sym.fit import fit_tire
from tmeasy_sym.params.io_tir import tir_path
from tmeasy_sym.params.parameters import TireParameters

HMMWV = tir_path("HMMWV_Pac02Tire.tir")
SEDAN = tir_path("Sedan_Pac02Tire.tir")
G275 = tir_path("335_65R22_5_G275MSA_40psi.tir")
CHARACTERISTIC = [
    n + s for axis in "xy" for s in ("", "_2") for n in TireParameters.characteristic_names(axis)
]


@pytest.fixture(scope="module")
def hmmwv_fit(tmp_path_factory):
    """One CLI fit of the HMMWV file: (JSON summary, path of the TOML)."""
    out = tmp_path_factory.mktemp("fit") / "hmmwv-fit.toml"
    capture = tmp_path_factory.mktemp("fit") / "stdout.json"
    import contextlib
    import io

    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        status = main(
            ["fit", "--tir", str(HMMWV), "--tire", "hmmwv", "--out", str(out), "--json", "--quiet"]
        )
    capture.write_text(buffer.getvalue())
    assert status == 0
    return json.loads(buffer.getvalue()), out


def test_hmmwv_fit_errors_stay_within_the_achieved_bounds(hmmwv_fit):
    """Regression bounds of what the fit reaches on the HMMWV file (the issue's 3 % for pure
    Fx is not reached: the Magic Formula is about odd in kappa, TMeasy is odd in
    sx = kappa/(1+kappa); docs/model/fit.md#limits)."""
    summary, _ = hmmwv_fit
    rms = summary["rms_percent_of_peak"]
    assert set(rms) == {"Fx", "Fy", "Mz"}
    assert len(rms["Fx"]["pure"]) == 4  # the four loads 0.5, 1, 1.5, 2 x FNOMIN*LFZO
    assert max(rms["Fx"]["pure"].values()) < 8.0
    assert max(rms["Fy"]["pure"].values()) < 6.0
    assert max(rms["Fx"]["combined"].values()) < 8.0
    assert max(rms["Fy"]["combined"].values()) < 7.0
    assert max(rms["Mz"]["pure"].values()) < 35.0
    for q, kinds in summary["max_percent_of_peak"].items():
        for kind, loads in kinds.items():
            for Fz, worst in loads.items():
                assert worst >= rms[q][kind][Fz]
    assert summary["iterations"] < 1000 and summary["solve_time_s"] > 0
    assert {"version", "wall_time_s", "parameters", "unidentifiable", "correlated_pairs"} <= set(
        summary
    )
    # the keys every --json has (tests/integration/test_cli_json.py leaves them to this test)
    assert summary["version"] == tm.__version__ and 0 < summary["wall_time_s"] < 600
    # the file's slip range beyond the sampled one is reported (KPUMIN..KPUMAX = -1.5..1.5)
    notes = summary["notes"]
    assert any(n.startswith("kappa < -0.9 left out (KPUMIN = -1.5)") for n in notes), notes
    assert any(n.startswith("kappa > 1 left out (KPUMAX = 1.5)") for n in notes), notes


def test_the_fitted_toml_loads_and_keeps_the_rules(hmmwv_fit):
    summary, out = hmmwv_fit
    tire = tm.load_tire(out)
    assert "HMMWV_Pac02Tire.tir" in tire.source and "HMMWV_Pac02Tire.tir" in out.read_text()
    for name, entry in summary["parameters"].items():
        assert getattr(tire, name) == pytest.approx(entry["value"], rel=1e-12)
    lo, hi = tire.load_range
    for Fz in np.linspace(lo, hi, 13):
        for axis in "xy":
            dF0, FM, sM, FS, sS = tire.characteristic_at(axis, Fz, repaired=False)
            assert dF0 * sM >= 2 * FM and FS <= FM and sM < sS
    assert tire.r0 == 0.4699 and tire.cz1 == 1e6  # the file's radius and vertical stiffness
    assert set(tire.assumed) == {"cx", "cy", "dx", "dy", "vN"}


def _tmeasy_csv(tire, path, *, lateral=True):
    """Rows of the steady-state forces of ``tire`` at the physical slips, 4 loads."""
    rows = ["sx,sy,Fz,Fx,Fy"]
    slips = np.concatenate([-np.geomspace(1.5, 0.005, 16), np.geomspace(0.005, 1.5, 16)])
    for q in (0.5, 1.0, 1.5, 2.0):
        Fz = q * tire.FzN
        pairs = [(s, 0.0) for s in slips]
        if lateral:
            pairs += [(0.0, s) for s in slips]
            pairs += [(a, b) for a in (-0.2, -0.05, 0.1, 0.3) for b in (-0.3, -0.08, 0.04, 0.2)]
        sx, sy = np.array(pairs).T
        Fx, Fy = tm.steady_forces(sx, sy, np.full(sx.size, Fz), tire=tire)  # physical slips
        rows += [
            ",".join(repr(float(v)) for v in r)
            for r in zip(sx, sy, np.full(sx.size, Fz), Fx, Fy, strict=True)
        ]
    path.write_text("\n".join(rows) + "\n")
    return path


def test_a_csv_of_a_known_tmeasy_set_is_recovered(tmp_path):
    known = tm.load_tire("hmmwv")
    result = fit_tire(_tmeasy_csv(known, tmp_path / "hmmwv.csv"), base="hmmwv")
    assert result.tire.FzN == pytest.approx(known.FzN)
    for name in CHARACTERISTIC:
        assert getattr(result.tire, name) == pytest.approx(getattr(known, name), rel=0.02), name
    for kinds in result.rms_percent_of_peak.values():
        for loads in kinds.values():
            assert max(loads.values()) < 0.2


def test_pure_longitudinal_data_leave_the_lateral_values_unidentifiable(tmp_path):
    known = tm.load_tire("hmmwv")
    result = fit_tire(_tmeasy_csv(known, tmp_path / "x.csv", lateral=False), base="hmmwv")
    lateral = {n for n in CHARACTERISTIC if "y" in n}
    assert lateral <= set(result.unidentifiable)
    assert not {"FxM", "FxM_2"} & set(result.unidentifiable)
    assert result.parameters["FxM"]["stderr"] is not None
    assert result.parameters["FyM"]["stderr"] is None


def _one_line(capsys, argv):
    status = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    return status, err


@pytest.mark.parametrize(
    ("edit", "extra", "words"),
    [
        (
            lambda t: "\n".join(l for l in t.splitlines() if "[LATERAL_COEFFICIENTS]" not in l),
            [],
            "[LATERAL_COEFFICIENTS]",
        ),
        (lambda t: re.sub(r"(?m)^PDX1 .*$", "PDX1 = nan", t), [], "PDX1"),
        (
            lambda t: re.sub(
                r"(?m)^PROPERTY_FILE_FORMAT .*$", "PROPERTY_FILE_FORMAT = 'MF_99'", t
            ),
            [],
            "PROPERTY_FILE_FORMAT",
        ),
        (lambda t: t.replace("[VERTICAL]\n", "[VERTICAL]\nthis is no key\n", 1), [], "[VERTICAL]"),
        (lambda t: t, ["--loads", "0.5,4"], "--loads"),
        (lambda t: t, ["--loads", "0.5,x"], "--loads"),
        (lambda t: t, ["--camber-deg", "nan"], "--camber-deg"),
    ],
)
def test_bad_input_exits_2_with_one_line_naming_the_key(capsys, tmp_path, edit, extra, words):
    tir = tmp_path / "bad.tir"
    tir.write_text(edit(HMMWV.read_text()))
    out = tmp_path / "out.toml"
    status, err = _one_line(capsys, ["fit", "--tir", str(tir), "--out", str(out), *extra])
    assert status == 2 and len(err) == 1 and words in err[0], err
    assert not out.exists()


def test_a_csv_with_a_missing_column_exits_2(capsys, tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("sx,Fz,Fx\n0.1,1000,50\n")
    status, err = _one_line(capsys, ["fit", "--csv", str(bad), "--out", str(tmp_path / "o.toml")])
    assert status == 2 and len(err) == 1 and "column sy" in err[0]


def test_the_tir_file_is_not_touched(tmp_path, capsys):
    tir = tmp_path / "h.tir"
    shutil.copy(HMMWV, tir)
    status, err = _one_line(capsys, ["fit", "--tir", str(tir), "--out", str(tir)])
    assert status == 2 and len(err) == 1 and "input" in err[0], err
    assert tir.read_bytes() == HMMWV.read_bytes()


def test_the_sedan_file_converges_without_combined_rows():
    """The Sedan file has no combined-slip coefficients (RBX1, RBY1): its combined forces are
    the pure ones, which drove sxS onto sxM and IPOPT to its iteration limit; they are left
    out and reported, and both stages converge."""
    result = fit_tire(SEDAN)
    assert set(result.solver_status.values()) <= {"Solve_Succeeded", "Solved_To_Acceptable_Level"}
    assert "combined" not in result.data.kind
    assert any("RBX1, RBY1" in n for n in result.notes)
    for q in ("Fx", "Fy"):
        assert max(result.rms_percent_of_peak[q]["pure"].values()) < 6.0


def test_a_file_without_rby1_gives_combined_fx_but_not_fy():
    from tmeasy_sym.fit.data import tir_data
    from tmeasy_sym.params.io_tir import read_tir

    data = tir_data(read_tir(G275))
    combined = data.kind == "combined"
    assert combined.any() and np.isfinite(data.values["Fx"][combined]).all()
    assert np.isnan(data.values["Fy"][combined]).all()
    assert np.isnan(data.values["Mz"][combined]).all()
    assert any("RBY1" in n and "Fy, Mz" in n for n in data.notes)


def _line(x0: float = 0.0):
    """y = a + b x on 21 points of [x0, x0 + 1]: J, residuals, and the free and held
    (b fixed) variances of a and b."""
    x = np.linspace(x0, x0 + 1.0, 21)
    J = np.column_stack([np.ones_like(x), x])
    r = np.where(np.arange(x.size) % 2, 0.1, -0.1)
    s2 = r @ r / (x.size - 2)
    free = s2 * np.linalg.inv(J.T @ J)
    return x, J, r, s2, free


#: The variance a value keeps of its free one above the held one, with the truth on a
#: bound: half the draws are cut off there (E[max(0, Z)^2] - E[max(0, Z)]^2).
CUT = 0.5 - 1.0 / (2.0 * np.pi)


def test_a_binding_rule_is_an_equality_of_the_standard_errors():
    """With the rule a = b binding, both get the error of their sum."""
    from tmeasy_sym.fit.stats import identification

    x, J, r, _, _ = _line()
    s2 = r @ r / (x.size - 1)
    tied = identification(["a", "b"], r, J, [1.0, 1.0], 1e-6, 0.95, active=[[1.0, -1.0]])
    expected = np.sqrt(s2 / np.sum((1 + x) ** 2))
    assert tied.stderr["a"] == pytest.approx(expected) and tied.stderr["b"] == pytest.approx(
        expected
    )


def test_a_value_on_its_bound_has_the_spread_of_an_estimate_cut_off_there():
    """b at its lower bound: half the free estimates of b fall below it and are set on
    it, with a at its one-parameter optimum; the closed form of that spread."""
    from tmeasy_sym.fit.stats import identification

    x, J, r, s2, free = _line()
    at = identification(
        ["a", "b"], r, J, [1.0, 1.0], 1e-6, 0.95, lower=[-0.5, 0.0], upper=[19.0, 19.0]
    )
    held_a = s2 / x.size
    assert at.stderr["b"] == pytest.approx(np.sqrt(CUT * free[1, 1]), rel=0.02)
    assert at.stderr["a"] == pytest.approx(np.sqrt(held_a + CUT * (free[0, 0] - held_a)), rel=0.02)
    far = identification(  # b ten errors from its bound: the normal errors, exactly
        ["a", "b"], r, J, [1.0, 1.0], 1e-6, 0.95, lower=[-0.5, -10 * np.sqrt(free[1, 1])]
    )
    assert far.stderr == pytest.approx({"a": np.sqrt(free[0, 0]), "b": np.sqrt(free[1, 1])})


def test_the_cut_off_spread_is_that_of_bounded_least_squares_refits():
    """An independent check: fit y = a + b x with b >= 0 to 4000 noisy copies of the
    line a = 1, b = 0 (the bound binding), in closed form; the spread of a and b is the
    one identification gives at the bound, within 5 %."""
    from tmeasy_sym.fit.stats import identification

    x, J, _, _, _ = _line()
    rng = np.random.default_rng(3)
    sigma = 0.1
    y = 1.0 + sigma * rng.standard_normal((4000, x.size))
    b = np.maximum(
        ((x - x.mean()) @ (y - y.mean(axis=1, keepdims=True)).T) / np.sum((x - x.mean()) ** 2), 0.0
    )
    a = y.mean(axis=1) - b * x.mean()
    r = sigma * np.sqrt((x.size - 2) / x.size) * np.where(np.arange(x.size) % 2, 1.0, -1.0)
    at = identification(
        ["a", "b"], r, J, [1.0, 1.0], 1e-6, 0.95, lower=[-0.9, 0.0], upper=[19.0, 19.0]
    )
    assert at.stderr["a"] == pytest.approx(np.std(a, ddof=1), rel=0.05)
    assert at.stderr["b"] == pytest.approx(np.std(b, ddof=1), rel=0.05)


def test_the_trail_starts_where_n_crosses_zero_not_at_an_offset():
    """n = -Mz/Fy of the mf_185 file is offset near zero slip (it crossed zero at sy = 0.003
    on one side); the guess reads it clear of the offsets, where n changes sign near 0.3."""
    from tmeasy_sym.fit.data import tir_data
    from tmeasy_sym.fit.guess import trail_guess
    from tmeasy_sym.params.io_tir import read_tir

    data = tir_data(read_tir(tir_path("mf_185_80R14.tir")))
    nL0, sy0, syE = trail_guess(data, 3800.0, 0.1, float(np.max(np.abs(data.sy))))
    assert 0.2 < sy0 < 0.4 and sy0 < syE < 3.0 and nL0 > 0


def test_the_transition_margin_tells_the_parabolas_from_the_cubic_fallback():
    """transition_margin > 0 exactly where the parabolic shape is its two parabolas: there it
    differs from the cubic between sM and sS; at or below 0 it is the cubic itself."""
    from tmeasy_sym.model.characteristic import global_derivative, transition_margin

    dF0, FM, sM, sS = 40000.0, 2000.0, 0.1, 0.1837  # a*(sS - sM)^2 = 700 N: FS = 1300 N
    seen = set()
    for FS in np.linspace(0.3 * FM, 0.99 * FM, 24):
        margin = transition_margin(dF0, FM, sM, FS, sS)
        s = np.linspace(sM, sS, 9)[1:-1]
        parabolic = np.array(
            [float(global_derivative(x, dF0, FM, sM, FS, sS, "parabolic")) for x in s]
        )
        cubic = np.array([float(global_derivative(x, dF0, FM, sM, FS, sS, "cubic")) for x in s])
        same = np.allclose(parabolic, cubic, rtol=1e-12, atol=0.0)
        assert same == (margin <= 0), (FS, margin)
        seen.add(same)
    assert seen == {True, False}  # both sides of the switch were on the grid


def test_a_chrono8_fit_holds_each_transition_on_one_side_of_its_switch():
    """Under chrono8 (the parabolic transition) the force jumps with the values where the
    transition switches to its cubic fallback.  On the HMMWV file the x transition at
    1.5 FNOMIN sits at that switch: IPOPT cycled across it to its iteration limit twice and
    the fit failed (exit 3).  Held on either side in every direction, from where it
    stopped, both solves converge; the better one is kept, on the parabolas' side."""
    import casadi as ca

    from tmeasy_sym.fit.model import DIRECTIONS, fitted_names, transition_margins

    result = fit_tire(HMMWV, convention="chrono8")
    assert result.solver_status["forces"].startswith("Maximum_Iterations_Exceeded")
    assert result.solver_status["forces"].endswith(
        "restarted with the transitions held: Solved_To_Acceptable_Level"
    )
    held = [r for r in result.active_rules if "transition" in r]
    assert held == ["transition: the two parabolas join before sS at Fz = 30497.5 N, phi = 0 deg"]
    names = fitted_names(True, True)
    z = ca.SX.sym("z", len(names))
    for Fz in result.data.loads:
        f = ca.Function("m", [z], [ca.vertcat(*transition_margins(result.tire, names, z, Fz))])
        margin = np.asarray(f(np.ones(len(names)))).ravel()
        assert margin.size == DIRECTIONS
        assert (margin > 0.9e-4).all() or (margin < -0.9e-4).all(), (Fz, margin)
    for q in ("Fx", "Fy"):
        assert max(result.rms_percent_of_peak[q]["pure"].values()) < 7.0


def test_one_nlp_holds_a_load_on_either_side_as_two_solves_do():
    """FitNlp's sides are its parameters: run with +1 and -1 at a load of the Sedan
    file's data, it gives what a solve built for each side gives, bit for bit (the held
    restart builds one NLP for all its candidates)."""
    from tmeasy_sym.fit.fit import _base_tire, _data, template_tire
    from tmeasy_sym.fit.model import CHARACTERISTIC, RULE_LOADS
    from tmeasy_sym.fit.solve import FitNlp, residual_layout, solve

    data = _data(SEDAN, None, 0.0)
    template = template_tire(data, _base_tire("paper"), "chrono8")
    res, lo_hi = residual_layout(data), template.load_range
    rule_loads = [float(Fz) for Fz in np.linspace(*lo_hi, RULE_LOADS)]
    chars, forces, load = list(CHARACTERISTIC), ["Fx", "Fy"], float(data.loads[1])
    nlp = FitNlp(template, chars, data, res, rule_loads, forces, held_loads=[load])
    for side in (1, -1):
        shared = nlp.run(sides=[side], required=False)
        alone = solve(template, chars, data, res, rule_loads, forces, required=False,
                      branches=((load, side),))  # fmt: skip
        assert np.array_equal(shared.z, alone.z) and shared.iterations == alone.iterations
        assert shared.active == alone.active


def test_compiled_rows_give_the_fit_of_the_virtual_machine(tmp_path):
    """The row Functions compiled to C (tmeasy_sym.fit.kernels) do the VM's operations in
    its order: the same fit, value for value, stage for stage."""
    from tmeasy_sym.codegen.compiler import find_compiler

    if find_compiler() is None:
        pytest.skip("no C compiler")
    csv = _tmeasy_csv(tm.load_tire("hmmwv"), tmp_path / "hmmwv.csv")
    vm = fit_tire(csv, base="hmmwv", jit=False)
    compiled = fit_tire(csv, base="hmmwv", jit=True)
    assert compiled.parameters == vm.parameters
    assert compiled.iterations == vm.iterations
    assert compiled.rms_percent_of_peak == vm.rms_percent_of_peak


def test_a_failed_row_compile_falls_back_to_the_virtual_machine(tmp_path, monkeypatch):
    """A compile that fails is noted once (KernelFallbackWarning) and the fit runs in
    CasADi's VM, with the same result."""
    from tmeasy_sym.codegen.kernel_cache import KernelBuildError, KernelFallbackWarning
    from tmeasy_sym.fit import kernels

    def broken(*args, **kwargs):
        raise KernelBuildError("the compiler failed (a test)", "fit rows test fault")

    csv = _tmeasy_csv(tm.load_tire("hmmwv"), tmp_path / "hmmwv.csv")
    vm = fit_tire(csv, base="hmmwv", jit=False)
    monkeypatch.setattr(kernels, "load_compiled", broken)
    monkeypatch.setattr(kernels, "compiles", lambda jit: True)  # as if a compiler were found
    kernels._KERNELS.clear()
    with pytest.warns(KernelFallbackWarning, match="the fit's rows run uncompiled"):
        fallen = fit_tire(csv, base="hmmwv", jit="auto")
    kernels._KERNELS.clear()
    assert fallen.parameters == vm.parameters


@pytest.mark.parametrize("jit", ["yes", 1.0, None])
def test_jit_must_be_true_false_or_auto(jit):
    from tmeasy_sym.errors import ParameterError

    with pytest.raises(ParameterError, match="jit"):
        fit_tire(HMMWV, jit=jit)


def test_the_fit_plot_names_the_convention(tmp_path):
    from tmeasy_sym.fit.plot import fit_figure

    csv = _tmeasy_csv(tm.load_tire("hmmwv"), tmp_path / "hmmwv.csv")
    figure = fit_figure(fit_tire(csv, base="hmmwv", convention="chrono8"))
    assert "chrono8 convention" in figure.get_suptitle()
    assert "hmmwv.csv" in figure.get_suptitle()


def test_errors_the_bound_widens_are_also_reported_with_it_held():
    """y = a + b x on [1, 2] with b on its bound: a's error, cut-off spread of b and all,
    is over 1.5 times that of the fit with b held, which ``conditional`` gives."""
    from tmeasy_sym.fit.stats import identification

    x, J, r, _, free = _line(1.0)
    at = identification(
        ["a", "b"],
        r,
        J,
        [1.0, 1.0],
        1e-6,
        0.95,
        at_bounds=["b"],
        lower=[-19.0, 0.0],
        upper=[19.0, 19.0],
    )
    held = r @ r / (x.size - 1) / x.size  # the one-parameter fit's variance of a
    assert at.conditional == {"a": pytest.approx(np.sqrt(held))}
    assert at.stderr["a"] > 1.5 * at.conditional["a"]
    far = identification(["a", "b"], r, J, [1.0, 1.0], 1e-6, 0.95, at_bounds=["b"])
    assert far.conditional == {} and far.stderr["a"] == pytest.approx(np.sqrt(free[0, 0]))


def test_the_hmmwv_fit_gives_its_value_at_a_bound_an_error(hmmwv_fit):
    """FyS_2 sits at its lower bound: it gets the spread of an estimate cut off there
    (docs/model/fit.md#standard-errors), and the note says so."""
    summary, _ = hmmwv_fit
    assert summary["at_bounds"] == ["FyS_2"]
    (note,) = [n for n in summary["notes"] if n.startswith("FyS_2 at a bound of the fit")]
    assert "cut off at the bound" in note
    assert summary["parameters"]["FyS_2"]["stderr"] > 0
    conditional = summary["conditional_stderr"]
    for name, held in conditional.items():
        assert summary["parameters"][name]["stderr"] > 1.5 * held
