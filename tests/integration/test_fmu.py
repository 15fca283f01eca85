"""The FMUs of ``tmeasy fmu``, checked with FMPy.

Bounds against IDAS (``tm.simulate`` of the paper's hill, 1 ms output grid):

- co-simulation (FMPy, communication step 1 ms = the internal step) runs the
  default linearly implicit trapezoidal rule, so it is the compiled
  driver's trajectory: max |x - x_IDAS| within 1e-4 m (measured 5.1e-5 m),
  stop position within 1 mm;
- model exchange (FMPy's CVode, rtol 1e-8) within 1e-5 m everywhere
  (measured 2e-7 m): only the two variable-step integrators differ.

The directional derivatives are compared with central differences of the
FMU's own derivatives and outputs (relative 1e-6 of the largest entry).
"""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

from tmeasy_sym.cli.main import main
from tmeasy_sym.codegen.fixed_step import phase_table, step_function
from tmeasy_sym.codegen.generate import find_compiler
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.fmu import build_fmu, tire_model
from tmeasy_sym.model.combined import model_parameter_names
from tmeasy_sym.model.functions import (
    car_vector,
    quarter_car_function,
    tire_full_function,
    tire_vector,
)
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.sim.hill import BRAKE_START, hill_scenario, zero_crossings
from tmeasy_sym.sim.scenario import IntegratorOptions
from tmeasy_sym.sim.simulation import simulate

fmpy = pytest.importorskip("fmpy")
from fmpy import read_model_description, simulate_fmu  # noqa: E402
from fmpy.fmi2 import FMU2Model, FMU2Slave  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

pytestmark = pytest.mark.skipif(
    find_compiler() is None, reason="no C compiler found ($CC, cc, gcc or clang on PATH)"
)
H = 1e-3


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    """The three FMUs, built through the command line."""
    directory = tmp_path_factory.mktemp("fmu")
    paths = {}
    for model in ("quarter-car", "tire", "vertical-car"):
        paths[model] = directory / f"{model}.fmu"
        assert main(["fmu", "--out", str(paths[model]), "--model", model, "--json"]) == 0
    return paths


@pytest.fixture(scope="module")
def idas():
    scenario = hill_scenario(output_step=H)
    options = IntegratorOptions(method="idas")
    return simulate(scenario, tire=paper_tire(), car=paper_quarter_car(), options=options)


def torque_signal(scenario) -> np.ndarray:
    """The Fig. 5 torque program as FMPy input rows; a jump is two rows at one time."""
    rows = []
    for start, end, _, TD0, TD1, TB0, TB1 in phase_table(scenario):
        rows += [(start, TD0, TB0, scenario.alpha), (end, TD1, TB1, scenario.alpha)]
    return np.array(
        rows, dtype=[("time", float), ("TD", float), ("TBmax", float), ("alpha", float)]
    )


def stop_position(t, x, v) -> float:
    after = t > BRAKE_START + 0.1
    return float(np.interp(zero_crossings(t[after], v[after])[0], t, x))


@pytest.mark.parametrize("model", ["quarter-car", "tire", "vertical-car"])
def test_validate_fmu_reports_nothing(fmus, model):
    assert validate_fmu(str(fmus[model])) == []
    description = read_model_description(str(fmus[model]))
    assert description.modelExchange.providesDirectionalDerivative
    assert description.coSimulation.providesDirectionalDerivative
    parameters = [v for v in description.modelVariables if v.causality == "parameter"]
    assert parameters and all(v.variability == "tunable" for v in parameters)
    states = [
        v for v in description.modelVariables if v.initial == "exact" and v.causality == "local"
    ]
    assert len(description.derivatives) == len(states) > 0 and description.outputs


