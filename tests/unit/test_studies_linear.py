"""The linearized hold differentiated through the creep equilibrium, against finite differences."""

from __future__ import annotations

import dataclasses

import pytest

from studies.finite_differences import with_value
from studies.linear import linearized_hold
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.sim.hill import hold_linearization

NAMES = ("vN", "cx", "dx", "dFx0", "m")


def _reference(tire, car):
    lin = hold_linearization(tire, car, alpha_deg=15.0, TBmax=2000.0)
    pair = lin.eigenvalues[abs(lin.eigenvalues.imag).argmax()]
    return {
        "linearized_frequency_hz": lin.frequency_hz,
        "decay_rate_1_s": -pair.real,
        "damping_ratio": lin.damping_ratio,
    }


@pytest.mark.parametrize("vN", [0.05, 0.002])
def test_eigenvalue_derivatives_match_central_differences(vN):
    tire, car = dataclasses.replace(paper_tire(), vN=vN), paper_quarter_car()
    values, derivatives = linearized_hold(
        tire, car, alpha_deg=15.0, TBmax=2000.0, parameters=NAMES
    )
    reference = _reference(tire, car)
    for key, value in values.items():
        assert value == pytest.approx(reference[key], rel=1e-10)
    # The creep state is solved to 1e-14, so the step error O(h^2) dominates: h = 1e-4.
    for j, name in enumerate(NAMES):
        p = getattr(tire, name, None) or getattr(car, name)
        h = 1e-4 * p
        plus = _reference(*with_value(tire, car, name, p + h))
        minus = _reference(*with_value(tire, car, name, p - h))
        for key in values:
            fd = (plus[key] - minus[key]) / (2 * h)
            assert derivatives[key][j] == pytest.approx(
                fd, rel=1e-5, abs=1e-9 * abs(values[key] / p)
            )
