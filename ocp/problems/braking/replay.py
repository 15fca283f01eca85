"""Mesh adequacy of a braking optimum: re-simulate its control with IDAS.

The optimum's control is applied, with IDAS (rtol 1e-8), to the model the OCP
solves (:func:`.model.torque_function`: the brake torque TB is the input):
TB constant on each interval (without a rate limit), or TB a state with
dTB/dt = u_k constant on each interval (with a rate limit).  Two checks:

- the open-loop replay from the free-rolling start, on SUBSTEPS output points
  per interval and past tf up to END*tf with the last control held; its
  distance is x at the first v = 0 (linear interpolation) and its relative
  difference to the discrete distance, ``error``, is the criterion of mesh
  adequacy of :func:`.robust.solve_braking` (at most MESH_TOLERANCE);
- the multiple-shooting defects: each interval is integrated from the
  discrete state at its start, and its end is compared with the discrete
  state at its end, in units of the state scales (distance d, v0, v0/r,
  FxM/cx, TBmax); ``defect`` is the largest, with the state and time it
  belongs to.  They are the local errors of the collocation and show where
  the mesh is coarse, whatever the stability of the open loop.

Why the OCP's own model and not the simulation's dry-friction brake
--------------------------------------------------------------------
Replayed through ``quarter_car_function``'s enhanced dry-friction brake with
capacity -TB, the control drifts by a few per cent at low speed on any mesh
(measured: 3.9 % at 1 m/s on -20 deg for the paper's tire, 0.65 % to 0.67 %
for the HMMWV set at 1 m/s on 0 and -20 deg, with N = 80 to 160).  That is
not the mesh: the same controls replayed through the OCP's model differ from
the discrete distance by 6.8e-4, 1.6e-6 and 3.6e-5, and their largest defect
is below 2e-2 (in Omega, near lock) and 1e-6 in x.  The dry-friction brake
regularizes sticking: while |r*Fx - dN*Omega| < capacity it applies
r*Fx - dN*Omega, which drives the wheel to rest with the time constant
Theta/dN (2.4 ms for the paper's car) instead of the torque asked for.  Where
the optimum locks and releases the wheel (at 1 m/s a third of the stop has
r*Omega < 1 cm/s) those milliseconds add up.  The dry-friction replay is
therefore a model difference, not a discretization error, and is not used.

Default mesh
------------
:func:`default_nodes`: one interval per tire relaxation time
tau_x = 1/sqrt(cx/m) (the car bouncing on the tire's longitudinal spring,
47 ms for the paper's tire and car) over the fastest stop, times 1.5, within
[MIN_NODES, MAX_NODES]: the force build-up and the tire's transients are
resolved; the graded mesh (:mod:`.transcription`) refines the onset and
the stop on top.  MAX_NODES is 640: the 92 cases of the envelope
(:mod:`.envelope`) whose rule asks more than 320 intervals (long stops: 40
and 60 m/s, low friction, downhill) took 224 s at 320 and 110 s at 640 in
all, the longest 74.6 s and 2.5 s (20 m/s on -20 deg, mu 0.5, TBmax 3000 N
m, whose rule asks 987: at 320 the slip controller's start ran to IPOPT's
iteration limit, at 640 it converges); every verdict the same, 29 distances
shorter, 61 equal within 1e-6 and two longer by 1.2e-6 and 7.1e-6.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from tmeasy_sym.cache import call_lock, keyed_cache
from tmeasy_sym.params.layout import ParameterLayout, car_layout, tire_layout
from tmeasy_sym.sim.simulation import structure_key
from tmeasy_sym.sundials import captured

from ...verify.replay import END, IDAS_OPTIONS, SUBSTEPS
from .model import torque_function
from .problem import BrakingProblem, stop_bound

#: Range of :func:`default_nodes`, and intervals per relaxation time.
MIN_NODES, MAX_NODES, NODES_PER_RELAXATION = 40, 640, 1.5
#: State names of the defects, in state order.
DEFECT_STATES = ("x", "v", "Omega", "xe", "TB")


def default_nodes(problem: BrakingProblem, tire, car) -> int:
    """N from the maneuver: 1.5 intervals per tau_x = 1/sqrt(cx/m) over the stop.

    The stop is :attr:`.problem.StopBound.stop_time_s` (with the torque ramp);
    the result is rounded up to a multiple of 10 and clipped to [40, 640].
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
        Open loop: x at the first v = 0 [m] (nan if the car did not stop by END*tf).
    error : float
        |distance_m - discrete distance| / discrete distance [-] (inf if no stop).
    defect : float
        Largest multiple-shooting defect in units of the state scales [-].
    defect_state : str
        The state of the largest defect ("x", "v", "Omega", "xe" or "TB").
    defect_time_s : float
        Start [s] of the interval with the largest defect.
    t : ndarray
        Output times [s] of the open loop up to the stop.
    x, v : ndarray
        Distance [m] and speed [m/s] along ``t``.
    """

    distance_m: float
    error: float
    defect: float
    defect_state: str
    defect_time_s: float
    t: np.ndarray
    x: np.ndarray
    v: np.ndarray


_INTEGRATORS = keyed_cache("ocp.problems.braking.replay._INTEGRATORS")


def _dae(tire, rate_limited: bool, friction) -> dict:
    """The OCP's model with time scaled by the parameter ``h``: p = (h, alpha, p_tire, p_car)."""
    F = torque_function(tire, friction)
    x = ca.SX.sym("x", 5 if rate_limited else 4)
    u = ca.SX.sym("u")
    layout = _replay_layout(tire)
    p = ca.SX.sym("p", layout.size)
    named = layout.unpack(p)
    pt, pc = layout.part(p, "tire"), layout.part(p, "car")
    TB = x[4] if rate_limited else u
    ode = F(x[:4], 0.0, TB, named["alpha"], pt, pc)[0]
    rhs = ca.vertcat(ode, u) if rate_limited else ode
    return {"x": x, "u": u, "p": p, "ode": named["h"] * rhs}


