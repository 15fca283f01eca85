"""Global sensitivity (studies.gsa): the methods against closed forms and
SALib, DGSM's bound on our outputs, Morris on the stopping distance, the
command's JSON, exit codes and failure handling (all in this process)."""

from __future__ import annotations

import dataclasses
import itertools
import json
import math

import numpy as np
import pytest

from studies.gsa import Ishigami, make_study, run_study
from studies.gsa.inputs import split_point
from studies.gsa.methods import ranking
from studies.gsa_cli import build_study
from tmeasy_sym.cli.main import build_parser, main, package_version
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.parameters import TireParameters
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire

TIRE, CAR = paper_tire(), paper_quarter_car()


def ishigami_study(method, n, **kw):
    return make_study(
        method=method, outputs=["ishigami"], tire=TIRE, car=CAR, n=n, plugins=[Ishigami()], **kw
    )


def test_sobol_reproduces_ishigami_indices_within_their_confidence(tmp_path):
    study = ishigami_study("sobol", 1024, batch_size=512)
    result = run_study(study, tmp_path, progress=False)
    exact = Ishigami().indices()  # closed form (Saltelli et al. 2008, section 4.5)
    got = result.to_dict()["ishigami"]
    for name, idx in exact.items():
        for key in ("S1", "ST"):
            assert abs(got[name][key] - idx[key]) <= got[name][f"{key}_conf"], (name, key)
    assert result.status_counts == {"ishigami": {"ok": 1024 * 5}}


def test_dgsm_of_ishigami_matches_closed_form_and_bounds_the_total_index(tmp_path):
    result = run_study(ishigami_study("dgsm", 2048, batch_size=1024), tmp_path, progress=False)
    got = result.to_dict()["ishigami"]
    a, b, pi = 7.0, 0.1, math.pi
    # nu_i = E[(df/dx_i)^2] with x_i uniform on [-pi, pi]: E[cos^2] = E[sin^2] = 1/2,
    # E[x^4] = pi^4/5, E[x^6] = pi^6/7, E[x^8] = pi^8/9, E[sin^2(2x)] = 1/2.
    nu = {
        "x1": 0.5 * (1 + 2 * b * pi**4 / 5 + b**2 * pi**8 / 9),
        "x2": a**2 / 2,
        "x3": 16 * b**2 * pi**6 / 7 / 2,
    }
    exact = Ishigami().indices()
    for name in nu:
        assert got[name]["vi"] == pytest.approx(nu[name], rel=0.03)
        assert exact[name]["ST"] <= got[name]["dgsm"]


def test_dgsm_agrees_with_salib_finite_differences():
    """Our DGSM formula (exact gradients) against SALib's dgsm on its own design."""
    from SALib.analyze import dgsm
    from SALib.sample import finite_diff

    from studies.gsa.methods import analyze

    study = ishigami_study("dgsm", 64)
    problem = study.space.problem()
    X = finite_diff.sample(problem, 256, delta=1e-6, seed=3)
    f = Ishigami()
    Y = np.array([f(dict(zip(f.inputs, x, strict=True)), False)["ishigami"][0] for x in X])
    ref = dgsm.analyze(problem, X, Y, seed=3)
    base = X[::4]
    grads = [f(dict(zip(f.inputs, x, strict=True)), True)["ishigami"][1] for x in base]
    G = np.array([[g[n] for n in f.inputs] for g in grads])
    ours = analyze("dgsm", study.space, base, Y[::4], G, np.ones(len(base), bool), 3)
    for i, name in enumerate(f.inputs):
        assert ours.indices[name]["vi"] == pytest.approx(ref["vi"][i], rel=1e-4)
        assert ours.indices[name]["dgsm"] == pytest.approx(ref["dgsm"][i], rel=1e-4)


