"""The whole force and moment set in one Function (tmeasy_tire_full).

It must equal its parts exactly: the moments of ``tire_moment_function`` and the
bore torque of ``bore_function`` fed with the same state's slips and patch
length; be finite with finite Jacobians at stand-still (Omega = v = psi_dot = 0)
and at Fz = 0; and its Jacobian must match central differences.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from tmeasy_sym.model.bore import bore_function
from tmeasy_sym.model.functions import (
    FULL_INPUTS,
    MOMENT_OUTPUTS,
    tire_full_function,
    tire_moment_function,
    tire_vector,
)
from tmeasy_sym.params.sets import paper_tire
from tmeasy_sym.params.tires import load_tire

ARGS = FULL_INPUTS[:-1]
ROLLING = dict(vx=12.0, vy=0.6, Omega=26.0, xe=0.003, ye=-0.002, gamma=0.03, psi_dot=0.2)


def tire_of(name: str):
    return paper_tire() if name == "paper" else load_tire(name)


@pytest.mark.parametrize("name", ["paper", "hmmwv", "suv-converted"])
def test_full_function_equals_its_parts(name):
    tire = tire_of(name)
    p = tire_vector(tire)
    point = {**ROLLING, "Fz": 1.1 * tire.FzN, "psie": 0.004, "rD": 0.95 * tire.r0}
    full = tire_full_function(tire)(**point, p=p)
    moments = tire_moment_function(tire)(
        **{k: point[k] for k in ("vx", "vy", "Omega", "Fz", "xe", "ye", "gamma", "rD")}, p=p
    )
    for key in MOMENT_OUTPUTS:
        assert float(full[key]) == float(moments[key]), key
    L = tire.patch_length if tire.patch_length is not None else float(moments["L"])
    bore = bore_function(tire)(
        psi_dot=point["psi_dot"],
        Omega=point["Omega"],
        gamma=point["gamma"],
        Fz=point["Fz"],
        psie=point["psie"],
        rD=point["rD"],
        L=L,
        sxN=moments["sxN"],
        syN=moments["syN"],
        p=p,
    )
    for key in ("Mb", "dpsie", "sB", "RB"):
        assert float(full[key]) == pytest.approx(float(bore[key]), rel=1e-14, abs=1e-300), key
    assert float(full["Mb"]) != 0.0


def _stacked(tire):
    F = tire_full_function(tire)
    x = ca.SX.sym("x", len(ARGS))
    p = ca.SX.sym("p", F.size1_in(len(ARGS)))
    out = ca.vertcat(*F(*ca.vertsplit(x), p))
    return ca.Function("f", [x, p], [out]), ca.Function("J", [x, p], [ca.jacobian(out, x)])


@pytest.mark.parametrize("name", ["paper", "hmmwv"])
@pytest.mark.parametrize("Fz_factor", [1.0, 0.0])
def test_finite_with_finite_jacobian_at_standstill(name, Fz_factor):
    tire = tire_of(name)
    f, J = _stacked(tire)
    x = np.zeros(len(ARGS))
    x[ARGS.index("Fz")] = Fz_factor * tire.FzN
    x[ARGS.index("rD")] = tire.r0
    assert np.all(np.isfinite(np.array(f(x, tire_vector(tire)))))
    assert np.all(np.isfinite(np.array(J(x, tire_vector(tire)))))


@pytest.mark.parametrize("name", ["hmmwv", "suv-converted"])
def test_jacobian_matches_central_differences(name):
    tire = tire_of(name)
    f, J = _stacked(tire)
    p = tire_vector(tire)
    point = {**ROLLING, "Fz": 1.1 * tire.FzN, "psie": 0.004, "rD": 0.95 * tire.r0}
    for scale in (1.0, 0.05):  # rolling, and slowly rolling near stand-still
        x = np.array([point[k] * (scale if k in ("vx", "vy", "Omega") else 1.0) for k in ARGS])
        exact = np.array(J(x, p))
        steps = 1e-6 * np.maximum(np.abs(x), 1e-2)
        for j, h in enumerate(steps):
            e = np.zeros_like(x)
            e[j] = h
            fd = (np.array(f(x + e, p)) - np.array(f(x - e, p))).ravel() / (2 * h)
            rows = np.maximum(np.abs(np.array(f(x, p))).ravel(), 1.0)
            np.testing.assert_allclose(exact[:, j] / rows, fd / rows, atol=1e-6, err_msg=ARGS[j])
