"""Solve a standing start: the core problem, the driver, the replay, the baselines.

:func:`solve_launch` is the one entry.  The baselines are two open-loop
launches simulated with IDAS (feasible by construction): ``full torque``
(TD = TDmax throughout: the wheel spins, the tire slides at about FxS) and
``grip torque`` (the constant TD that carries the point mass at the
bound's acceleration, r*m*(a + g*sin(alpha)) + Theta*a/r), each ramped at
the rate limit where there is one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from tmeasy_sym.errors import ParameterError
from tmeasy_sym.model.functions import tire_vector
from tmeasy_sym.sundials import captured

from ...core.options import SolverOptions
from ...drive import DriveResult, drive
from ...verify.replay import MESH_TOLERANCE, Tracking
from .formulation import STARTS, guess, launch_ocp, transcription
from .problem import LaunchBound, LaunchProblem, tire_quantities

#: The replay's wheel-speed feedback where the open loop disagrees: gain = Theta*rate
#: [N m per rad/s] (a 50 ms loop; 5 to 100 1/s give the same figures within 6e-5 on the
#: hmmwv tire at +10 deg and 5000 N m, the largest move of TD 0.3 to 2.2 N m).
TRACKING_RATE = 20.0
#: Default mesh intervals per second of the launch (at least MIN_NODES, at most MAX_NODES).
NODES_PER_SECOND, MIN_NODES, MAX_NODES = 20, 40, 400


def default_nodes(problem: LaunchProblem, bound: LaunchBound) -> int:
    """N = 20 per second of the launch (the bound's time for a distance), in [40, 400]."""
    T = problem.time if problem.maximize_distance else bound.time_s
    return int(min(max(10 * math.ceil(NODES_PER_SECOND * T / 10), MIN_NODES), MAX_NODES))


@dataclass(frozen=True, slots=True, kw_only=True)
class LaunchResult:
    """A solved launch (:func:`solve_launch`).

    ``distance_m`` (with ``time``) or ``time_s`` (with ``distance``) is the
    answer; ``bound_m`` / ``bound_s`` the point-mass bound; ``t`` [s] and the
    arrays along it (x [m], v [m/s], Omega [rad/s], TD [N m], Fx [N], sxN
    [-]) the NLP's trajectory; ``replay_t`` and ``replay_x`` the IDAS replay.
    """

    problem: LaunchProblem
    bound: LaunchBound
    drive: DriveResult
    distance_m: float | None
    time_s: float | None
    replay_distance_m: float | None
    replay_error: float | None
    replay_tracking: dict | None
    nodes: int
    t: np.ndarray
    trajectory: dict
    replay_t: np.ndarray
    replay_x: np.ndarray
    baselines: dict = field(default_factory=dict)
    quantities: dict = field(default_factory=dict)
    radius_m: float = 0.0

    @property
    def success(self) -> bool:
        return self.drive.success

    def summary(self) -> dict:
        """The JSON keys of ``tmeasy launch``."""
        answer = self.drive.solution
        out = {
            "success": self.drive.success,
            "status": self.drive.status,
            "message": self.drive.message,
            "answer": self.drive.answer,
            "best_so_far": self.drive.best_so_far,
            "nodes": self.nodes,
            "iterations": answer.iterations if answer else None,
            "solve_time_s": answer.solve_time_s if answer else None,
            "replay_distance_m": self.replay_distance_m,
            "replay_error": self.replay_error,
            "replay_tracking": self.replay_tracking,
            "limit": self.bound.limit,
            "baselines": self.baselines,
            "attempts": [a.as_dict() for a in self.drive.attempts],
        }
        if self.problem.maximize_distance:
            out.update(distance_m=self.distance_m, bound_m=self.bound.distance_m)
        else:
            out.update(time_s=self.time_s, bound_s=self.bound.time_s)
        return out


def _baseline_run(core, problem: LaunchProblem, TD: float, T: float, steps: int = 400):
    """x(t) of an open-loop launch at the constant TD (ramped at the rate), on [0, T]."""
    x = ca.SX.sym("x", 4)
    u, p = ca.SX.sym("u"), ca.SX.sym("p", len(core.parameters))
    h = T / steps
    ode = core.model(x, u, p)
    ode = ode[0] if isinstance(ode, (list, tuple)) else ode
    F = ca.integrator(
        "baseline",
        "idas",
        {"x": x, "u": u, "p": p, "ode": ode},
        0.0,
        h,
        {"reltol": 1e-8, "abstol": 1e-10, "max_num_steps": 50_000},
    )
    t = np.arange(steps + 1) * h
    mids = t[:-1] + h / 2
    TDs = np.full(steps, TD) if problem.rate is None else np.minimum(problem.rate * mids, TD)
    x0 = [s.start or 0.0 for s in core.states]
    with captured():
        out = F.mapaccum(steps)(x0=x0, u=ca.DM(TDs).T, p=ca.DM(core.values))
    xs = np.hstack([np.array(x0)[:, None], np.array(out["xf"])])
    return t, xs[0]


def baselines(core, problem: LaunchProblem, bound: LaunchBound, car) -> dict:
    """The baselines' figures: distance in T [m], or time to D [s] (None: not reached)."""
    a = bound.acceleration
    grip = car.r * car.m * (a + car.g * math.sin(problem.alpha)) + car.Theta * a / car.r
    runs = {"full torque": problem.TDmax, "grip torque": min(grip, problem.TDmax)}
    out = {}
    for name, TD in runs.items():
        if problem.maximize_distance:
            t, x = _baseline_run(core, problem, TD, problem.time)
            out[name] = float(x[-1])
        else:
            t, x = _baseline_run(core, problem, TD, 3.0 * bound.time_s, 1200)
            reached = np.nonzero(x >= problem.distance)[0]
            out[name] = (
                float(
                    np.interp(
                        problem.distance,
                        x[reached[0] - 1 : reached[0] + 1],
                        t[reached[0] - 1 : reached[0] + 1],
                    )
                )
                if reached.size
                else None
            )
    return out


def solve_launch(
    problem: LaunchProblem,
    *,
    tire,
    car,
    nodes: int | None = None,
    time_budget: float | None = None,
    options: SolverOptions | None = None,
    slip: str = "free",
) -> LaunchResult:
    """Solve ``problem`` for ``tire`` and ``car`` (starts, meshes N and 2N, baselines).

    Raises
    ------
    ImpossibleLaunchError
        The car cannot start up the slope (before solving).
    ParameterError
        Bad input, naming the field.
    """
    if not isinstance(problem, LaunchProblem):
        raise ParameterError("problem", type(problem).__name__, "must be a LaunchProblem")
    core, bound = launch_ocp(problem, tire, car, slip=slip)
    n = nodes if nodes is not None else default_nodes(problem, bound)
    meshes = [transcription(n), transcription(min(2 * n, 5000))]
    starts = {kind: guess(problem, tire, car, bound, kind) for kind in STARTS}
    if problem.maximize_distance:

        def assess(sol, rep):
            d = float(sol.state("x")[-1])
            return d, abs(float(rep.end[0]) - d) / max(abs(d), 1e-9)
    else:

        def assess(sol, rep):
            D = problem.distance
            return sol.end_time, abs(float(rep.end[0]) - D) / D

    base = baselines(core, problem, bound, car)
    # the driven wheel held at its peak force is not stable in the open loop: the replay
    # may follow the plan's wheel speed as a traction control would
    tracking = Tracking(state="Omega", control="TD", gain=car.Theta * TRACKING_RATE)
    result = drive(
        core,
        starts=starts,
        meshes=meshes,
        assess=assess,
        maximize=problem.maximize_distance,
        baselines=base,
        tolerance=MESH_TOLERANCE,
        time_budget=time_budget,
        options=options,
        tracking=tracking,
    )
    q = tire_quantities(tire, tire_vector(tire), car.m * car.g * math.cos(problem.alpha))
    extra = {"quantities": {k: float(v) for k, v in q.items()}, "radius_m": car.r}
    return replace(_launch_result(problem, bound, core, result, base), **extra)


def _tracking(rep) -> dict | None:
    """The replay's feedback for the summary (None: the open loop confirmed the answer)."""
    if rep is None or rep.tracking is None:
        return None
    tr = rep.tracking
    return {
        "state": tr.state,
        "control": tr.control,
        "gain": tr.gain,
        "max_correction": rep.max_correction,
    }


def _launch_result(problem, bound, core, result: DriveResult, base) -> LaunchResult:
    sol, rep = result.solution, result.replay
    empty = np.zeros(0)
    if sol is None:
        return LaunchResult(
            problem=problem,
            bound=bound,
            drive=result,
            distance_m=None,
            time_s=None,
            replay_distance_m=None,
            replay_error=None,
            replay_tracking=None,
            nodes=0,
            t=empty,
            trajectory={},
            replay_t=empty,
            replay_x=empty,
            baselines=base,
        )
    outs = core.model.map(sol.t.size)(sol.x, sol.u, sol.P)
    traj = {name: sol.state(name) for name in sol.state_names}
    traj.update(TD=sol.control("TD"), Fx=np.array(outs[1]).ravel(), sxN=np.array(outs[2]).ravel())
    baseline_answer = result.answer != "nlp"
    value = result.value
    return LaunchResult(
        problem=problem,
        bound=bound,
        drive=result,
        distance_m=value if problem.maximize_distance else None,
        time_s=None if problem.maximize_distance else value,
        replay_distance_m=float(rep.end[0]) if rep is not None else None,
        replay_error=None if baseline_answer else result.replay_error,
        replay_tracking=_tracking(rep),
        nodes=sol.mesh.size - 1,
        t=sol.t,
        trajectory=traj,
        replay_t=rep.t if rep is not None else empty,
        replay_x=rep.x[0] if rep is not None else empty,
        baselines=base,
    )
