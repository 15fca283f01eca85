"""The transcription's moving bound values and its forward-turning constraint by hand."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from ocp.core.slip import SIGMA_MAX
from ocp.problems.braking.scaling import nlp_parameter_layout
from ocp.problems.braking.transcription import bound_terms, build_nlp
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire


def test_bound_terms_by_hand():
    # sigma_lock: a wheel locked at 2 v0 has |sxN| = 2 v0/vN = 2*20/0.1 = 400, scaled
    # by sigma = 0.25: 1600.  sigma_max: SIGMA_MAX/hx = 0.9/2 = 0.45, scaled: 1.8.
    out = bound_terms({"v": 20.0, "vN": 0.1, "sigma": 0.25, "hx": 2.0})
    assert SIGMA_MAX == 0.9
    assert float(out["sigma_lock"]) == pytest.approx(1600.0, rel=1e-14)
    assert float(out["sigma_max"]) == pytest.approx(1.8, rel=1e-14)


def test_forward_turning_constraint_by_hand():
    """g's last d*N - 1 entries are v + sigma*vN >= 0 (Omega >= 0) in scaled form:
    v_s + sigma_s*(sigma_ref*vN/v0), at every collocation point but the last."""
    tire, car = paper_tire(), paper_quarter_car()
    nodes, degree = 3, 3
    nlp, layout, _ = build_nlp(tire, False, nodes, degree, (0.0, 0.0), 0.0)
    P = nlp_parameter_layout(tire).pack(
        problem={"v0": 20.0, "alpha": 0.0, "TBmax": 3000.0, "rate": 0.0}, tire=tire, car=car
    )
    nz = degree * nodes
    Z = np.zeros((layout.states, nz))
    Z[1], Z[2] = 0.5, -np.linspace(0.2, 1.0, nz)  # v = v0/2; braking slips, sigma <= 0
    w = layout.join(1.0, (0.0, 0.0), Z, np.zeros(nodes))
    g = np.array(ca.Function("g", [nlp["x"], nlp["p"]], [nlp["g"]])(w, P)).ravel()
    # paper tire at Fz = FzN (m g on the level): hx = 1, sigma_ref = sxM = 0.1, vN = 0.05
    factor = 0.1 * 0.05 / 20.0
    np.testing.assert_allclose(g[-(nz - 1) :], 0.5 + Z[2, :-1] * factor, rtol=1e-12)
