"""Cached integrators and solvers called from 4 threads at once give the serial results.

One IDAS integrator or IPOPT solver called from several threads at once fails or
crashes the process (measured: casadi 3.8); the cached ones are held under
tmeasy_sym.cache.call_lock while called.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace

import numpy as np

from ocp.core.options import TranscriptionOptions
from ocp.problems.braking.problem import BrakingProblem
from ocp.problems.braking.solve import solve_mesh
from tests.conftest import hmmwv_like_tire
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.sim.hill import hill_scenario
from tmeasy_sym.sim.simulation import simulate

THREADS = 4


def _in_threads(jobs):
    with ThreadPoolExecutor(max_workers=THREADS) as pool:
        return list(pool.map(lambda job: job(), jobs))


def test_simulate_from_four_threads_matches_the_serial_run():
    car = paper_quarter_car()
    # two tire structures (and two value sets of one), so threads share integrators
    tires = [paper_tire(), replace(paper_tire(), cx=150_000.0), hmmwv_like_tire(r0=0.3)]
    scenario = hill_scenario(end=20.0, release=18.0)
    cases = [tires[k % len(tires)] for k in range(3 * THREADS)]

    def job(tire):
        return lambda: simulate(scenario, tire=tire, car=car)

    serial = [job(t)() for t in cases]
    threaded = _in_threads([job(t) for t in cases])
    for a, b in zip(serial, threaded, strict=True):
        np.testing.assert_array_equal(a.t, b.t)
        for key in a.states:
            np.testing.assert_allclose(b.states[key], a.states[key], rtol=1e-12, atol=1e-14)


def test_braking_ocp_from_four_threads_matches_the_serial_run():
    tire, car = paper_tire(), paper_quarter_car()
    transcription = TranscriptionOptions(nodes=20)
    problems = [BrakingProblem(v0=v0, slope_deg=s) for v0 in (10.0, 20.0) for s in (0.0, 5.0)]

    def job(problem):
        return lambda: solve_mesh(problem, tire=tire, car=car, transcription=transcription)

    serial = [job(p)() for p in problems]
    threaded = _in_threads([job(p) for p in problems])
    for a, b in zip(serial, threaded, strict=True):
        assert b.stopping_distance_m == a.stopping_distance_m
        np.testing.assert_array_equal(b.stats["w"], a.stats["w"])