def test_dgsm_bounds_the_total_sobol_index_of_the_creep(tmp_path):
    """Sobol' & Kucherenko (2009): ST_i <= C_i nu_i / V, here on the hill's creep."""
    common = dict(outputs=["creep_velocity_mm_s"], params=["vN", "m"], tire=TIRE, car=CAR)
    sobol = run_study(make_study(method="sobol", n=4, **common), tmp_path / "s", progress=False)
    dgsm = run_study(make_study(method="dgsm", n=8, **common), tmp_path / "d", progress=False)
    s = sobol.to_dict()["creep_velocity_mm_s"]
    d = dgsm.to_dict()["creep_velocity_mm_s"]
    for name in ("vN", "m"):
        assert s[name]["ST"] <= d[name]["dgsm"] + s[name]["ST_conf"] + d[name]["dgsm_conf"]
        # the creep ~ vN*m*g*sin(alpha)/dFx0 is nearly linear in each: then the
        # bound is 12/pi^2 times the index (linear f, uniform x), far from 0.
        assert d[name]["dgsm"] > 0.2


def test_morris_on_the_stopping_distance_ranks_m_and_fxm_first(tmp_path):
    # The point-mass distance D = m*v0^2/(2*FxM) has the elasticities +1 (m) and
    # -1 (FxM); vN, cx and dFx0 move D by well under 1 % (studies/braking.py's
    # local derivatives).  FxS is lowered so that FxM's +-20 % stays above it.
    tire = dataclasses.replace(TIRE, FxS=2400.0)
    study = make_study(
        method="morris",
        outputs=["stopping_distance_m"],
        params=["vN", "cx", "m", "dFx0", "FxM"],
        tire=tire,
        car=CAR,
        n=3,
    )
    result = run_study(study, tmp_path, progress=False)
    indices = result.to_dict()["stopping_distance_m"]
    assert set(ranking("morris", indices)[:2]) == {"m", "FxM"}
    assert result.status_counts == {"stopping_distance_m": {"ok": 18}}


def test_invalid_samples_are_refused_before_any_solve():
    # ranges of the user are not fitted to the tire's rules: FxS above FxM is refused
    ranges = {"FxM": {"spread": 0.2}, "FxS": {"spread": 0.2}}
    with pytest.raises(ParameterError, match="FxS"):
        make_study(
            method="morris", outputs=["stop_position_m"], tire=TIRE, car=CAR, n=4, ranges=ranges
        )


def _corners(space, names):
    lows = {n: space.inputs[space.names.index(n)].bounds for n in names}
    for ends in itertools.product((0, 1), repeat=len(names)):
        yield {n: lows[n][e] for n, e in zip(names, ends, strict=True)}


def test_the_default_ranges_keep_the_tire_rules_at_every_sample_and_corner(tmp_path):
    # the design of `tmeasy gsa --method morris --outputs stopping_distance_m --out DIR`
    parser = build_parser()
    argv = ["gsa", "--method", "morris", "--outputs", "stopping_distance_m"]
    study = build_study(parser.parse_args([*argv, "--out", str(tmp_path / "o")]))
    names = study.space.names
    assert "FxS" in names and "FxM" in names and "dFx0" in names  # all of them varied
    for x in study.design():  # the project's own validation of every sample
        split_point(dict(zip(names, map(float, x), strict=True)), TIRE, CAR, {}, {})
    # every corner of the characteristic's box is a valid tire: the box, not the design
    group = TireParameters.characteristic_names("x")
    for corner in _corners(study.space, group):
        dataclasses.replace(TIRE, **corner)
    bounds = study.space.as_dict()
    # a side no rule binds keeps its 20 %; the bound ones meet at the rule
    assert bounds["FxS"]["bounds"][0] == pytest.approx(0.8 * TIRE.FxS)
    assert bounds["sxS"]["bounds"] == pytest.approx([0.8 * TIRE.sxS, 1.2 * TIRE.sxS])
    assert bounds["FxS"]["bounds"][1] == pytest.approx(bounds["FxM"]["bounds"][0], rel=1e-5)
    assert bounds["FxS"]["bounds"][1] < bounds["FxM"]["bounds"][0]
    dF0, sM, FM = (bounds[n]["bounds"] for n in ("dFx0", "sxM", "FxM"))
    assert dF0[0] * sM[0] == pytest.approx(2 * FM[1], rel=1e-5)
    for name in ("cx", "vN", "m"):  # values without a rule: +-20 %
        value = getattr(TIRE, name, None) or getattr(CAR, name)
        assert bounds[name]["bounds"] == pytest.approx([0.8 * value, 1.2 * value])