def test_quarter_car_names_and_units(fmus, tire, car):
    variables = {
        v.name: v for v in read_model_description(str(fmus["quarter-car"])).modelVariables
    }
    for name, unit in {
        "x": "m",
        "v": "m/s",
        "Omega": "rad/s",
        "xe": "m",
        "der(v)": "m/s^2",
    }.items():
        assert variables[name].unit == unit, name
    assert [variables[n].causality for n in ("TD", "TBmax", "alpha")] == ["input"] * 3
    assert variables["Fx"].causality == "output" and variables["Fx"].unit == "N"
    assert variables["cx"].unit == "N/m" and float(variables["cx"].start) == tire.cx
    assert variables["m"].unit == "kg" and float(variables["m"].start) == car.m


@pytest.mark.parametrize(
    ("fmi_type", "options", "bound"),
    [
        ("CoSimulation", {}, 1e-4),
        ("ModelExchange", {"solver": "CVode", "relative_tolerance": 1e-8}, 1e-5),
    ],
)
def test_quarter_car_follows_idas_on_the_hill(fmus, idas, fmi_type, options, bound):
    scenario = idas.scenario
    result = simulate_fmu(
        str(fmus["quarter-car"]),
        fmi_type=fmi_type,
        stop_time=scenario.duration,
        output_interval=H,
        input=torque_signal(scenario),
        output=["x", "v", "Fx"],
        **options,
    )
    t, x, v = result["time"], result["x"], result["v"]
    ref_x, ref_v = idas.outputs["x [m]"], idas.outputs["v [m/s]"]
    assert t[-1] == pytest.approx(scenario.duration)
    assert np.max(np.abs(np.interp(idas.t, t, x) - ref_x)) <= bound
    ours, ref = stop_position(t, x, v), stop_position(idas.t, ref_x, ref_v)
    assert ours == pytest.approx(ref, abs=1e-3)


@pytest.mark.parametrize(
    ("fmi_type", "options", "bound"),
    [
        ("CoSimulation", {}, 1e-4),
        ("ModelExchange", {"solver": "CVode", "relative_tolerance": 1e-8}, 1e-5),
    ],
)
def test_vertical_car_on_the_plane_is_the_rigid_car(fmus, fmi_type, options, bound):
    """On the plane the vertical car's travel is the rigid car's (as in
    test_vertical_hill): its FMU follows IDAS of the rigid car over the stop
    and hold (first 10 s), within the bounds of the quarter-car FMU
    (measured 5.1e-5 m and 5.4e-7 m)."""
    scenario = hill_scenario(output_step=H, release=9.0, end=10.0)
    idas = IntegratorOptions(method="idas")
    ref = simulate(scenario, tire=paper_tire(), car=paper_quarter_car(), options=idas)
    signal = torque_signal(scenario)[["time", "TD", "TBmax"]]
    result = simulate_fmu(
        str(fmus["vertical-car"]),
        fmi_type=fmi_type,
        stop_time=scenario.duration,
        output_interval=H,
        input=signal,
        output=["x"],
        **options,
    )
    x = np.interp(ref.t, result["time"], result["x"])
    assert np.max(np.abs(x - ref.outputs["x [m]"])) <= bound


def instantiate(path, tmp_path):
    """An FMU2Model of ``path`` in Model Exchange, initialized; and its variables by name."""
    description = read_model_description(str(path))
    unzipped = fmpy.extract(str(path), unzipdir=str(tmp_path / path.stem))
    fmu = FMU2Model(
        guid=description.guid,
        unzipDirectory=unzipped,
        modelIdentifier=description.modelExchange.modelIdentifier,
        instanceName="test",
    )
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.enterContinuousTimeMode()
    return fmu, {v.name: v.valueReference for v in description.modelVariables}, description


def set_point(fmu, refs, values: dict) -> None:
    fmu.setReal([refs[n] for n in values], list(values.values()))


