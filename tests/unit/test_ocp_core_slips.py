"""Slip variables on several wheels, their speeds Functions of x and p (ocp.core.slip).

The docs' two-track stop (docs/own_ocp.md, "A vehicle's wheels at stand-still")
written on the public API against the project's own two-track stop, a speed Function
against the same speed as a state's name, and the refusals.
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest

import tmeasy_sym as tm
from ocp import CoreSolver, SlipVariable
from ocp.problems.launch import LaunchProblem
from ocp.problems.launch.formulation import guess, launch_ocp, transcription
from ocp.problems.two_track_braking import VehicleBrakingProblem, solve_vehicle_braking
from ocp.problems.two_track_braking.solve import vehicle_transcription
from ocp.verify import replay
from tests.unit.test_ocp_core_dae import docs_example
from tmeasy_sym.errors import ParameterError

CAR = tm.paper_quarter_car()


@pytest.fixture(scope="module")
def stop() -> dict:
    return docs_example("A vehicle's wheels at stand-still")


def test_the_two_track_stop_on_the_core_is_the_projects_own(stop):
    """Four slip variables against the corner speeds vx - r*y_i: the public API's stop
    from 10 m/s at N = 30 is the one `tmeasy braking --vehicle two-track` builds by hand
    on the same mesh (its own scaling, its ABS start), and every wheel stands at the end."""
    sol = stop["solution"]
    assert sol.success, sol.message
    own = solve_vehicle_braking(
        VehicleBrakingProblem(v0=10.0),
        tire=stop["tire"],
        vehicle=stop["vehicle"],
        transcription=vehicle_transcription(30),
        check_mesh=False,
        refine=False,
    )
    assert own.success, own.message
    assert sol.state("X")[-1] == pytest.approx(own.stopping_distance_m, rel=1e-7)
    assert sol.t[-1] == pytest.approx(own.stopping_time_s, rel=1e-6)
    assert sol.state("X")[-1] > stop["x_ref"]  # above the point-mass bound
    for w in stop["WHEELS"]:
        assert sol.state(f"Omega_{w}")[-1] == pytest.approx(0.0, abs=1e-9)
        assert np.all(sol.state(f"Omega_{w}") >= -1e-9)  # the wheels turn forward
    front = sol.control("TB_fl"), sol.control("TB_fr")
    np.testing.assert_allclose(*front, atol=1e-3 * stop["vehicle"].TBmax)  # symmetric


def test_the_two_track_stop_replays(stop):
    """IDAS with the answer's brake torques: the same distance to 1e-3 relative."""
    sol = stop["solution"]
    rep = replay(stop["problem"], sol)
    assert rep.end[0] == pytest.approx(sol.state("X")[-1], rel=1e-3)


def test_a_speed_function_is_the_speed_state():
    """The launch with its slip variable (paper tire, flat, 2 s, N = 40): v given as the
    Function (x, p) -> x[1] builds the same NLP as v named, to the last digits."""
    problem = LaunchProblem(time=2.0)
    tire = tm.load_tire("paper")
    core, bound = launch_ocp(problem, tire, CAR, slip="variable")
    start = guess(problem, tire, CAR, bound, "grip")
    x, p = ca.SX.sym("x", len(core.states)), ca.SX.sym("p", len(core.parameters))
    speed = ca.Function("v", [x, p], [x[core.index("v")]])
    as_function = dataclasses.replace(core, slip=dataclasses.replace(core.slip, speed=speed))
    named = CoreSolver(core, transcription(40)).solve(start)
    given = CoreSolver(as_function, transcription(40)).solve(start)
    assert named.success and given.success
    assert given.iterations == named.iterations
    assert given.state("x")[-1] == pytest.approx(named.state("x")[-1], rel=1e-12)
    np.testing.assert_allclose(given.x, named.x, rtol=1e-9, atol=1e-9)


