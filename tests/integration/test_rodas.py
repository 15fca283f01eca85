"""The compiled variable-step RODAS integrator against IDAS (tmeasy_sym.codegen.variable_step)."""

from __future__ import annotations

import numpy as np
import pytest

from tmeasy_sym.codegen.generate import find_compiler
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.sim.hill import hill_scenario
from tmeasy_sym.sim.scenario import IntegratorOptions
from tmeasy_sym.sim.simulation import intervals, simulate

pytestmark = pytest.mark.skipif(find_compiler() is None, reason="no C compiler")


def hill(method, reltol=1e-8, abstol=1e-10):
    options = IntegratorOptions(method=method, reltol=reltol, abstol=abstol)
    return simulate(hill_scenario(), tire=paper_tire(), car=paper_quarter_car(), options=options)


def test_rodas_follows_idas_on_the_hill_within_a_micrometre():
    idas, rodas = hill("idas"), hill("rodas")
    assert np.array_equal(idas.t, rodas.t)
    # the benchmark's bound: every contender within 1e-6 m of the others (1.5e-8 m measured)
    assert np.max(np.abs(rodas.outputs["x [m]"] - idas.outputs["x [m]"])) < 1e-6
    assert np.max(np.abs(rodas.outputs["v [m/s]"] - idas.outputs["v [m/s]"])) < 1e-5
    assert np.max(np.abs(rodas.outputs["Fx [N]"] - idas.outputs["Fx [N]"])) < 1.0


def test_rodas_converges_as_the_tolerance_shrinks():
    """The error against a tight IDAS run falls with the tolerance (a wrong
    coefficient of the method leaves an error that does not)."""
    reference = hill("idas", 1e-11, 1e-13).outputs["x [m]"]
    errors = [
        np.max(np.abs(hill("rodas", rtol, rtol / 100).outputs["x [m]"] - reference))
        for rtol in (1e-5, 1e-7, 1e-9)
    ]
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-7


def test_rodas_takes_the_phases_step_limit():
    result = simulate(
        hill_scenario(),
        tire=paper_tire(),
        car=paper_quarter_car(),
        options=IntegratorOptions(method="rodas", max_num_steps=50),
        throw=False,
    )
    assert not result.success and "max_num_steps" in result.message


def test_a_later_phase_that_fails_leaves_the_grid_up_to_its_start():
    """The phases write one grid in place; a failure keeps the phases before it, as IDAS does."""
    tire, car, scenario = paper_tire(), paper_quarter_car(), hill_scenario()
    full = simulate(scenario, tire=tire, car=car, options=IntegratorOptions(method="rodas"))
    steps = [p["nsteps"] + p["netfails"] for p in full.stats["phases"]]
    limit = steps[1] + 1  # 'roll back' and 'drive' pass, 'brake and hold' does not
    assert limit <= steps[2] and max(steps[:2]) < limit
    options = IntegratorOptions(method="rodas", max_num_steps=limit)
    cut = simulate(scenario, tire=tire, car=car, options=options, throw=False)
    assert not cut.success and "phase 'brake and hold'" in cut.message
    n = cut.t.size
    assert n == 1 + sum(intervals(scenario)[:2])
    np.testing.assert_array_equal(cut.t, full.t[:n])
    for name, values in cut.states.items():
        np.testing.assert_array_equal(values, full.states[name][:n])
    for name in ("TD [N m]", "TBmax [N m]", "Fx [N]"):
        np.testing.assert_array_equal(cut.outputs[name], full.outputs[name][:n])
    assert [p["phase"] for p in cut.stats["phases"]] == ["roll back", "drive", "brake and hold"]


def test_the_default_is_rodas_where_it_builds_and_says_so(capsys):
    from tmeasy_sym.cli.main import main

    assert IntegratorOptions().method == "auto"
    result = simulate(hill_scenario(), tire=paper_tire(), car=paper_quarter_car())
    assert result.stats["method"] == "rodas"
    assert {p["method"] for p in result.stats["phases"]} == {"rodas"}
    for argv, method in ((["hill"], "rodas"), (["hill", "--method", "idas"], "idas")):
        assert main([*argv, "--json"]) == 0
        assert __import__("json").loads(capsys.readouterr().out)["method"] == method


def test_unknown_method_is_refused():
    with pytest.raises(ParameterError) as info:
        IntegratorOptions(method="lsoda")
    assert info.value.field == "method"


def test_without_a_compiler_auto_is_idas(monkeypatch):
    import tmeasy_sym.codegen.variable_step as vs

    def no_compiler(*args, **kwargs):
        raise ParameterError("CC", None, "no C compiler found (cc, gcc, clang)")

    monkeypatch.setattr(vs, "compiled_library", no_compiler)
    monkeypatch.setattr(vs, "_STEPS", vs.keyed_cache("rodas integrators (test)"))
    result = hill("auto")
    assert {p["method"] for p in result.stats["phases"]} == {"idas"}
    assert result.stats["method"] == "idas"
    with pytest.raises(ParameterError):
        hill("rodas")


def test_the_same_generator_serves_the_vertical_car():
    """RODAS of the vertical car (8 states) on the plane hill follows its IDAS run."""
    from tmeasy_sym.params.sets.rill_hirschberg_2009_vertical import car, tire
    from tmeasy_sym.road.surfaces import Plane
    from tmeasy_sym.sim.vertical_simulation import simulate_vertical

    runs = {
        method: simulate_vertical(
            hill_scenario(),
            Plane(slope_deg=15.0),
            tire=tire(),
            car=car(),
            options=IntegratorOptions(method=method),
        )
        for method in ("idas", "rodas")
    }
    assert {p["method"] for p in runs["rodas"].stats["phases"]} == {"rodas"}
    x = {m: r.outputs["x [m]"] for m, r in runs.items()}
    assert np.max(np.abs(x["rodas"] - x["idas"])) < 1e-6  # 3.7e-8 m measured
