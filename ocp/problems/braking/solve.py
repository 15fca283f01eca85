"""Solve the minimum-distance braking OCP with IPOPT; solvers are built once.

:class:`BrakingSolver` is the public solver: built for a tire structure,
the rate limit on/off and the options, it solves any
:class:`~.problem.BrakingProblem` with any tire and car values of that
structure (v0, slope, TBmax, the rate and every tire and car value are NLP
parameters) and returns a :class:`~.result.BrakingResult` carrying the
NLP's solution with its multipliers (``result.nlp``).
:func:`braking_solver` caches one per structure and road; :func:`solve_mesh`
is one solve on one mesh from one start (no fallback starts, no refinement,
no replay: the public :func:`.robust.solve_braking` does those).
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from tmeasy_sym.cache import keyed_cache
from tmeasy_sym.errors import ParameterError, SolverError
from tmeasy_sym.params.parameters import QuarterCarParameters, TireParameters
from tmeasy_sym.sim.simulation import structure_key

from ...core.options import SolverOptions, TranscriptionOptions
from ...core.solve import SOLVED, IpoptRun
from ...core.transcription import collocation_times, mesh
from .guess import initial_guess
from .model import torque_function
from .problem import BrakingProblem, check_can_stop, parameter_vector
from .result import BrakingResult, NlpSolution
from .scaling import nlp_parameter_layout, physical_state, scales_function, split_parameters
from .transcription import (
    BoundParts,
    bound_parts,
    bound_terms,
    build_parts,
    slip_peak_factor,
)

#: The slip bound is lifted where the remaining stop is shorter than this many
#: relaxation lengths of the tire (:meth:`BrakingSolver.slip_free`).
RELEASE_LENGTHS = 1.0


class BrakingSolver:
    """IPOPT on the braking NLP of one tire structure, rate limit on/off and options.

    Parameters
    ----------
    tire : TireParameters
        Fixes the structure (shape, load dependence); its values are NLP
        parameters, any tire of the same structure can be solved.
    rate_limited : bool
        Whether |dTB/dt| is limited (TB a state, dTB/dt the control).
    transcription : TranscriptionOptions, optional
    solver : SolverOptions, optional
    friction : FrictionProfile, optional
        The road's friction profile along x (a factor on ``mu``,
        ``tmeasy_sym.road.friction.FrictionProfile``; None: the uniform
        ``mu``).  It is structure: a solver solves the problems whose
        ``friction`` is this one.

    Attributes
    ----------
    solver : casadi.Function
        The ``nlpsol`` Function (inputs x0, p, lbx, ubx, lbg, ubg, lam_x0,
        lam_g0; outputs x, f, g, lam_x, lam_g, lam_p).
    layout : ocp.core.structured.Layout
    n_eq, n_g : int
        Number of equality constraints (the first ``n_eq`` of g) and of all.
    scales : casadi.Function
        ``P -> scales`` (:func:`.scaling.scales`).
    stop_rule : ocp.core.limits.StopRule
        IPOPT's iteration callback, which holds a solve's ``max_wall_time``
        and ``max_iter`` (:meth:`solve`).
    build_time_s : float
        Time [s] the build took.
    """

    def __init__(
        self,
        tire: TireParameters,
        *,
        rate_limited: bool = False,
        transcription: TranscriptionOptions | None = None,
        solver: SolverOptions | None = None,
        friction=None,
    ) -> None:
        start = time.perf_counter()
        t = transcription or TranscriptionOptions()
        self.transcription, self.options = t, solver or SolverOptions()
        self.rate_limited, self.structure = bool(rate_limited), structure_key(tire)
        self.friction = friction
        parts, self.layout, self.n_eq = build_parts(
            tire, self.rate_limited, t.nodes, t.degree, t.mesh_grading, t.control_penalty, friction
        )
        self.ipopt = IpoptRun("braking", self.options, parts)
        self.n_g = self.ipopt.nlp["g"].size1()
        self.solver, self.stop_rule = self.ipopt.solver, self.ipopt.stop_rule
        self.scales = scales_function(tire)
        self.grading = t.mesh_grading
        self.build_time_s = time.perf_counter() - start

    @classmethod
    def for_problem(
        cls,
        problem: BrakingProblem,
        *,
        tire: TireParameters,
        transcription: TranscriptionOptions | None = None,
        solver: SolverOptions | None = None,
    ) -> BrakingSolver:
        """The cached solver (:func:`braking_solver`) that fits ``problem``."""
        return braking_solver(
            tire,
            problem.rate_limited,
            transcription or TranscriptionOptions(),
            solver or SolverOptions(),
            problem.friction,
        )

    def numeric_scales(self, P) -> dict[str, float]:
        """The scales (:func:`.scaling.scales`) at the parameters P."""
        return {k: float(v) for k, v in self.scales(P=P).items()}

    def slip_free(self, problem: BrakingProblem, w, sc: dict) -> np.ndarray:
        """Collocation points where the slip bound is lifted, judged on the vector ``w``.

        Free are the points in the onset window (t < ``problem.onset_window``
        on w's time scale), and all points of a short stop: one whose
        point-mass distance v0^2/(2 a_ref) is below RELEASE_LENGTHS
        relaxation lengths FxM/(sxM*cx) of the tire.  There the tire force
        never settles, it lags the slip, and the optimal slip lies beyond
        sxM, away from the characteristic's kink (:mod:`.transcription`).
        """
        tf = float(np.asarray(w, dtype=float)[0]) * sc["time"]
        t = collocation_times(mesh(self.layout.nodes, self.grading), self.layout.degree) * tf
        length = sc["xe"] / (sc["sigma"] * sc["hx"])
        if sc["x"] < RELEASE_LENGTHS * length:
            return np.ones(t.size, dtype=bool)
        return t < problem.onset_window

    def bound_parts(self, problem: BrakingProblem, free) -> BoundParts:
        """The bounds, affine in the scales, with the slip bound lifted where ``free``."""
        return bound_parts(
            self.layout,
            self.rate_limited,
            self.n_eq,
            self.n_g,
            problem.slip_margin,
            free,
            slip_peak_factor(problem.friction),
        )

    def bounds(self, sc: dict, problem: BrakingProblem, free) -> dict:
        """lbx, ubx, lbg, ubg at the numeric scales ``sc`` (slip bound lifted where ``free``)."""
        return self.bound_parts(problem, free).at(bound_terms(sc))

    def bounds_function(self, problem: BrakingProblem, free) -> ca.Function:
        """``P -> (lbx, ubx, lbg, ubg)`` as a CasADi Function (for d(bound)/dP by AD)."""
        return self.bound_parts(problem, free).function(self.scales)

    def guess(
        self, problem: BrakingProblem, *, tire, car, sc: dict, kind: str | None = None
    ) -> np.ndarray:
        """The initial guess ``kind`` (:mod:`.guess`; default the solver's options').

        The kind of guess is not part of the NLP's structure, so one cached
        solver serves every kind: callers pass the kind they asked for.
        """
        kind = self.transcription.guess if kind is None else kind
        return initial_guess(problem, tire, car, self.layout, self.grading, sc, kind)

    def solve(
        self,
        problem: BrakingProblem,
        *,
        tire: TireParameters,
        car: QuarterCarParameters,
        initial: np.ndarray | NlpSolution | None = None,
        parameters: np.ndarray | None = None,
        guess: str | None = None,
        max_wall_time: float | None = None,
        max_iter: int | None = None,
    ) -> BrakingResult:
        """Solve ``problem`` for this tire and car.

        Parameters
        ----------
        problem : BrakingProblem
        tire, car : parameters (the tire of this solver's structure)
        initial : ndarray or NlpSolution, optional
            A scaled decision vector to start from, or the ``nlp`` of an
            earlier result: then its multipliers start IPOPT too and its
            slip bound keeps its layout (``slip_free``), so that the NLP stays
            the same (use solver options with warm-start settings).
        parameters : ndarray, optional
            The NLP parameter vector P to solve at instead of
            :func:`.problem.parameter_vector` of problem, tire and car
            (e.g. one entry perturbed, for a check by differences); the
            guess, if one is made, still comes from problem, tire and car.
        guess : str, optional
            The kind of initial guess (:mod:`.guess`) where ``initial`` is
            not given; default the one of the solver's transcription options.
        max_wall_time : float, optional
            Wall-time limit of this solve [s], checked at every IPOPT
            iteration (:mod:`ocp.core.limits`); a solve stopped by it has the
            status "Time_Budget".
        max_iter : int, optional
            Iteration cap of this solve, below the options' ``max_iter``; a
            solve stopped by it has the status "Maximum_Iterations_Exceeded".

        Returns
        -------
        BrakingResult
            With ``nlp`` and ``scales``; ``success`` False when IPOPT failed
            (see :func:`solve_mesh` for raising instead).
        """
        self._check(problem, tire)
        check_can_stop(problem, tire, car)
        P = parameter_vector(problem, tire, car)
        if parameters is not None:
            P = self._checked_parameters(parameters, P.size)
        sc = self.numeric_scales(P)
        args = {"p": P}
        if isinstance(initial, NlpSolution):
            args.update(x0=initial.x, lam_x0=initial.lam_x, lam_g0=initial.lam_g)
            free = initial.slip_free
        else:
            kind = guess or self.transcription.guess
            w0 = (
                self.guess(problem, tire=tire, car=car, sc=sc, kind=kind)
                if initial is None
                else initial
            )
            args["x0"] = self._checked_initial(w0)
            free = self.slip_free(problem, args["x0"], sc)
        args.update(self.bounds(sc, problem, free))
        sol, stats = self.ipopt(max_wall_time=max_wall_time, max_iter=max_iter, **args)
        nlp = _nlp_solution(sol, args, free)
        stats["guess"] = guess or self.transcription.guess
        return _result(self, problem, tire, sc, nlp, stats)

    def _check(self, problem: BrakingProblem, tire: TireParameters) -> None:
        if problem.rate_limited != self.rate_limited:
            rule = f"must match the solver's rate limit ({'on' if self.rate_limited else 'off'})"
            raise ParameterError("rate", problem.rate, rule)
        if structure_key(tire) != self.structure:
            raise ParameterError("tire", "structure", "must match the solver's tire structure")
        if problem.friction != self.friction:
            rule = "must be the solver's road (BrakingSolver(..., friction=problem.friction))"
            raise ParameterError("friction", problem.friction, rule)

    @staticmethod
    def _checked_parameters(P, size: int) -> np.ndarray:
        P = np.asarray(P, dtype=float).ravel()
        if P.size != size or not np.all(np.isfinite(P)):
            raise ParameterError("parameters", P.size, f"must be {size} finite numbers")
        return P

    def _checked_initial(self, w0) -> np.ndarray:
        w0 = np.asarray(w0, dtype=float).ravel()
        if w0.size != self.layout.size:
            raise ParameterError("initial", w0.size, f"must have {self.layout.size} entries")
        if not np.all(np.isfinite(w0)):
            raise ParameterError("initial", "non-finite entries", "must be finite")
        return w0


_SOLVERS = keyed_cache("ocp.problems.braking.solve._SOLVERS")


def braking_solver(
    tire: TireParameters,
    rate_limited: bool,
    transcription: TranscriptionOptions,
    solver: SolverOptions,
    friction=None,
) -> BrakingSolver:
    """The cached solver for this structure and road (built on first use)."""
    key = (
        structure_key(tire),
        rate_limited,
        transcription.structure(),
        solver.structure(),
        friction,
    )
    return _SOLVERS.get(
        key,
        lambda: BrakingSolver(
            tire,
            rate_limited=rate_limited,
            transcription=transcription,
            solver=solver,
            friction=friction,
        ),
    )


def numeric_scales(bs: BrakingSolver, P: np.ndarray) -> dict[str, float]:
    """The scales of :func:`.scaling.scales` at the parameters P."""
    return bs.numeric_scales(P)


def solve_mesh(
    problem: BrakingProblem,
    *,
    tire: TireParameters,
    car: QuarterCarParameters,
    transcription: TranscriptionOptions | None = None,
    solver: SolverOptions | None = None,
    initial: np.ndarray | NlpSolution | None = None,
    max_wall_time: float | None = None,
    max_iter: int | None = None,
) -> BrakingResult:
    """Minimum-distance braking to stand-still: one solve on one mesh (see :mod:`.problem`).

    The search of :func:`.robust.solve_braking` calls this once per start
    and mesh.

    Parameters
    ----------
    problem : BrakingProblem
        v0 [m/s], slope [deg], TBmax [N m], rate limit [N m/s].
    tire, car : tmeasy_sym parameters
    transcription : TranscriptionOptions, optional
    solver : SolverOptions, optional
    initial : ndarray or NlpSolution, optional
        A scaled decision vector to start from (e.g. ``result.stats["w"]``
        of a solve with the same structure) instead of the guess, or a
        result's ``nlp`` (see :meth:`BrakingSolver.solve`).
    max_wall_time, max_iter : optional
        Limits of this solve [s, iterations] (:meth:`BrakingSolver.solve`).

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
    solver = solver or SolverOptions()
    bs = BrakingSolver.for_problem(problem, tire=tire, transcription=transcription, solver=solver)
    guess = (transcription or TranscriptionOptions()).guess
    result = bs.solve(
        problem,
        tire=tire,
        car=car,
        initial=initial,
        guess=guess,
        max_wall_time=max_wall_time,
        max_iter=max_iter,
    )
    if not result.success and solver.throw:
        raise SolverError(result.message)
    return result


def _nlp_solution(sol: dict, args: dict, free) -> NlpSolution:
    def arr(v):
        return np.array(v, dtype=float).ravel()

    return NlpSolution(
        x=arr(sol["x"]),
        f=float(sol["f"]),
        g=arr(sol["g"]),
        lam_x=arr(sol["lam_x"]),
        lam_g=arr(sol["lam_g"]),
        lam_p=arr(sol["lam_p"]),
        lbx=arr(args["lbx"]),
        ubx=arr(args["ubx"]),
        lbg=arr(args["lbg"]),
        ubg=arr(args["ubg"]),
        p=arr(args["p"]),
        slip_free=np.asarray(free, dtype=bool),
    )


def _result(bs: BrakingSolver, problem, tire, sc, nlp: NlpSolution, stats) -> BrakingResult:
    status = str(stats["return_status"])
    t, traj, tf = trajectories(bs, tire, nlp.p, sc, nlp.x)
    message = (
        f"IPOPT: {status} after {stats['iter_count']} iterations"
        f" (v0 = {problem.v0:g} m/s, slope = {problem.slope_deg:g} deg,"
        f" N = {bs.layout.nodes})"
    )
    return BrakingResult(
        status=status,
        success=status in SOLVED,
        message=message,
        stopping_distance_m=float(traj["x [m]"][-1]),
        stopping_time_s=tf,
        t=t,
        outputs=traj,
        iterations=int(stats["iter_count"]),
        solve_time_s=float(stats["t_wall_total"]),
        nodes=bs.layout.nodes,
        mesh=mesh(bs.layout.nodes, bs.grading) * tf,
        objective=nlp.f,
        stats={
            "build_time_s": bs.build_time_s,
            "guess": stats["guess"],
            "w": nlp.x,
            "n_call_nlp_f": int(stats.get("n_call_nlp_f", 0)),
        },
        problem=problem,
        nlp=nlp,
        scales=dict(sc),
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
    tau = collocation_times(mesh(layout.nodes, bs.grading), layout.degree)
    t = np.concatenate([[0.0], tau]) * tf
    F = torque_function(tire, bs.friction).map(X.shape[1])
    pt, pc = (np.array(v).ravel() for v in split_parameters(tire, ca.DM(P)))
    alpha = float(nlp_parameter_layout(tire).unpack(np.asarray(P, dtype=float))["alpha"])
    _, Fx, _, sxN, _, rOmega = (np.array(v).ravel() for v in F(X, 0.0, TB, alpha, pt, pc))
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