def _integrator(tire, rate_limited: bool, tau: np.ndarray, friction=None) -> ca.Function:
    """Open loop on the normalized output grid ``tau`` (h = tf), on the road ``friction``."""
    key = ("open", structure_key(tire), friction, rate_limited, tau.size, tau[1], tau[-2])
    if key not in _INTEGRATORS:
        dae = _dae(tire, rate_limited, friction)
        _INTEGRATORS[key] = ca.integrator("replay", "idas", dae, 0.0, tau[1:], IDAS_OPTIONS)
    return _INTEGRATORS[key]


def _shooting(tire, rate_limited: bool, nodes: int, friction=None) -> ca.Function:
    """One interval of length h from a given state, mapped over ``nodes`` intervals."""
    key = ("shoot", structure_key(tire), friction, rate_limited, nodes)
    if key not in _INTEGRATORS:
        dae = _dae(tire, rate_limited, friction)
        one = ca.integrator("interval", "idas", dae, 0.0, 1.0, IDAS_OPTIONS)
        _INTEGRATORS[key] = one.map(nodes)
    return _INTEGRATORS[key]


def _replay_layout(tire) -> ParameterLayout:
    """Layout of the replay's parameter: h [s] (time scale), alpha [rad], p_tire, p_car."""
    head = ParameterLayout.group("replay", ("h", "alpha"))
    return ParameterLayout.concat(head, tire_layout(tire), car_layout())


def interval_controls(result, rate_limited: bool) -> np.ndarray:
    """Per-interval control of a result: TB [N m], or dTB/dt [N m/s] with a rate limit."""
    n = result.nodes
    d = (result.t.size - 1) // n
    TB = result.outputs["TB [N m]"]
    if not rate_limited:
        return TB[1::d][:n]
    return np.diff(TB[::d][: n + 1]) / np.diff(result.mesh)


def mesh_states(result, car, rate_limited: bool) -> np.ndarray:
    """Discrete states at the N + 1 mesh points: (x, v, Omega, xe[, TB]) by rows."""
    d = (result.t.size - 1) // result.nodes
    o = result.outputs
    rows = [o["x [m]"], o["v [m/s]"], o["r*Omega [m/s]"] / car.r, o["xe [m]"]]
    if rate_limited:
        rows.append(o["TB [N m]"])
    return np.vstack(rows)[:, ::d]


def defects(result, problem: BrakingProblem, tire, car) -> tuple[float, str, float]:
    """Largest scaled multiple-shooting defect, its state and interval start [s]."""
    rl = problem.rate_limited
    X = mesh_states(result, car, rl)
    h = np.diff(result.mesh)
    layout = _replay_layout(tire)
    base = np.asarray(layout.pack(replay={"h": 1.0, "alpha": problem.alpha}, tire=tire, car=car))
    P = np.repeat(base.reshape(-1, 1), h.size, axis=1)
    P[layout.index("h")] = h
    u = interval_controls(result, rl)[None, :]
    shooting = _shooting(tire, rl, result.nodes, problem.friction)
    try:
        with call_lock(shooting), captured():  # one IDAS instance: one thread at a time
            end = np.array(shooting(x0=X[:, :-1], u=u, p=P)["xf"])
    except RuntimeError:
        return math.inf, "", math.nan
    FxM = tire.characteristic_at("x", car.m * car.g * math.cos(problem.alpha))[1]
    scale = [result.stopping_distance_m, problem.v0, problem.v0 / car.r, FxM / tire.cx]
    scale = np.array([*scale, problem.TBmax])[: X.shape[0], None]
    D = np.abs(end - X[:, 1:]) / scale
    i, k = np.unravel_index(int(np.argmax(D)), D.shape)
    return float(D[i, k]), DEFECT_STATES[i], float(result.mesh[k])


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
    p = _replay_layout(tire).pack(replay={"h": tf, "alpha": problem.alpha}, tire=tire, car=car)
    defect = defects(result, problem, tire, car)
    try:
        integrator = _integrator(tire, rate_limited, tau, problem.friction)
        with call_lock(integrator), captured():  # one IDAS instance: one thread at a time
            X = np.array(integrator(x0=x0, u=u[None, :], p=p)["xf"])
    except RuntimeError:
        return _no_stop(tau * tf, defect)
    X = np.hstack([x0[:, None], X])
    t, x, v = tau * tf, X[0], X[1]
    below = np.flatnonzero(v[1:] <= 0.0)
    if below.size == 0:
        return _no_stop(t, defect, x, v)
    i = int(below[0]) + 1
    w = v[i - 1] / (v[i - 1] - v[i])
    distance = float(x[i - 1] + w * (x[i] - x[i - 1]))
    d = result.stopping_distance_m
    return Replay(
        distance_m=distance,
        error=abs(distance - d) / d,
        defect=defect[0],
        defect_state=defect[1],
        defect_time_s=defect[2],
        t=t[: i + 1],
        x=x[: i + 1],
        v=v[: i + 1],
    )


def _no_stop(t, defect, x=None, v=None) -> Replay:
    x = t * 0 if x is None else x
    return Replay(
        distance_m=math.nan,
        error=math.inf,
        defect=defect[0],
        defect_state=defect[1],
        defect_time_s=defect[2],
        t=t,
        x=x,
        v=t * 0 if v is None else v,
    )
