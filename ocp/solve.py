"""Solve the minimum-distance braking OCP with IPOPT; solvers are built once.

:func:`solve_braking` is the entry point.  The solver is cached per
(tire structure, rate limit on/off, transcription structure, solver
options); v0, slope, TBmax, the rate and every tire and car value are NLP
parameters, so a new case is only a new call of the cached solver.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from tmeasy_sym.cache import call_lock, keyed_cache
from tmeasy_sym.errors import SolverError
from tmeasy_sym.params.parameters import QuarterCarParameters, TireParameters
from tmeasy_sym.sim.simulation import structure_key

from .guess import initial_guess
from .model import torque_function
from .options import SolverOptions, TranscriptionOptions
from .problem import BrakingProblem, check_can_stop, parameter_vector
from .result import BrakingResult
from .scaling import physical_state, scales_function, split_parameters
from .transcription import Layout, bounds, build_nlp, collocation_times, mesh

#: IPOPT return statuses that count as success.
SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


@dataclass(frozen=True, slots=True)
class BrakingSolver:
    """A built NLP solver with what is needed to use its results."""

    solver: ca.Function
    layout: Layout
    rate_limited: bool
    n_eq: int
    n_g: int
    scales: ca.Function
    grading: tuple[float, float]
    build_time_s: float

    def bounds(self, sc: dict, problem: BrakingProblem, tf: float) -> dict:
        """lbx, ubx, lbg, ubg at the numeric scales ``sc``, for a stop of about tf [s]."""
        free = collocation_times(self.layout, self.grading) * tf < problem.onset_window
        return bounds(
            self.layout, self.rate_limited, self.n_eq, self.n_g, sc, problem.slip_margin, free
        )


_SOLVERS = keyed_cache("ocp.solve._SOLVERS")


def braking_solver(
    tire: TireParameters,
    rate_limited: bool,
    transcription: TranscriptionOptions,
    solver: SolverOptions,
) -> BrakingSolver:
    """The cached solver for this structure (built on first use)."""
    key = (structure_key(tire), rate_limited, transcription.structure(), solver.structure())
    return _SOLVERS.get(key, lambda: _build(tire, rate_limited, transcription, solver))


def _build(tire, rate_limited, transcription, solver_options) -> BrakingSolver:
    start = time.perf_counter()
    t = transcription
    nlp, layout, n_eq = build_nlp(
        tire, rate_limited, t.nodes, t.degree, t.mesh_grading, t.control_penalty
    )
    opts = {"expand": True, "print_time": False, "ipopt": solver_options.ipopt_options()}
    solver = ca.nlpsol("braking", "ipopt", nlp, opts)
    return BrakingSolver(
        solver,
        layout,
        rate_limited,
        n_eq,
        nlp["g"].size1(),
        scales_function(tire),
        t.mesh_grading,
        time.perf_counter() - start,
    )


def numeric_scales(bs: BrakingSolver, P: np.ndarray) -> dict[str, float]:
    """The scales of :func:`ocp.transcription.scales` at the parameters P."""
    return {k: float(v) for k, v in bs.scales(P=P).items()}


def solve_braking(
    problem: BrakingProblem,
    *,
    tire: TireParameters,
    car: QuarterCarParameters,
    transcription: TranscriptionOptions | None = None,
    solver: SolverOptions | None = None,
    initial: np.ndarray | None = None,
) -> BrakingResult:
    """Minimum-distance braking to stand-still (see :mod:`ocp.problem`).

    Parameters
    ----------
    problem : BrakingProblem
        v0 [m/s], slope [deg], TBmax [N m], rate limit [N m/s].
    tire, car : tmeasy_sym parameters
    transcription : TranscriptionOptions, optional
    solver : SolverOptions, optional
    initial : ndarray, optional
        A scaled decision vector to start from (e.g. ``result.stats["w"]``
        of a solve with the same structure) instead of the guess.

    Returns
    -------
    BrakingResult

    Raises
    ------
    SolverError
        If IPOPT does not converge and ``solver.throw`` is True.
    ParameterError
        If the tire cannot stop the car on this slope.
    """
    transcription = transcription or TranscriptionOptions()
    solver = solver or SolverOptions()
    check_can_stop(problem, tire, car)
    bs = braking_solver(tire, problem.rate_limited, transcription, solver)
    P = parameter_vector(problem, tire, car)
    sc = numeric_scales(bs, P)
    if initial is None:
        w0 = initial_guess(problem, tire, car, bs.layout, bs.grading, sc, transcription.guess)
    else:
        w0 = np.asarray(initial, dtype=float)
    start = time.perf_counter()
    with call_lock(bs.solver):  # one IPOPT solver is not safe in two threads at once
        sol = bs.solver(x0=w0, p=P, **bs.bounds(sc, problem, w0[0] * sc["time"]))
        stats = {**bs.solver.stats(), "t_wall_total": time.perf_counter() - start}
    result = _result(bs, problem, tire, P, sc, sol, stats, transcription.guess)
    if not result.success and solver.throw:
        raise SolverError(result.message)
    return result


def _result(bs, problem, tire, P, sc, sol, stats, guess) -> BrakingResult:
    w = np.array(sol["x"]).ravel()
    status = str(stats["return_status"])
    success = status in SUCCESS
    t, traj, tf = trajectories(bs, tire, P, sc, w)
    message = (
        f"IPOPT: {status} after {stats['iter_count']} iterations"
        f" (v0 = {problem.v0:g} m/s, slope = {problem.slope_deg:g} deg,"
        f" N = {bs.layout.nodes})"
    )
    return BrakingResult(
        status=status,
        success=success,
        message=message,
        stopping_distance_m=float(traj["x [m]"][-1]),
        stopping_time_s=tf,
        t=t,
        outputs=traj,
        iterations=int(stats["iter_count"]),
        solve_time_s=float(stats["t_wall_total"]),
        nodes=bs.layout.nodes,
        mesh=mesh(bs.layout.nodes, bs.grading) * tf,
        objective=float(sol["f"]),
        stats={
            "build_time_s": bs.build_time_s,
            "guess": guess,
            "w": w,
            "n_call_nlp_f": int(stats.get("n_call_nlp_f", 0)),
        },
        problem=problem,
    )


def trajectories(bs: BrakingSolver, tire, P, sc, w):
    """Time [s], named trajectories and tf [s] of a scaled solution ``w``."""
    layout = bs.layout
    tf_s, start, Z, U = (np.array(a) for a in layout.split(ca.DM(w)))
    tf = float(tf_s.item()) * sc["time"]
    z0 = np.concatenate([[0.0, 1.0], start.ravel(), [0.0] * (layout.states - 4)])
    Z = np.hstack([z0[:, None], Z])
    X = np.array(physical_state(ca.DM(Z[:4]), sc))
    Uk = np.repeat(U.ravel(), layout.degree)
    TB = Z[4] * sc["TB"] if layout.states == 5 else np.concatenate([[Uk[0]], Uk]) * sc["TB"]
    t = np.concatenate([[0.0], collocation_times(layout, bs.grading)]) * tf
    F = torque_function(tire).map(X.shape[1])
    pt, pc = (np.array(v).ravel() for v in split_parameters(tire, ca.DM(P)))
    _, Fx, _, sxN, _, rOmega = (np.array(v).ravel() for v in F(X, 0.0, TB, P[1], pt, pc))
    traj = {
        "x [m]": X[0],
        "v [m/s]": X[1],
        "r*Omega [m/s]": rOmega,
        "xe [m]": X[3],
        "sxN [-]": sxN,
        "Fx [N]": Fx,
        "TB [N m]": np.asarray(TB, dtype=float),
    }
    return t, traj, tf
