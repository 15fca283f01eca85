"""The parity mode's trail and radius weight against tests/chrono8_reference.py.

The reference is an independent float transcription of Chrono 8's ``tmy_tireoff``
trail (at the physical lateral slip, sy0 and syE scaled by mu/mu0, nL0 not),
its load-linear trail data and its load-dependent rolling-radius weight.  The
model's functions (tmeasy_sym.model.moments) serve both conventions; here they
are evaluated on the three shipped Chrono sets under convention="chrono8",
without smoothing (eps_s = 0), on a grid of slips and loads, at 1e-9 relative.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tests import chrono8_reference as ref
from tmeasy_sym.model.moments import normalized_trail as model_trail
from tmeasy_sym.model.moments import radius_weight, trail_values
from tmeasy_sym.params.layout import TireValues
from tmeasy_sym.params.tires import load_tire

SETS = ("hmmwv", "hmmwv-converted", "suv-converted")
LOADS = (0.25, 0.5, 1.0, 1.37, 2.0, 2.6)  # times FzN


def chrono8(name: str, mu_ratio: float = 1.0):
    tire = load_tire(name)
    return dataclasses.replace(
        tire, convention="chrono8", eps_s=0.0, eps_v=0.0, mu=mu_ratio * tire.mu0
    )


def close(a: float, b: float, floor: float = 1e-12) -> bool:
    return abs(a - b) <= 1e-9 * max(abs(b), floor)


@pytest.mark.parametrize("mu_ratio", [1.0, 0.55])
@pytest.mark.parametrize("name", SETS)
def test_trail_matches_chrono8(name, mu_ratio):
    tire = chrono8(name, mu_ratio)
    tv = TireValues.numeric(tire)
    for q in LOADS:
        Fz = q * tire.FzN
        expected = ref.trail_parameters(
            Fz,
            tire.FzN,
            (tire.nL0, tire.nL0_2),
            (tire.sy0, tire.sy0_2),
            (tire.syE, tire.syE_2),
            muscale=mu_ratio,
        )
        ours = [float(v) for v in trail_values(tv, Fz)]
        assert all(close(a, b) for a, b in zip(ours, expected, strict=True)), (q, ours, expected)
        sy0, syE = expected[1], expected[2]
        slips = [0.0, 1e-6, 0.3 * sy0, sy0, 0.5 * (sy0 + syE), 0.999 * syE, syE, 2 * syE]
        for sy in [s * sign for s in slips for sign in (1, -1)]:
            a = float(model_trail(sy, *ours))
            b = ref.normalized_trail(sy, *expected)
            assert close(a, b, floor=abs(expected[0])), (q, sy, a, b)


@pytest.mark.parametrize("name", SETS)
def test_radius_weight_matches_chrono8(name):
    tire = chrono8(name)
    assert tire.rD_weight_2 is not None  # every shipped Chrono set gives both weights
    tv = TireValues.numeric(tire)
    for q in np.linspace(0.1, 3.0, 30):
        Fz = q * tire.FzN
        a = float(radius_weight(tv, Fz))
        b = ref.radius_weight(Fz, tire.FzN, tire.rD_weight, tire.rD_weight_2)
        assert close(a, b), (q, a, b)