QUARTER_CAR_POINT = {"x": 3.0, "v": 4.0, "Omega": 14.0, "xe": 0.003, "TD": 500.0, "TBmax": 300.0}
TIRE_POINT = {"xe": 0.002, "ye": -0.001, "vx": 5.0, "vy": 0.3, "Omega": 17.5, "Fz": 3000.0}
TIRE_POINT |= {"gamma": 0.02, "psi_dot": 0.1, "psie": 0.003}
POINTS = {
    "quarter-car": QUARTER_CAR_POINT,
    "tire": TIRE_POINT,
    "vertical-car": {"v": 3.0, "Omega": 10.5, "TD": 400.0},
}


@pytest.mark.parametrize("model", ["quarter-car", "tire", "vertical-car"])
def test_directional_derivatives_match_finite_differences(fmus, tmp_path, model):
    fmu, refs, description = instantiate(fmus[model], tmp_path)
    try:
        knowns = [d.variable.derivative.valueReference for d in description.derivatives]
        knowns += [v.valueReference for v in description.modelVariables if v.causality == "input"]
        unknowns = [d.variable.valueReference for d in description.derivatives]
        unknowns += [o.variable.valueReference for o in description.outputs]
        set_point(fmu, refs, POINTS[model])
        base = np.array(fmu.getReal([*knowns]))
        for j, known in enumerate(knowns):
            seed = np.zeros(len(knowns))
            seed[j] = 1.0
            analytic = np.array(fmu.getDirectionalDerivative(unknowns, knowns, list(seed)))
            step = 1e-6 * max(abs(base[j]), 1e-2)
            values = []
            for sign in (1, -1):
                fmu.setReal([known], [base[j] + sign * step])
                values.append(np.array(fmu.getReal(unknowns)))
            fmu.setReal([known], [base[j]])
            central = (values[0] - values[1]) / (2 * step)
            # truncation below 1e-6 of the column's largest entry; round-off eps*|f|/step
            roundoff = 100 * np.finfo(float).eps * np.max(np.abs(values)) / step
            atol = 1e-6 * np.max(np.abs(analytic)) + roundoff
            np.testing.assert_allclose(analytic, central, rtol=1e-5, atol=atol)
    finally:
        fmu.terminate()
        fmu.freeInstance()


def test_tire_fmu_is_the_tire_function(fmus, tmp_path, tire):
    """Outputs and derivatives at a point equal tmeasy_tire_full's in CasADi (the paper
    set has the bore data, as assumed values, so psie is a state)."""
    fmu, refs, _ = instantiate(fmus["tire"], tmp_path)
    try:
        set_point(fmu, refs, TIRE_POINT)
        p = TIRE_POINT
        out = tire_full_function(tire)(
            vx=p["vx"], vy=p["vy"], Omega=p["Omega"], Fz=p["Fz"], xe=p["xe"], ye=p["ye"],
            gamma=p["gamma"], psi_dot=p["psi_dot"], psie=p["psie"], rD=tire.r0,
            p=tire_vector(tire),
        )  # fmt: skip
        pairs = {"der(xe)": "dxe", "der(ye)": "dye", "der(psie)": "dpsie"}
        names = ["Fx", "Fy", "Mz", "Mx", "My", "Mb", "sxN", "syN", "s", *pairs]
        expected = [float(out[pairs.get(n, n)]) for n in names]
        assert expected[names.index("Mb")] != 0.0
        np.testing.assert_allclose(fmu.getReal([refs[n] for n in names]), expected, rtol=1e-12)
    finally:
        fmu.terminate()
        fmu.freeInstance()


def test_parameters_are_tunable(fmus, tmp_path, tire, car):
    """Setting cx changes the derivatives as the model with that cx does."""
    fmu, refs, _ = instantiate(fmus["quarter-car"], tmp_path)
    try:
        set_point(fmu, refs, QUARTER_CAR_POINT)
        set_point(fmu, refs, {"cx": 150_000.0})
        p = QUARTER_CAR_POINT
        state = [p["x"], p["v"], p["Omega"], p["xe"]]
        tv = tire_vector(tire)
        tv[list(model_parameter_names(tire)).index("cx")] = 150_000.0
        ode = quarter_car_function(tire)(
            state, p["TD"], p["TBmax"], hill_scenario().alpha, tv, car_vector(car)
        )[0]
        got = fmu.getReal([refs[f"der({n})"] for n in ("x", "v", "Omega", "xe")])
        np.testing.assert_allclose(got, np.array(ode).ravel(), rtol=1e-12)
    finally:
        fmu.terminate()
        fmu.freeInstance()


