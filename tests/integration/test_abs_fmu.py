"""The NMPC as a co-simulation FMU (``tmeasy fmu --model nmpc-abs``, ocp.control.fmu), with FMPy.

One FMU (N = 3 over 0.02 s, the scales of 5 m/s) built through the command
line for the module, driven sample by sample against the IDAS plant of
:mod:`ocp.control.plant`: its commands are those of ocp.control's own loop
(:func:`~ocp.control.run_abs`, the same Function in CasADi's VM) within 1e-9
(measured: equal bit for bit), and the car stops and holds.

The FMU is compiled at -O0 here (2 s instead of some 18 s at the command's
-O2 on a loaded 2-core machine; measured: the same commands bit for bit at
-O0, -O1 and -O2): the flags are the only difference from the command's build.
"""

from __future__ import annotations

import contextlib
import functools
import io
import json
import shutil

import numpy as np
import pytest

import ocp.control.fmu as abs_fmu
import tmeasy_sym.fmu.plugins as plugins
from ocp.control import NmpcOptions, run_abs
from ocp.control.plant import Plant
from ocp.problems.braking.problem import BrakingProblem, free_rolling_state
from tmeasy_sym.cli.main import main
from tmeasy_sym.codegen.generate import find_compiler
from tmeasy_sym.params.sets import paper_quarter_car
from tmeasy_sym.params.tires import load_tire

fmpy = pytest.importorskip("fmpy")
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

pytestmark = pytest.mark.skipif(
    find_compiler() is None, reason="no C compiler found ($CC, cc, gcc or clang on PATH)"
)
OPTIONS = NmpcOptions(nodes=3, horizon_s=0.02)
PROBLEM = BrakingProblem(v0=5.0, slope_deg=0.0, TBmax=2000.0)
BUILD = ["--nodes", "3", "--horizon-s", "0.02", "--v0", "5"]
#: The compile flags of this module's FMU (module docstring).
FAST_FLAGS = ("-O0", "-fno-math-errno")
STATE = ("x", "v", "Omega", "xe")


def test_the_model_is_an_entry_point_of_the_fmu_group():
    """``nmpc-abs`` reaches ``tmeasy fmu`` through pyproject.toml's ``tmeasy.fmu_models``."""
    assert "nmpc-abs" in {e.name for e in plugins._entry_points()}


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """The FMU, built through the command line (at FAST_FLAGS), and its --json summary."""
    path = tmp_path_factory.mktemp("abs_fmu") / "abs.fmu"
    fast = functools.partial(abs_fmu.build_sampled_fmu, flags=FAST_FLAGS)
    stdout = io.StringIO()
    with pytest.MonkeyPatch.context() as mp, contextlib.redirect_stdout(stdout):
        mp.setattr(abs_fmu, "build_sampled_fmu", fast)
        argv = ["fmu", "--model", "nmpc-abs", "--out", str(path), *BUILD, "--json", "--quiet"]
        assert main(argv) == 0
    return {"path": path, "summary": json.loads(stdout.getvalue())}


@pytest.fixture(scope="module")
def fmu_path(built):
    return built["path"]


@pytest.fixture(scope="module")
def reference():
    """ocp.control's own loop on the same case (the step in CasADi's VM)."""
    tire, car = load_tire("paper"), paper_quarter_car()
    return run_abs(PROBLEM, tire=tire, car=car, options=OPTIONS, compiled=False)


class Slave:
    """The FMU instantiated for co-simulation, read and written by variable name."""

    def __init__(self, path) -> None:
        self.description = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.description.modelVariables}
        self.directory = extract(str(path))
        self.fmu = FMU2Slave(
            guid=self.description.guid,
            unzipDirectory=self.directory,
            modelIdentifier=self.description.coSimulation.modelIdentifier,
            instanceName="nmpc",
        )
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.time = 0.0

    def sample(self, y, H: float = OPTIONS.sample_s) -> float:
        """Set the measured state, one doStep of H; the new command [N m]."""
        self.fmu.setReal([self.vr[n] for n in STATE], list(y))
        self.fmu.doStep(self.time, H)
        self.time += H
        return self.get("TB_command")

    def get(self, *names: str):
        values = self.fmu.getReal([self.vr[n] for n in names])
        return values[0] if len(names) == 1 else values

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.directory, ignore_errors=True)


@pytest.fixture
def slave(fmu_path):
    s = Slave(fmu_path)
    yield s
    s.close()


def test_validate_fmu_and_its_variables(fmu_path):
    assert validate_fmu(str(fmu_path)) == []
    description = read_model_description(str(fmu_path))
    assert description.modelExchange is None and description.coSimulation is not None
    assert description.defaultExperiment.stepSize == "0.002"
    by = {c: [v.name for v in description.modelVariables if v.causality == c]
          for c in ("input", "output", "parameter")}  # fmt: skip
    assert by["input"] == ["x", "v", "Omega", "xe", "TBmax"]
    assert by["output"][:2] == ["TB_command", "mu_estimate"]
    assert {"sxN_pred", "accepted", "refused"} <= set(by["output"])
    assert {"alpha", "v_ref", "x_ref", "noise", "mu_guess", "cx", "m"} <= set(by["parameter"])
    variables = {v.name: v for v in description.modelVariables}
    assert variables["TBmax"].start == "2000.0" and variables["v_ref"].start == "5.0"
    assert variables["TB_command"].unit == "N m" and variables["cx"].variability == "tunable"


