"""Mesh adequacy of a braking optimum: re-simulate its control with IDAS.

The optimum's control is applied to tmeasy_sym's quarter car on the same
mesh: TB constant on each interval (without a rate limit), or TB linear on
each interval with dTB/dt = u_k (with a rate limit), through the
dry-friction brake of ``quarter_car_function`` with capacity -TB.  The brake
applies TB exactly while the wheel turns forward (the OCP's
-TBmax <= TB <= 0 describes that brake, see :mod:`ocp.problem`) and holds the
wheel once it stands, so the replay needs no Omega >= 0 constraint.  IDAS
(rtol 1e-8) integrates on SUBSTEPS output points per interval and past tf up
to 1.5 tf with the last torque held; the replayed distance is x at the first
v = 0 (linear interpolation).  Its relative difference to the discrete
distance is the discretization error of the mesh, which
:func:`ocp.robust.solve_braking` keeps below MESH_TOLERANCE by doubling N.

Default mesh
------------
:func:`default_nodes`: one interval per tire relaxation time
tau_x = 1/sqrt(cx/m) (the car bouncing on the tire's longitudinal spring,
47 ms for the paper's tire and car) over the fastest stop, times 1.5, within
[MIN_NODES, MAX_NODES]: the force build-up and the tire's transients are
resolved; the graded mesh (:mod:`ocp.transcription`) refines the onset and
the stop on top.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from tmeasy_sym.cache import call_lock, keyed_cache
from tmeasy_sym.model.functions import quarter_car_function
from tmeasy_sym.params.layout import ParameterLayout, car_layout, tire_layout
from tmeasy_sym.sim.simulation import structure_key

from .problem import BrakingProblem, stop_bound

#: Output points per mesh interval, and the replay's end in units of tf.
SUBSTEPS, END = 4, 1.5
#: Largest relative difference of replayed and discrete distance on an adequate mesh.
MESH_TOLERANCE = 1e-3
#: Range of :func:`default_nodes`, and intervals per relaxation time.
MIN_NODES, MAX_NODES, NODES_PER_RELAXATION = 40, 320, 1.5


def default_nodes(problem: BrakingProblem, tire, car) -> int:
    """N from the maneuver: 1.5 intervals per tau_x = 1/sqrt(cx/m) over the stop.

    The stop is :attr:`ocp.problem.StopBound.stop_time_s` (with the torque ramp);
    the result is rounded up to a multiple of 10 and clipped to [40, 320].
    """
    tau_x = 1.0 / math.sqrt(tire.cx / car.m)
    n = NODES_PER_RELAXATION * stop_bound(problem, tire, car).stop_time_s / tau_x
    return int(min(max(10 * math.ceil(n / 10), MIN_NODES), MAX_NODES))


@dataclass(frozen=True, slots=True, kw_only=True)
class Replay:
    """An optimum's control re-simulated.

    Attributes
    ----------
    distance_m : float
        x at the first v = 0 [m] (nan if the car did not stop by END*tf).
    error : float
        |distance_m - discrete distance| / discrete distance [-] (inf if no stop).
    t : ndarray
        Output times [s] up to the stop.
    x, v : ndarray
        Distance [m] and speed [m/s] along ``t``.
    """

    distance_m: float
    error: float
    t: np.ndarray
    x: np.ndarray
    v: np.ndarray


_INTEGRATORS = keyed_cache("ocp.replay._INTEGRATORS")


def _integrator(tire, rate_limited: bool, tau: np.ndarray) -> ca.Function:
    key = (structure_key(tire), rate_limited, tau.size, float(tau[1]), float(tau[-2]))
    if key not in _INTEGRATORS:
        car_f = quarter_car_function(tire, "SX")
        x = ca.SX.sym("x", 5 if rate_limited else 4)
        u = ca.SX.sym("u")
        layout = _replay_layout(tire)
        p = ca.SX.sym("p", layout.size)
        named = layout.unpack(p)
        tf, alpha = named["tf"], named["alpha"]
        pt, pc = layout.part(p, "tire"), layout.part(p, "car")
        capacity = ca.fmax(-x[4], 0.0) if rate_limited else -u
        ode = car_f(x[:4], 0.0, capacity, alpha, pt, pc)[0]
        rhs = ca.vertcat(ode, u) if rate_limited else ode
        dae = {"x": x, "u": u, "p": p, "ode": tf * rhs}
        opts = {"reltol": 1e-8, "abstol": 1e-10, "max_num_steps": 200_000}
        _INTEGRATORS[key] = ca.integrator("replay", "idas", dae, 0.0, tau[1:], opts)
    return _INTEGRATORS[key]


def _replay_layout(tire) -> ParameterLayout:
    """Layout of the replay's parameter: tf [s], alpha [rad], p_tire, p_car."""
    head = ParameterLayout.group("replay", ("tf", "alpha"))
    return ParameterLayout.concat(head, tire_layout(tire), car_layout())


def interval_controls(result, rate_limited: bool) -> np.ndarray:
    """Per-interval control of a result: TB [N m], or dTB/dt [N m/s] with a rate limit."""
    n = result.nodes
    d = (result.t.size - 1) // n
    TB = result.outputs["TB [N m]"]
    if not rate_limited:
        return TB[1::d][:n]
    return np.diff(TB[::d][: n + 1]) / np.diff(result.mesh)


def replay(result, problem: BrakingProblem, tire, car, start: np.ndarray) -> Replay:
    """Re-simulate ``result``'s control from the start state ``start`` (x, v, Omega, xe)."""
    tf = result.stopping_time_s
    rate_limited = problem.rate_limited
    mesh = np.asarray(result.mesh) / tf
    sub = np.linspace(0.0, 1.0, SUBSTEPS + 1)[1:]
    tau = np.concatenate([[0.0], (mesh[:-1, None] + np.diff(mesh)[:, None] * sub).ravel()])
    extra = np.linspace(1.0, END, 8 * SUBSTEPS + 1)[1:]
    tau = np.concatenate([tau, extra])
    u = np.repeat(interval_controls(result, rate_limited), SUBSTEPS)
    u = np.concatenate([u, np.full(extra.size, 0.0 if rate_limited else u[-1])])
    x0 = np.append(start, 0.0) if rate_limited else np.asarray(start, dtype=float)
    p = _replay_layout(tire).pack(replay={"tf": tf, "alpha": problem.alpha}, tire=tire, car=car)
    try:
        integrator = _integrator(tire, rate_limited, tau)
        with call_lock(integrator):  # one IDAS instance: one thread at a time
            X = np.array(integrator(x0=x0, u=u[None, :], p=p)["xf"])
    except RuntimeError:
        return Replay(distance_m=math.nan, error=math.inf, t=tau * tf, x=tau * 0, v=tau * 0)
    X = np.hstack([x0[:, None], X])
    t, x, v = tau * tf, X[0], X[1]
    below = np.flatnonzero(v[1:] <= 0.0)
    if below.size == 0:
        return Replay(distance_m=math.nan, error=math.inf, t=t, x=x, v=v)
    i = int(below[0]) + 1
    w = v[i - 1] / (v[i - 1] - v[i])
    distance = float(x[i - 1] + w * (x[i] - x[i - 1]))
    d = result.stopping_distance_m
    return Replay(
        distance_m=distance,
        error=abs(distance - d) / d,
        t=t[: i + 1],
        x=x[: i + 1],
        v=v[: i + 1],
    )
