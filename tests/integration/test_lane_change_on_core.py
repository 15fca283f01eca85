"""The double lane change described on the core (ocp.problems.lane_change.on_core) is the
lane change's own NLP: at the own optimum the core's NLP is feasible with the same
objective, and the core solved from there stays at it.

A coarse mesh (about 35 intervals placed in X) keeps it short; the own NLP's
compiled kernel is the one the lane change's and the two-track stop's tests load
(their xdist group).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from ocp.core import CoreSolver
from ocp.core.limits import V0_MAX, V0_MIN
from ocp.core.two_track import numeric_vehicle, vehicle_solver_options
from ocp.problems.lane_change.course import gate_violation, mesh_points
from ocp.problems.lane_change.nlp import path_guess
from ocp.problems.lane_change.on_core import answer_guess_of, lane_change_ocp
from ocp.problems.lane_change.result import answer, trajectories
from ocp.problems.lane_change.solve import (
    GUESS_SPEED,
    LaneChangeProblem,
    case_of,
    lane_change_solver,
)
from tmeasy_sym.model.vehicle_loads import WHEELS
from tmeasy_sym.params.tires import load_tire
from tmeasy_sym.params.vehicles import load_vehicle

NODES = 24


@pytest.fixture(scope="module")
def own():
    """The own NLP's max-entry-speed optimum on the coarse mesh, from the centre path."""
    tire, vehicle = load_tire("hmmwv"), load_vehicle("hmmwv")
    problem = LaneChangeProblem()
    case = case_of(problem, tire, vehicle)
    pts = mesh_points(case.course, case.body, NODES)
    bs = lane_change_solver(tire, case.course, case.body, pts, problem.objective, 0.0,
                            vehicle_solver_options())  # fmt: skip
    sc, vp = bs.numeric_scales(case.P), numeric_vehicle(vehicle)
    w0 = path_guess(bs.layout, case.course, pts, GUESS_SPEED * case.v_ref, sc, vp)
    w, stats = bs.solve(case.P, w0, (V0_MIN, V0_MAX), vehicle.delta_max)
    result = answer(bs, case, w, stats, True, str(stats["return_status"]), problem, tire,
                    vehicle, sc, vp)  # fmt: skip
    assert stats["return_status"] == "Solve_Succeeded"
    nlp = bs.ipopt.nlp
    f = float(ca.Function("f", [nlp["x"], nlp["p"]], [nlp["f"]])(w, case.P))
    t, out, _ = trajectories(bs, case, w, sc, vp, tire)
    ocp, tr = lane_change_ocp(problem.objective, tire, vehicle, case, pts)
    return {"result": result, "f": f, "guess": answer_guess_of(t, out), "ocp": ocp, "tr": tr,
            "case": case, "vp": vp}  # fmt: skip


def test_the_core_nlp_at_the_own_optimum_is_feasible_with_its_objective(own):
    core = CoreSolver(own["ocp"], own["tr"], vehicle_solver_options(jit=False))
    P = np.asarray(own["case"].P, dtype=float)
    w = core.initial(own["guess"])
    nlp = core.nlp
    f, g = (np.array(v).ravel() for v in ca.Function("fg", [nlp["x"], nlp["p"]],
                                                       [nlp["f"], nlp["g"]])(w, P))  # fmt: skip
    b = core.bounds.at(P)
    assert f[0] == pytest.approx(own["f"], rel=1e-10)
    violation = np.maximum(b["lbg"] - g, g - b["ubg"])
    at = g.size - core.bounds.rows.lower().size
    for name, lo, _ in core.bounds.rows.blocks:
        if name == "algebraic start":  # the core's own rows (ax, ay at t = 0), not the NLP's
            violation[at : at + lo.size] = 0.0
        at += lo.size
    assert violation.max() < 1e-6
    assert np.all(w >= b["lbx"] - 1e-9) and np.all(w <= b["ubx"] + 1e-9)


def test_the_core_solved_from_the_own_optimum_stays_there(own):
    core = CoreSolver(own["ocp"], own["tr"], vehicle_solver_options(jit=False))
    sol = core.solve(own["guess"])
    assert sol.success, sol.message
    entry = sol.state("vx")[0]
    assert entry == pytest.approx(own["result"].entry_speed_m_s, rel=1e-8)
    X, Y, psi = sol.state("X"), sol.state("Y"), sol.state("psi")
    course, body = own["case"].course, own["case"].body
    assert gate_violation(course, body, X, Y, psi)[1:].max() < 1e-6  # every gate, the NLP's
    nodes = np.r_[0, np.arange(3, X.size, 3)]
    assert np.allclose(X[nodes], own["tr"].mesh_points, atol=1e-9)  # the nodes at the points
    rD = own["vp"]["rD"]
    for w in WHEELS:  # rolling freely at the entry: r = 0 there, so every corner moves at vx
        assert rD * sol.state(f"Omega_{w}")[0] == pytest.approx(entry, rel=1e-9)
