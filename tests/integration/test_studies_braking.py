"""Post-optimal sensitivities of the braking OCP against warm-started re-solves."""

from __future__ import annotations

import dataclasses

import pytest

pytest.importorskip("ocp.problems.braking.solve")

from studies.braking import braking_problem, braking_sensitivities, nlp_parameter_names
from studies.braking_sweep import braking_sweep, resolve_differences
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire

NAMES = ("vN", "cx", "FxM", "m")


@pytest.fixture(scope="module")
def paper():
    return paper_tire(), paper_quarter_car()


@pytest.fixture(scope="module")
def optimum(paper):
    tire, car = paper
    return braking_sensitivities(tire=tire, car=car, parameters=NAMES)


def test_post_optimal_derivatives_match_re_solves(paper, optimum):
    tire, car = paper
    # Re-solves warm-started from the optimum; IPOPT's tol 1e-8 on the scaled
    # objective (~1) is 2.5e-7 m, against 2*h*|dD/dp|*p >= 5e-7 m at h = 1e-3
    # for dD/dvN: the check is good to about 1e-3 relative only with tol 1e-10.
    from ocp.core.options import SolverOptions

    fd = resolve_differences(tire=tire, car=car, parameters=NAMES, solver=SolverOptions(tol=1e-10))
    for name in NAMES:
        assert optimum.derivative("stopping_distance_m", name) == pytest.approx(fd[name], rel=1e-3)


def test_stopping_distance_is_near_the_point_mass_bound(optimum):
    out = optimum.outputs["stopping_distance_m"]
    bound = 20.0**2 / (2 * 3200.0 / 400.0)  # v0^2/(2*FxM/m) = 25 m
    assert bound <= out.value <= 1.03 * bound
    # Point mass: d = m*v0^2/(2*FxM): elasticities -1 in FxM and +1 in m.
    assert out.elasticities["FxM"] == pytest.approx(-1.0, abs=0.05)
    assert out.elasticities["m"] == pytest.approx(1.0, abs=0.05)
    assert optimum.stats["iterations"] < 200


def test_warm_started_sweep_and_unknown_names(paper):
    tire, car = paper
    points = [(dataclasses.replace(tire, cx=v), car) for v in (150e3, 250e3)]
    distance, derivative = braking_sweep(points, "cx", progress=False)
    assert distance.shape == derivative.shape == (2,)
    # The secant between the two points lies between the end-point derivatives (convexity
    # not assumed: only that it is the same order and sign as their mean).
    secant = (distance[1] - distance[0]) / 100e3
    assert secant == pytest.approx(derivative.mean(), rel=0.5)
    assert "v0" in nlp_parameter_names(tire)
    with pytest.raises(ParameterError, match="bogus"):
        braking_sensitivities(tire=tire, car=car, parameters=("bogus",))
    with pytest.raises(ParameterError, match="wheelbase"):
        braking_problem(wheelbase=2.5)


def test_sensitivity_command_has_the_braking_part(capsys):
    import json

    from tmeasy_sym.cli.main import main

    assert main(["sensitivity", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    out = summary["braking"]["stopping_distance_m"]
    assert {"value", "d_dvN", "d_dcx"} <= set(out)
    assert 25.0 <= out["value"] <= 25.75
    assert out["d_dcx"] < 0  # a stiffer tire builds up its force sooner