def test_co_simulation_follows_a_changed_parameter_and_step(fmus, tmp_path, tire, car):
    """doStep prepares the step's fixed part again after setReal of a parameter
    and after a new communication step: each doStep is the VM's step."""
    path = fmus["quarter-car"]
    description = read_model_description(str(path))
    fmu = FMU2Slave(
        guid=description.guid,
        unzipDirectory=fmpy.extract(str(path), unzipdir=str(tmp_path / "cs")),
        modelIdentifier=description.coSimulation.modelIdentifier,
        instanceName="cs",
    )
    refs = {v.name: v.valueReference for v in description.modelVariables}
    names = ("x", "v", "Omega", "xe")
    fmu.instantiate()
    try:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        set_point(fmu, refs, QUARTER_CAR_POINT)
        p, alpha = QUARTER_CAR_POINT, hill_scenario().alpha
        step, tv, t = step_function(tire), tire_vector(tire), 0.0
        set_point(fmu, refs, {"alpha": alpha})
        for cx, h in ((None, 1e-3), (150_000.0, 1e-3), (None, 5e-4)):
            if cx is not None:  # only this doStep follows a setReal of a parameter
                set_point(fmu, refs, {"cx": cx})
                tv[list(model_parameter_names(tire)).index("cx")] = cx
            before = fmu.getReal([refs[n] for n in names])
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            t += h
            expected = step(before, p["TD"], p["TBmax"], alpha, tv, car_vector(car), h)
            got = fmu.getReal([refs[n] for n in names])
            np.testing.assert_allclose(got, np.array(expected).ravel(), rtol=1e-12)
    finally:
        fmu.terminate()
        fmu.freeInstance()


