"""The braking OCP's optimal torque replayed through an independent simulation.

The optimum's TB(t) is constant on each mesh interval (ocp.problems.braking.transcription).
Here it drives an IDAS integration of the quarter car built in the test
from ``quarter_car_torque_function`` (one integrator call per interval), and
the replayed stopping distance must match the OCP's to 1e-4 relative.  An
OCP that optimizes the wrong objective (e.g. tf instead of x(tf)) or drops
its end condition (v = Omega = 0 at tf) still replays consistently, so the
test also checks the replay's end state and the distance against the
point-mass bound v0^2/(2*a) that no braking can beat, a = FxM(Fz)/m + g*sin.
"""

from __future__ import annotations

import itertools
import math

import casadi as ca
import numpy as np
import pytest

from ocp.core.options import TranscriptionOptions
from ocp.problems.braking.problem import BrakingProblem
from ocp.problems.braking.solve import solve_mesh
from tests.reference import pure_characteristic
from tmeasy_sym.model.functions import car_vector, quarter_car_torque_function, tire_vector

CASES = [("paper", 0.0), ("paper", -10.0), ("aniso", 0.0), ("aniso", -10.0)]


def replay(tire, car, result, alpha):
    """x(tf) - x(0) [m] and the end state of an IDAS run of the torque program."""
    F = quarter_car_torque_function(tire)
    state, TB = ca.SX.sym("state", 4), ca.SX.sym("TB")
    ode = F(state, 0.0, TB, alpha, tire_vector(tire), car_vector(car))[0]
    dae = {"x": state, "p": TB, "ode": ode}
    opts = {"reltol": 1e-10, "abstol": 1e-12, "max_num_steps": 200000}
    traj, mesh = result.outputs, result.mesh
    r = car.r
    x = np.array(
        [traj["x [m]"][0], traj["v [m/s]"][0], traj["r*Omega [m/s]"][0] / r, traj["xe [m]"][0]]
    )
    x0 = x[0]
    for (a, b), torque in zip(itertools.pairwise(mesh), interval_torques(result), strict=True):
        I = ca.integrator("I", "idas", dae, 0.0, float(b - a), opts)
        x = np.array(I(x0=x, p=float(torque))["xf"]).ravel()
    return x[0] - x0, x


def interval_torques(result) -> np.ndarray:
    """TB of each mesh interval, checked constant over its collocation points."""
    t, mesh, TB = result.t, result.mesh, result.outputs["TB [N m]"]
    out = []
    for a, b in itertools.pairwise(mesh):
        inside = np.flatnonzero((t > a + 1e-12 * mesh[-1]) & (t <= b + 1e-12 * mesh[-1]))
        np.testing.assert_allclose(TB[inside], TB[inside[0]], rtol=0, atol=1e-9 * abs(TB).max())
        out.append(TB[inside[0]])
    return np.array(out)


@pytest.mark.parametrize(("which", "slope"), CASES)
def test_replayed_distance_matches_the_ocp(which, slope, tire, aniso_tire, car):
    tire = tire if which == "paper" else aniso_tire
    problem = BrakingProblem(v0=20.0, slope_deg=slope)
    result = solve_mesh(problem, tire=tire, car=car)
    assert result.success, result.message
    alpha = math.radians(slope)
    distance, end = replay(tire, car, result, alpha)
    assert distance == pytest.approx(result.stopping_distance_m, rel=1e-4)
    # the end condition: the car has stopped (|v| below 1 mm/s, wheel at rest)
    assert abs(end[1]) < 1e-3 and abs(end[2] * car.r) < 1e-3
    # never better than the point mass at the peak force, and within 5 % of it
    # (the OCP's tests measure 0.3-3 % above the bound on the paper tire)
    Fz = car.m * car.g * math.cos(alpha)
    FxM = pure_characteristic(tire, "x", Fz)[1]
    bound = 20.0**2 / (2.0 * (FxM / car.m + car.g * math.sin(alpha)))
    assert bound < distance < 1.05 * bound
    # the objective is the documented one (ocp.problems.braking.transcription,
    # ocp.problems.braking.scaling):
    # x(tf)/x_ref + control_penalty*sum((u[k+1] - u[k])^2), u = TB/TBmax per
    # interval, x_ref = the bound above; here with the replayed distance
    u = interval_torques(result) / problem.TBmax
    penalty = TranscriptionOptions().control_penalty * float(np.sum(np.diff(u) ** 2))
    assert result.objective == pytest.approx(distance / bound + penalty, abs=1e-6)