def test_the_default_sobol_and_dgsm_designs_are_valid():
    for method, outputs in (("sobol", ["creep_velocity_mm_s"]), ("dgsm", ["stop_position_m"])):
        params = None if method == "sobol" else ["dFx0", "FxM", "sxM", "FxS", "sxS"]
        study = make_study(method=method, outputs=outputs, tire=TIRE, car=CAR, params=params)
        assert study.samples > 0  # make_study refuses a design with an invalid sample


def test_cli_morris_with_the_default_ranges_succeeds(tmp_path, capsys):
    out = tmp_path / "study"
    code, stdout, err = run_cli(
        capsys, "gsa", "--method", "morris", "--outputs", "creep_velocity_mm_s",
        "--trajectories", "2", "--out", str(out), "--json",
    )  # fmt: skip
    assert code == 0, err
    indices = json.loads(stdout)["creep_velocity_mm_s"]
    assert {"FxM", "FxS", "dFx0", "vN", "m"} <= set(indices)
    assert all(v["mu_star"] is not None for v in indices.values())
    # the creep velocity grows with vN (the regularization's speed): vN moves it
    assert indices["vN"]["mu_star"] > 0 and indices["FzN"]["mu_star"] >= 0


def test_cli_hill_method_idas_gives_the_indices_of_the_default_path(tmp_path, capsys):
    indices = {}
    for method in ("idas", "auto"):
        out = tmp_path / method
        code, stdout, err = run_cli(
            capsys, "gsa", "--method", "morris", "--outputs", "creep_velocity_mm_s",
            "--params", "vN,cx", "--trajectories", "2", "--hill-method", method,
            "--out", str(out), "--json",
        )  # fmt: skip
        assert code == 0, err
        assert json.loads((out / "study.json").read_text())["hill_method"] == method
        indices[method] = json.loads(stdout)["creep_velocity_mm_s"]
    # the creep values agree to ~1e-9 relative; cx's small effect (4e-4 of vN's) is a
    # difference of nearly equal creeps, so the bound is on the scale of the largest index
    largest = max(idx["mu_star"] for idx in indices["idas"].values())
    for name, idx in indices["idas"].items():
        gap = abs(indices["auto"][name]["mu_star"] - idx["mu_star"])
        assert gap <= 1e-6 * largest and gap <= idx["mu_star_conf"]


@dataclasses.dataclass(frozen=True)
class HalfFails(Ishigami):
    """Ishigami that fails (ArithmeticError) where x1 > 0."""

    def __call__(self, values, gradient):
        if values["x1"] > 0:
            raise ArithmeticError("x1 > 0 refused")
        return Ishigami.__call__(self, values, gradient)


@dataclasses.dataclass(frozen=True)
class AlwaysFails(Ishigami):
    def __call__(self, values, gradient):
        raise ArithmeticError("no value here")


def test_failed_samples_are_reported_and_each_method_says_what_it_did(tmp_path):
    plugin = [HalfFails()]
    for method, n in (("sobol", 16), ("morris", 8), ("dgsm", 32)):
        study = make_study(
            method=method, outputs=["ishigami"], tire=TIRE, car=CAR, n=n, plugins=plugin
        )
        result = run_study(study, tmp_path / method, progress=False)
        counts = result.status_counts["ishigami"]
        X = study.design()
        assert counts["failed"] == int((X[:, 0] > 0).sum()) > 0
        analysis = result.analyses["ishigami"]
        assert analysis.failed == counts["failed"]
        rows = [
            json.loads(line)
            for p in (tmp_path / method / "rows").glob("*.jsonl")
            for line in p.read_text().splitlines()
        ]
        assert len(rows) == study.samples
        assert {r["status"] for r in rows} == {"ok", "failed"}
        if method == "sobol":
            assert "refused" in analysis.note
            assert all(v["ST"] is None for v in analysis.indices.values())
        elif method == "morris":
            assert "trajectories dropped" in analysis.note
        else:
            assert analysis.used == counts["ok"]