def test_bad_slips_name_the_field(stop):
    problem, slips = stop["problem"], stop["slips"]
    x, p = stop["x"], stop["p"]
    with pytest.raises(ParameterError, match=r"slip\[1\]\.wheel.*one slip's only"):
        twice = dataclasses.replace(slips[1], wheel=slips[0].wheel)
        dataclasses.replace(problem, slip=(slips[0], twice))
    with pytest.raises(ParameterError, match=r"slip\[0\]\.wheel"):
        dataclasses.replace(problem, slip=(dataclasses.replace(slips[0], wheel="spin"),))
    on_wheel = ca.Function("v", [x, p], [x[6] * 0.46])  # Omega_fl: a wheel state
    with pytest.raises(ParameterError, match=r"slip\[0\]\.speed.*Omega_fl"):
        dataclasses.replace(problem, slip=(dataclasses.replace(slips[0], speed=on_wheel),))
    short = ca.Function("v", [x[:6], p], [x[3]])
    with pytest.raises(ParameterError, match=r"slip\[0\]\.speed.*22 states"):
        dataclasses.replace(problem, slip=(dataclasses.replace(slips[0], speed=short),))
    with pytest.raises(ParameterError, match=r"slip\[0\]\.speed.*variable=False"):
        dataclasses.replace(problem, slip=(dataclasses.replace(slips[0], variable=False),))
    with pytest.raises(ParameterError, match=r"slip\[0\]\.speed.*no slip's wheel"):
        spin = dataclasses.replace(slips[0], speed="Omega_fr")
        dataclasses.replace(problem, slip=(spin, slips[1]))
    with pytest.raises(ParameterError, match=r"slip\.speed.*scalar"):
        SlipVariable(speed=ca.Function("v", [x, p], [x[:2]]))
    with pytest.raises(ParameterError, match=r"slip\.speed"):
        SlipVariable(speed=3.0)
    with pytest.raises(ParameterError, match="at least one"):
        dataclasses.replace(problem, slip=())
    with pytest.raises(ParameterError, match=r"slip\[0\].*SlipVariable"):
        dataclasses.replace(problem, slip=("Omega_fl",))
    # a fixed wheel end needs vx and r fixed at the end (the corner speeds depend on them)
    free_r = tuple(
        dataclasses.replace(s, end=None) if s.name == "r" else s for s in problem.states
    )
    with pytest.raises(ParameterError, match=r"r\.end.*speed of wheel Omega_fl depends on it"):
        dataclasses.replace(problem, states=free_r)


def test_corner_slips_follow_the_vehicle_while_it_yaws(stop):
    """At a state with yaw rate and side slip (r = 0.3 rad/s, vy = 0.4 m/s), the map from
    sigma_i to Omega_i and sigma_i's rate are those of the corner speeds vx - r*y_i (y_i
    from the track widths): sigma_i of the mapped state, and a finite difference of
    sigma_i along the model's flow, against the NLP's rows."""
    from ocp.core.slip import slip_variable
    from ocp.core.transcription import Scaled

    problem, vehicle, tire = stop["problem"], stop["vehicle"], stop["tire"]
    sc = Scaled.of(problem)
    names = [s.name for s in problem.states]
    ns, nu = len(sc.scales), len(problem.controls)
    z, u = ca.SX.sym("z", ns), ca.SX.sym("u", nu)
    P = ca.DM(problem.values)
    physical = ca.Function("physical", [z, u], list(sc.physical(z, u, P)))
    rhs = sc.rhs()
    z0 = np.zeros(ns)
    z0[names.index("X")], z0[names.index("vx")] = 0.1, 0.8
    z0[names.index("vy")], z0[names.index("r")] = 0.4, 1.5  # 0.4 m/s, 0.3 rad/s
    wheels = [names.index(f"Omega_{w}") for w in stop["WHEELS"]]
    z0[wheels] = (-0.5, 0.2, -0.9, 0.6)  # sigma_i in units of sxM
    z0[names.index("xe_fl")], z0[-1] = 0.3, 0.2
    u0 = np.full(nu, -0.3)
    x = np.array(physical(z0, u0)[0]).ravel()
    alg = z0[-2:] * sc.scales[-2:]
    xdot = np.array(problem.model(x, alg, physical(z0, u0)[1], P)[0]).ravel()
    y = (vehicle.track_front / 2, -vehicle.track_front / 2)
    y += (vehicle.track_rear / 2, -vehicle.track_rear / 2)

    def sigmas(state):
        vx, r = state[names.index("vx")], state[names.index("r")]
        return np.array([
            slip_variable(vx - r * yi, state[w], vehicle.rD, tire.vN)
            for yi, w in zip(y, wheels, strict=True)
        ])  # fmt: skip

    np.testing.assert_allclose(sigmas(x), z0[wheels] * sc.scales[wheels], rtol=1e-12)
    assert abs(x[names.index("r")]) == pytest.approx(0.3)
    h = 1e-7
    rate = (sigmas(x + h * xdot) - sigmas(x - h * xdot)) / (2 * h)
    dz = np.array(rhs(z0, u0, P)).ravel()
    np.testing.assert_allclose(dz[wheels] * sc.scales[wheels] / sc.time_scale, rate, rtol=1e-6)