def _drive(slave, samples: int):
    """The FMU braking the IDAS plant sample by sample, as run_abs's loop does."""
    tire, car = load_tire("paper"), paper_quarter_car()
    plant = Plant(tire, car, None, PROBLEM.alpha, OPTIONS.sample_s)
    x = free_rolling_state(PROBLEM, tire, car)
    states, caps, mus = [x], [], []
    for _ in range(samples):
        caps.append(slave.sample(x))
        mus.append(slave.get("mu_estimate"))
        x = plant.step(x, caps[-1])
        states.append(x)
    return np.array(states), np.array(caps), np.array(mus)


def test_commands_are_the_loops_and_the_car_stops_and_holds(slave, reference):
    n = reference.t.size - 1  # the stop and the 0.5 s hold after it
    assert 300 <= n <= 1000
    X, caps, mus = _drive(slave, n)
    np.testing.assert_allclose(caps, reference.outputs["capacity [N m]"][:-1], rtol=0, atol=1e-9)
    np.testing.assert_allclose(mus, reference.outputs["mu estimate [-]"][:-1], rtol=0, atol=1e-9)
    v = X[:, 1]
    stop = int(np.argmax(v <= 0.0))
    assert stop > 0 and reference.held
    assert np.max(np.abs(X[stop:, 0] - X[stop, 0])) < 0.05  # held within 5 cm
    assert abs(v[-1]) < 0.1 and caps[-1] > 0.5 * PROBLEM.TBmax  # the brake holds it
    assert slave.get("refused") == 0.0 and slave.get("accepted") == 1.0


def test_reset_and_the_fmu_state_restart_the_controller(slave):
    _, first, _ = _drive(slave, 30)
    state = slave.fmu.getFMUstate()
    _, more, _ = _drive(slave, 5)  # from the free-rolling state again: another warm start
    slave.fmu.setFMUstate(state)
    _, again, _ = _drive(slave, 5)
    np.testing.assert_array_equal(again, more)
    slave.fmu.freeFMUstate(state)
    slave.fmu.reset()
    slave.fmu.setupExperiment(startTime=0.0)
    slave.fmu.enterInitializationMode()
    slave.fmu.exitInitializationMode()
    slave.time = 0.0
    assert slave.get("TB_command") == 0.0
    _, after_reset, _ = _drive(slave, 30)
    np.testing.assert_array_equal(after_reset, first)


def test_a_step_of_whole_samples_runs_them_and_another_is_an_fmi_error(fmu_path, capsys):
    x = free_rolling_state(PROBLEM, load_tire("paper"), paper_quarter_car())
    one, two = Slave(fmu_path), Slave(fmu_path)
    try:
        one.sample(x)
        held = one.sample(x)
        assert two.sample(x, H=2 * OPTIONS.sample_s) == held  # two samples, inputs held
        capsys.readouterr()
        with pytest.raises(FMICallException):
            two.sample(x, H=1.5 * OPTIONS.sample_s)
        logged = capsys.readouterr().out
        assert "not a multiple of the sample time 0.002 s" in logged
    finally:
        one.close()
        two.close()


@pytest.mark.parametrize(
    ("name", "value", "rule"),
    [("TBmax", 0.0, "must be > 0"), ("TBmax", -5.0, "must be > 0"), ("v", float("nan"),
     "must be finite"), ("noise", -0.01, "must be >= 0"), ("x_ref", float("inf"),
     "must be finite")],
)  # fmt: skip
def test_a_value_against_its_rule_is_an_fmi_error_and_not_taken(fmu_path, capsys, name,
                                                                 value, rule):  # fmt: skip
    slave = Slave(fmu_path)
    try:
        (before,) = slave.fmu.getReal([slave.vr[name]])
        capsys.readouterr()
        with pytest.raises(FMICallException):
            slave.fmu.setReal([slave.vr[name]], [value])
        logged = capsys.readouterr().out
        assert f"{name} = " in logged and rule in logged, logged
        assert slave.fmu.getReal([slave.vr[name]]) == [before]  # the value it had
        slave.fmu.setReal([slave.vr[name]], [before])  # a good value is taken
    finally:
        slave.close()


@pytest.mark.parametrize(
    ("extra", "flag"),
    [
        (["--model", "nmpc-abs", "--nodes", "1"], "--nodes"),
        (["--model", "nmpc-abs", "--sample-ms", "0"], "--sample-ms"),
        (["--model", "nmpc-abs", "--horizon-s", "0.001"], "--horizon-s"),
        (["--model", "nmpc-abs", "--v0", "-1"], "--v0"),
        (["--model", "nmpc-abs", "--tbmax", "nan"], "--tbmax"),
        (["--model", "nmpc-abs", "--scheme", "heun"], "--scheme"),
        (["--model", "tire", "--nodes", "3"], "--nodes"),
    ],
)
def test_bad_options_exit_2_with_one_line_naming_the_option(tmp_path, capsys, extra, flag):
    out = tmp_path / "abs.fmu"
    assert main(["fmu", "--out", str(out), *extra]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and flag in err, err
    assert not out.exists()


def test_help_names_the_model_its_inputs_and_an_example(capsys):
    with pytest.raises(SystemExit):
        main(["fmu", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "nmpc-abs" in text and "TB_command" in text and "--sample-ms" in text
    assert "tmeasy fmu --out abs.fmu --model nmpc-abs" in text


def test_json_summary_of_the_build(built, fmu_path):
    summary = built["summary"]
    assert summary["fmu"] == str(fmu_path) and summary["model"] == "nmpc-abs"
    assert summary["sample_time_s"] == 0.002 and summary["nodes"] == 3
    assert summary["inputs"] == ["x", "v", "Omega", "xe", "TBmax"]
    assert summary["outputs"][0] == "TB_command" and summary["parameters"] > 20
    assert summary["states"] == [] and summary["scheme"] is None