def run_cli(capsys, *argv):
    code = main(list(argv))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_cli_json_of_morris_and_the_report(tmp_path, capsys):
    out = tmp_path / "study"
    code, stdout, _ = run_cli(
        capsys, "gsa", "--method", "morris", "--outputs", "ishigami", "--plugin",
        "studies.gsa:Ishigami", "--trajectories", "6", "--out", str(out), "--json",
    )  # fmt: skip
    assert code == 0
    data = json.loads(stdout)
    assert set(data) == {"ishigami", "version", "wall_time_s"}
    assert data["version"] == package_version() and data["wall_time_s"] > 0
    assert set(data["ishigami"]) == {"x1", "x2", "x3"}
    assert {"mu_star", "sigma", "mu_star_conf"} <= set(data["ishigami"]["x1"])
    report = (out / "report.md").read_text()
    assert "![ishigami](ishigami.png)" in report and (out / "ishigami.png").stat().st_size > 0


@pytest.mark.parametrize(
    "args, word",
    [
        (["--outputs", "bogus"], "bogus"),
        (["--outputs", "creep_velocity_mm_s", "--params", "nope"], "nope"),
        (["--outputs", "creep_velocity_mm_s", "--params", "dz"], "dz"),
        (["--method", "dgsm", "--outputs", "creep_velocity_mm_s", "--params", "TD"], "DGSM"),
        (["--outputs", "creep_velocity_mm_s", "--samples", "8"], "--trajectories"),
        (["--outputs", "creep_velocity_mm_s", "--hill-method", "rodas"], "--hill-method"),
    ],
)
def test_cli_user_errors_exit_2_with_one_line(tmp_path, capsys, args, word):
    argv = ["gsa", "--method", "morris", *args, "--out", str(tmp_path / "x")]
    if "--method" in args:
        argv = ["gsa", *args, "--out", str(tmp_path / "x")]
    code, stdout, err = run_cli(capsys, *argv)
    assert code == 2 and stdout == ""
    assert err.count("\n") == 1 and word in err and "Traceback" not in err


def test_cli_bad_range_file_and_unwritable_out_exit_2(tmp_path, capsys):
    ranges = tmp_path / "r.toml"
    ranges.write_text("[inputs.vN]\nbounds = [0.06, 0.04]\n")
    base = ["gsa", "--method", "morris", "--outputs", "creep_velocity_mm_s"]
    code, _, err = run_cli(capsys, *base, "--ranges", str(ranges), "--out", str(tmp_path / "o"))
    assert code == 2 and "low < high" in err
    blocker = tmp_path / "file"
    blocker.write_text("")
    code, _, err = run_cli(capsys, *base, "--params", "vN", "--out", str(blocker / "sub"))
    assert code == 2 and "is a file, not a folder" in err  # checked before any solve