def test_unwritable_path_exits_2(tmp_path, capsys):
    """One line on stderr naming the path, and no file (the command line
    checks --out before anything is built; build_fmu checks it too)."""
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    for out in (blocker / "x.fmu", tmp_path / "missing" / "x.fmu"):
        assert main(["fmu", "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert str(out.parent) in err and len(err.strip().splitlines()) == 1
        assert not out.exists()
    assert main(["fmu", "--out", str(tmp_path / "x.zip")]) == 2
    assert "must end in .fmu" in capsys.readouterr().err


def test_build_fmu_refuses_a_missing_folder(tmp_path, tire):
    with pytest.raises(ParameterError, match="does not exist"):
        build_fmu(tmp_path / "missing" / "x.fmu", tire_model(tire))


def test_without_fmpy_exits_2_naming_it(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "fmpy", None)
    assert main(["fmu", "--out", str(tmp_path / "x.fmu")]) == 2
    assert "pip install fmpy" in capsys.readouterr().err
    assert not (tmp_path / "x.fmu").exists()


def test_cli_json_names_the_variables(tmp_path, capsys):
    out = tmp_path / "tire.fmu"
    assert main(["fmu", "--out", str(out), "--model", "tire", "--json", "--set", "cx=150000"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["inputs"] == ["vx", "vy", "Omega", "Fz", "rD", "gamma", "psi_dot"]
    assert summary["states"] == ["xe", "ye", "psie"]
    assert summary["outputs"] == ["Fx", "Fy", "Mz", "Mx", "My", "sxN", "syN", "s", "Mb"]
    variables = {v.name: v for v in read_model_description(str(out)).modelVariables}
    assert float(variables["cx"].start) == 150_000.0


def test_tire_without_bore_data_has_no_torsion_state(tire):
    """Without c_psi, d_psi the tire FMU is the moment Function: no psie, no psi_dot, no Mb."""
    import dataclasses

    kept = tuple(a for a in tire.assumed if a not in ("c_psi", "d_psi"))
    model = tire_model(dataclasses.replace(tire, c_psi=None, d_psi=None, assumed=kept))
    assert [v.name for v in model.states] == ["xe", "ye"]
    assert [v.name for v in model.inputs][-1] == "gamma"
    assert [v.name for v in model.outputs] == ["Fx", "Fy", "Mz", "Mx", "My", "sxN", "syN", "s"]


def _integrator_model(sample_s=0.01):
    """A sampled discrete integrator: s0 = u at the first sample, s += k*u*Ts; y = (s, k*u)."""
    import casadi as ca

    from tmeasy_sym.fmu.models import Variable
    from tmeasy_sym.fmu.sampled import SampledModel

    s, u, p = ca.SX.sym("s"), ca.SX.sym("u"), ca.SX.sym("p")
    return SampledModel(
        identifier="sampled_integrator",
        description="a discrete integrator",
        inputs=(Variable(name="u", unit="m/s", start=1.0),),
        outputs=(Variable(name="y", unit="m"), Variable(name="rate", unit="m/s")),
        parameters=(Variable(name="k", start=2.0),),
        sample_s=sample_s,
        init=ca.Function("init", [u, p], [u]),
        step=ca.Function("step", [s, u, p], [s + p * u * sample_s, ca.vertcat(s, p * u)]),
    )


def test_sampled_fmu_steps_whole_samples_and_resets(tmp_path, capsys):
    """tmeasy_sym.fmu.sampled on a discrete integrator: one step per sample, the state in
    the instance, a reset, and a step of no whole number of samples refused."""
    from fmpy import extract
    from fmpy.fmi1 import FMICallException

    from tmeasy_sym.fmu.sampled import build_sampled_fmu

    path = build_sampled_fmu(tmp_path / "integrator.fmu", _integrator_model())
    assert validate_fmu(str(path)) == []
    description = read_model_description(str(path))
    assert description.modelExchange is None and description.defaultExperiment.stepSize == "0.01"
    vr = {v.name: v.valueReference for v in description.modelVariables}
    fmu = FMU2Slave(
        guid=description.guid,
        unzipDirectory=extract(str(path), str(tmp_path / "unzipped")),
        modelIdentifier=description.coSimulation.modelIdentifier,
        instanceName="integrator",
    )
    fmu.instantiate()
    try:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.setReal([vr["u"]], [3.0])
        fmu.doStep(0.0, 0.03)  # three samples: s0 = 3, then 3 + 3 * (2 * 3 * 0.01)
        assert fmu.getReal([vr["y"], vr["rate"]]) == pytest.approx([3.0 + 2 * 0.06, 6.0])
        capsys.readouterr()
        with pytest.raises(FMICallException):
            fmu.doStep(0.03, 0.015)
        assert "not a multiple of the sample time 0.01 s" in capsys.readouterr().out
        fmu.reset()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.setReal([vr["k"]], [1.0])
        fmu.doStep(0.0, 0.01)
        assert fmu.getReal([vr["y"]]) == [1.0]  # s0 = u = 1 (the start) after the reset
    finally:
        fmu.terminate()
        fmu.freeInstance()


def test_sampled_model_must_fit_its_variables(tmp_path):
    import dataclasses

    from tmeasy_sym.fmu.sampled import build_sampled_fmu

    model = _integrator_model()
    bad = dataclasses.replace(model, parameters=())
    with pytest.raises(ParameterError, match=r"init inputs \[1, 1\] must be \[1, 0\]"):
        build_sampled_fmu(tmp_path / "x.fmu", bad)
    with pytest.raises(ParameterError, match="sample_s"):
        build_sampled_fmu(tmp_path / "x.fmu", dataclasses.replace(model, sample_s=0.0))
    assert not (tmp_path / "x.fmu").exists()
