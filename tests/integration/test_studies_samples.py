"""The hill's samples by the compiled RODAS (studies.samples) against the IDAS chain."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

from studies.batch import hill_batch
from studies.chain import sample_phases
from studies.events import grid_events
from studies.options import SensitivityOptions, model_vector
from studies.samples import RodasChain, samples_function
from tmeasy_sym.codegen.generate import find_compiler
from tmeasy_sym.errors import ParameterError, SimulationError
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.sim.hill import hill_scenario
from tmeasy_sym.sim.simulation import simulate

needs_cc = pytest.mark.skipif(find_compiler() is None, reason="no C compiler")
TIRE, CAR = paper_tire(), paper_quarter_car()
AUTO, IDAS = SensitivityOptions(), SensitivityOptions(method="idas")
#: RODAS and IDAS at reltol 1e-10 agree to 3e-10 relative on the outputs (measured);
#: the bound leaves room for other compilers and BLAS, far below any study's noise.
REL = 1e-7


def points():
    return [(dataclasses.replace(TIRE, vN=TIRE.vN * f), CAR) for f in (0.8, 1.25)]


def guesses(tire=TIRE, car=CAR):
    scenario = hill_scenario()
    g, _ = grid_events(simulate(scenario, tire=tire, car=car))
    labels = tuple(sorted(g, key=g.get))
    times = np.array([g[k] for k in labels])
    return scenario, times, sample_phases(scenario, times)


@needs_cc
def test_rodas_samples_equal_the_idas_chain_at_the_same_times():
    scenario, times, phases = guesses()
    P = np.column_stack([model_vector(t, c) for t, c in points()])
    T = np.column_stack([times, times + 1e-3])  # any times of the same phases
    rodas = samples_function(TIRE, scenario, phases, AUTO, 2)
    assert isinstance(rodas, RodasChain)
    fast, slow = rodas(P, T), samples_function(TIRE, scenario, phases, IDAS, 2)(P, T)
    assert fast.shape == slow.shape == (7, 2 * len(times))
    # per row (x, v, Omega, ..., dv/dt) in its SI unit; Omega of the locked wheel is ~1e-17
    scale = np.maximum(np.max(np.abs(slow), axis=1, keepdims=True), 1.0)
    assert np.max(np.abs(fast - slow) / scale) < REL
    one = rodas(P[:, 0], T[:, 0])  # one column as the unmapped chain takes it
    assert np.array_equal(one, fast[:, : len(times)])


@needs_cc
@pytest.mark.parametrize("parameters", [(), ("vN", "cx")])
def test_hill_batch_outputs_and_derivatives_do_not_depend_on_the_path(parameters):
    fast = hill_batch(points(), parameters=parameters, options=AUTO, progress=False)
    slow = hill_batch(points(), parameters=parameters, options=IDAS, progress=False)
    for a, b in zip(fast, slow, strict=True):
        assert a.events.labels == b.events.labels and a.events.crossings == b.events.crossings
        for key, value in b.values.items():
            assert a.values[key] == pytest.approx(value, rel=REL)
        for key, value in b.derivatives.items():  # IDAS forward sensitivities in both
            assert np.allclose(a.derivatives[key], value, rtol=1e-5, atol=1e-12)
    # RODAS needs fewer Newton steps (its samples move less with the cuts), never more
    pairs = zip(fast, slow, strict=True)
    assert all(a.events.newton_iterations <= b.events.newton_iterations for a, b in pairs)


def test_without_a_compiler_the_samples_are_idas(monkeypatch):
    import tmeasy_sym.codegen.variable_step as vs

    def no_compiler(*args, **kwargs):
        raise ParameterError("CC", None, "no C compiler found (cc, gcc, clang)")

    monkeypatch.setattr(vs, "compiled_library", no_compiler)
    monkeypatch.setattr(vs, "_STEPS", vs.keyed_cache("rodas integrators (test)"))
    scenario, times, phases = guesses()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no compiler: silent, as simulate()
        samples = samples_function(TIRE, scenario, phases, AUTO)
    assert not isinstance(samples, RodasChain)
    expected = samples_function(TIRE, scenario, phases, IDAS)(model_vector(TIRE, CAR), times)
    assert np.array_equal(samples(model_vector(TIRE, CAR), times), expected)


def test_a_kernel_that_does_not_build_is_noted_once_and_idas_runs(monkeypatch):
    import tmeasy_sym.codegen.variable_step as vs
    from tmeasy_sym.codegen.kernel_cache import KernelBuildError, KernelFallbackWarning

    def broken(name, *args, **kwargs):
        raise KernelBuildError(f"compiling kernel {name} failed: test", ("entry", "test"))

    scenario, times, phases = guesses()  # before the break: simulate() would note it first
    monkeypatch.setattr(vs, "compiled_library", broken)
    monkeypatch.setattr(vs, "_STEPS", vs.keyed_cache("rodas integrators (test)"))
    monkeypatch.setattr("tmeasy_sym.codegen.kernel_cache._NOTES", vs.keyed_cache("notes (test)"))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        first = samples_function(TIRE, scenario, phases, AUTO)
        samples_function(TIRE, scenario, phases, AUTO)
    notes = [w for w in caught if issubclass(w.category, KernelFallbackWarning)]
    assert len(notes) == 1 and "RODAS" in str(notes[0].message)
    assert not isinstance(first, RodasChain)
    assert np.all(np.isfinite(first(model_vector(TIRE, CAR), times)))


@needs_cc
def test_a_rodas_failure_names_the_method_and_the_phase():
    scenario, times, phases = guesses()
    options = SensitivityOptions(max_num_steps=5)
    samples = samples_function(TIRE, scenario, phases, options)
    with pytest.raises(SimulationError, match=r"RODAS failed in phase .*max_num_steps"):
        samples(model_vector(TIRE, CAR), times)


def test_unknown_methods_are_refused():
    from studies.gsa import make_study

    with pytest.raises(ParameterError) as info:
        SensitivityOptions(method="rodas")
    assert info.value.field == "method"
    with pytest.raises(ParameterError):
        make_study(method="morris", outputs=["creep_velocity_mm_s"], params=["vN"],
                   tire=TIRE, car=CAR, n=2, hill_method="cvodes")  # fmt: skip