def test_cli_exits_3_when_every_sample_fails(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:  # the shell sees exit status 3
        plugin = f"{__name__}:AlwaysFails"
        main(["gsa", "--method", "sobol", "--outputs", "ishigami", "--samples", "4",
              "--plugin", plugin, "--out", str(tmp_path), "--json"])  # fmt: skip
    captured = capsys.readouterr()
    assert exit_info.value.code == 3 and captured.out == ""
    assert "all 20 samples failed" in captured.err


def test_a_failed_braking_solve_is_retried_from_other_guesses(monkeypatch):
    """Warm start and the ocp's guess forced to fail: the linear guess is the next try."""
    import ocp
    from studies.gsa.runner import evaluate_batch
    from tmeasy_sym.errors import SolverError

    real = ocp.solve_braking
    tried = []

    def flaky(problem, *, transcription=None, initial=None, **kw):
        guess = "warm" if initial is not None else (transcription and transcription.guess)
        tried.append(guess)
        if guess != "linear":
            raise SolverError(f"forced failure ({guess})")
        return real(problem, transcription=transcription, initial=initial, **kw)

    monkeypatch.setattr(ocp, "solve_braking", flaky)
    study = make_study(method="morris", outputs=["stopping_distance_m"], params=["m", "vN"],
                       tire=TIRE, car=CAR, n=2)  # fmt: skip
    X = study.design()[:2]
    rows = evaluate_batch(study, [0, 1], X)
    recs = [r["outputs"]["stopping_distance_m"] for r in rows]
    assert [r["status"] for r in recs] == ["ok", "ok"]
    assert [r["attempts"] for r in recs] == [2, 3]  # no warm start for the first sample
    assert tried == [None, "linear", "warm", None, "linear"]
    # D ~ m*v0^2/(2*FxM) for an optimal ABS: within 3 % of the point mass (m from the sample)
    for x, r in zip(X, recs, strict=True):
        assert r["value"] == pytest.approx(x[0] * 20.0**2 / (2 * TIRE.FxM), rel=0.03)


def test_a_braking_sample_that_always_fails_is_a_row_with_its_message(monkeypatch):
    import ocp
    from studies.gsa.runner import evaluate_batch
    from tmeasy_sym.errors import SolverError

    barriers = []

    def failing(*args, solver, **kw):
        barriers.append(solver.mu_init)
        raise SolverError("IPOPT: Maximum_Iterations_Exceeded (forced)")

    monkeypatch.setattr(ocp, "solve_braking", failing)
    study = make_study(method="morris", outputs=["stopping_distance_m"], params=["m"],
                       tire=TIRE, car=CAR, n=2)  # fmt: skip
    rows = evaluate_batch(study, [0, 1], study.design()[:2])
    for row in rows:
        rec = row["outputs"]["stopping_distance_m"]
        assert row["status"] == rec["status"] == "failed" and rec["value"] is None
        assert rec["attempts"] == 3 and "Maximum_Iterations_Exceeded" in rec["message"]
    # per sample: the ocp's guess, the linear guess, then IPOPT's default barrier start
    from ocp.core.options import SolverOptions

    default = SolverOptions().mu_init
    assert barriers == [default, default, 0.1] * 2


def test_a_failed_hill_run_is_retried_on_a_finer_grid(monkeypatch):
    import studies.batch
    from studies.gsa.outputs import RETRY_OUTPUT_STEP
    from studies.gsa.runner import evaluate_batch
    from tmeasy_sym.errors import SimulationError

    real = studies.batch.hill_batch
    steps = []

    def flaky(points, *, scenario, **kw):
        steps.append((len(points), scenario.output_step))
        if scenario.output_step != RETRY_OUTPUT_STEP:
            raise SimulationError("IDAS: forced failure")
        return real(points, scenario=scenario, **kw)

    monkeypatch.setattr(studies.batch, "hill_batch", flaky)
    study = make_study(method="morris", outputs=["stop_position_m"], params=["vN"],
                       tire=TIRE, car=CAR, n=2)  # fmt: skip
    (row,) = evaluate_batch(study, [0], study.design()[:1])
    rec = row["outputs"]["stop_position_m"]
    assert rec["status"] == "ok" and rec["attempts"] == 2
    assert steps == [(1, 0.005), (1, 0.005), (1, RETRY_OUTPUT_STEP)]
    # the stop of the paper's maneuver at about 32.67 m (hill_summary of the chosen set)
    assert rec["value"] == pytest.approx(32.67, abs=0.5)


def test_the_bar_chart_labels_its_axis_with_the_output_unit():
    from studies.gsa.report import bar_chart, output_unit

    assert output_unit("creep_velocity_mm_s") == "mm/s"
    assert output_unit("stopping_distance_m") == "m"
    indices = {
        "vN": {"mu_star": 0.2, "mu_star_conf": 0.01},
        "cx": {"mu_star": 0.0, "mu_star_conf": 0.0},
    }
    (ax,) = bar_chart("morris", "creep_velocity_mm_s", indices).axes
    assert ax.get_xlabel() == "mu* [mm/s]"


def test_quiet_silences_the_progress_bar(tmp_path, capsys):
    args = ("gsa", "--method", "morris", "--outputs", "creep_velocity_mm_s",
            "--params", "vN,cx", "--trajectories", "2")  # fmt: skip
    code, _, err = run_cli(capsys, *args, "--out", str(tmp_path / "loud"))
    assert code == 0 and "gsa morris" in err  # the bar, without --quiet
    code, _, err = run_cli(capsys, *args, "--out", str(tmp_path / "quiet"), "--quiet")
    assert code == 0 and err == ""
