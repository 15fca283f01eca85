"""Build the NLP of a core problem once, solve it for any parameters and starts.

:class:`CoreSolver` holds the IPOPT solver (MUMPS, the options of
:class:`ocp.core.options.SolverOptions`: tolerance, barrier start, pivot order,
workspace, BLAS threads, the derivatives "expanded" or "structured"), the
bounds and the layout.  :meth:`CoreSolver.solve` returns an
:class:`OcpSolution`; a per-solve wall-time limit and iteration cap come
from :class:`ocp.core.limits.StopRule` (status ``Time_Budget``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from tmeasy_sym.cache import call_lock
from tmeasy_sym.errors import ParameterError, SolverError

from .blas import limit_threads
from .limits import StopRule
from .nlp import Bounds, build, physical_function
from .options import SolverOptions
from .problem import OptimalControlProblem
from .slip import slip_variable, speed_value
from .structured import BlockNlp, structured_nlp
from .transcription import Transcription

#: IPOPT statuses that count as solved.
SOLVED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def nlp_and_options(options: SolverOptions, parts: BlockNlp) -> tuple[dict, dict]:
    """The NLP ``{x, p, f, g}`` and ``nlpsol``'s options for ``parts``.

    "expanded": CasADi's own derivatives of the NLP expanded to one SX graph;
    "structured": the interval blocks' derivatives mapped and scattered
    (:mod:`ocp.core.structured`), the NLP's functions kept as MX (with the mapped
    SX interval Function inside) unless ``options.expand``.  Where the blocks'
    derivatives are compiled (``options.jit``) and the NLP is not expanded, its
    constraints go through the compiled block too (``options.jit_constraints``,
    default True): IPOPT evaluates them at every
    trial point, and in CasADi's virtual machine they were the largest callback
    of the braking NLP (33 of 48 ms at N = 100); the values are the same.
    """
    opts = {"print_time": False, "ipopt": options.ipopt_options()}
    if options.derivatives == "expanded":
        return parts.nlp(), {**opts, "expand": True}
    functions, residual = structured_nlp(parts, map_mode=options.map_mode, jit=options.jit)
    compiled = options.jit_constraints and not options.expand
    nlp = parts.nlp(residual) if compiled else parts.nlp()
    return nlp, {**opts, "expand": options.expand, **functions}


class IpoptRun:
    """IPOPT on a structured NLP, with the per-solve limits of :mod:`ocp.core.limits`.

    What every solver of the package builds the same way: the BLAS threads
    limited (``options.blas_threads``), the NLP and ``nlpsol``'s options from
    :func:`nlp_and_options`, and a :class:`~ocp.core.limits.StopRule` as
    IPOPT's iteration callback.  A call is one solve: the rule armed with its
    limits, one thread at a time on the instance (IPOPT's is not safe in two
    at once); it returns ``(out, stats)``, ``stats`` with ``t_wall_total``
    [s] and, where the rule stopped the run, the rule's reason (e.g.
    ``Time_Budget``) as its ``return_status``.

    Attributes
    ----------
    nlp : dict
        ``{x, p, f, g}`` as given to ``nlpsol``.
    solver : casadi.Function
        The ``nlpsol`` instance.
    stop_rule : StopRule
    """

    def __init__(
        self, name: str, options: SolverOptions, parts: BlockNlp, limits: str | None = None
    ) -> None:
        limit_threads(options.blas_threads)
        self.nlp, opts = nlp_and_options(options, parts)
        self.stop_rule = StopRule(limits or f"{name}_limits")
        opts["iteration_callback"] = self.stop_rule
        self.solver = ca.nlpsol(name, "ipopt", self.nlp, opts)

    def __call__(self, *, max_wall_time=None, max_iter=None, **args) -> tuple[dict, dict]:
        """One solve with ``nlpsol``'s arguments ``args`` (x0, p, lbx, ...)."""
        with call_lock(self.solver):
            self.stop_rule.arm(max_wall_time, max_iter)
            start = time.perf_counter()
            out = self.solver(**args)
            stats = {**self.solver.stats(), "t_wall_total": time.perf_counter() - start}
        if self.stop_rule.reason and stats["return_status"] == "User_Requested_Stop":
            stats["return_status"] = self.stop_rule.reason
        return out, stats


@dataclass(frozen=True, slots=True, kw_only=True)
class Guess:
    """An initial guess in the model's units: states and controls along times ``t`` [s].

    ``x`` is (states x len(t)), ``u`` (controls x len(t)); ``end_time`` [s]
    the guessed T (the problem's fixed one where None); ``z`` (algebraic
    states x len(t)) the algebraic states' guess where the problem has some
    (None: zero).
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    end_time: float | None = None
    z: np.ndarray | None = None


@dataclass(frozen=True, slots=True, kw_only=True)
class OcpSolution:
    """One solve of a core problem.

    Attributes
    ----------
    t : ndarray
        Times [s]: 0 and the d*N collocation points.
    x : ndarray
        States (model's units, e.g. Omega [rad/s]) along t.
    u : ndarray
        Controls along t (the interval's value; rate-limited ones as states).
    rates : ndarray
        The NLP's controls per interval in the model's units (a control's
        value, or its rate [unit/s] with a rate limit).
    mesh : ndarray
        Mesh times [s] (N + 1).
    end_time : float
        T [s].
    cost : float
        The scaled objective J.
    success, status, message, iterations, solve_time_s
        IPOPT's outcome.
    w, lam_x, lam_g, P : ndarray
        The scaled decision vector, its multipliers, the parameters.
    z : ndarray
        The algebraic states along t (model units; 0 rows for an ODE model).
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    rates: np.ndarray
    mesh: np.ndarray
    end_time: float
    cost: float
    success: bool
    status: str
    message: str
    iterations: int
    solve_time_s: float
    w: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    P: np.ndarray
    state_names: tuple[str, ...] = ()
    control_names: tuple[str, ...] = ()
    stats: dict = field(default_factory=dict)
    z: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    algebraic_names: tuple[str, ...] = ()

    def state(self, name: str) -> np.ndarray:
        """The state or algebraic state ``name`` along :attr:`t`."""
        if name in self.algebraic_names:
            return self.z[self.algebraic_names.index(name)]
        if name not in self.state_names:
            names = self.state_names + self.algebraic_names
            raise ParameterError("state", name, f"must be one of {names}")
        return self.x[self.state_names.index(name)]

    def control(self, name: str) -> np.ndarray:
        """The control ``name`` along :attr:`t`."""
        if name not in self.control_names:
            raise ParameterError("control", name, f"must be one of {self.control_names}")
        return self.u[self.control_names.index(name)]


class CoreSolver:
    """The built NLP of ``problem`` on ``transcription`` with IPOPT.

    Parameters
    ----------
    problem : OptimalControlProblem
    transcription : Transcription
    options : SolverOptions
        Default ``SolverOptions(jit=False)``: the structured derivatives
        (:mod:`ocp.core.structured`: one interval differentiated, mapped over
        the N intervals) without compiling them.  Measured on the launch
        (2 s, N = 40 / 80, build and solve [s]): paper tire 0.29 and 0.27 /
        0.28 and 3.3 against 0.81 and 0.27 / 1.7 and 1.7 expanded (CasADi's
        own derivatives of the whole NLP as one SX graph); hmmwv 0.32 and
        0.32 / 0.24 and 0.78 against 1.17 and 0.39 / 2.65 and 0.83.
        ``jit=True`` compiles the interval's derivatives once per model into
        the kernel cache (~5 s the first time), then solves 1.3 to 2 times
        faster.
    """

    def __init__(
        self,
        problem: OptimalControlProblem,
        transcription: Transcription | None = None,
        options: SolverOptions | None = None,
    ) -> None:
        self.problem = problem
        self.transcription = transcription or Transcription()
        self.options = options or SolverOptions(jit=False)
        parts, self.layout, self.scaled, rows = build(problem, self.transcription)
        self.bounds = Bounds(problem, self.transcription, self.layout, self.scaled, rows)
        self.ipopt = IpoptRun(f"{problem.name}_nlp", self.options, parts, f"{problem.name}_limits")
        self.nlp, self.solver, self.stop_rule = (
            self.ipopt.nlp,
            self.ipopt.solver,
            self.ipopt.stop_rule,
        )
        lay, npar = self.layout, len(problem.parameters)
        self._physical = physical_function(self.scaled, lay.states, lay.controls, npar)
        z, P = ca.MX.sym("z", lay.states), ca.MX.sym("P", npar)
        self._algebraic = ca.Function("algebraic", [z, P], [self.scaled.algebraic_values(z, P)])

    def parameters(self, P=None) -> np.ndarray:
        """P as a checked vector (the problem's defaults where None)."""
        P = np.asarray(self.problem.values if P is None else P, dtype=float).ravel()
        if P.size != len(self.problem.parameters) or not np.all(np.isfinite(P)):
            rule = f"must be {len(self.problem.parameters)} finite numbers"
            raise ParameterError("parameters", P.size, rule)
        self.problem.check_values(P, "the solve's parameters")
        return P

    def times(self, end_time: float) -> np.ndarray:
        """0 and the collocation times [s] at the end time T (a mesh in time)."""
        return np.r_[0.0, self.transcription.collocation_times()] * end_time

    def placed_times(self, durations) -> tuple[np.ndarray, np.ndarray]:
        """(0 and the collocation times, the mesh times) [s] of the N interval
        ``durations`` [s] (a placed mesh, where each interval has its own)."""
        h = np.asarray(durations, dtype=float).ravel()
        nodes = np.r_[0.0, np.cumsum(h)]
        c = np.array(ca.collocation_points(self.transcription.degree, "radau"))
        return np.r_[0.0, (nodes[:-1, None] + h[:, None] * c[None, :]).ravel()], nodes

    def _guess_durations(self, guess: Guess) -> np.ndarray:
        """The interval durations [s] of a guess on a placed mesh: the times where the
        guessed mesh state passes the mesh points."""
        name, pts = self.transcription.mesh_state, np.asarray(self.transcription.mesh_points)
        row = np.atleast_2d(np.asarray(guess.x, dtype=float))[self.problem.index(name)]
        t = np.asarray(guess.t, dtype=float).ravel()
        if row.size < 2 or not np.all(np.diff(row) > 0):
            rule = "must increase strictly along guess.t (the mesh is placed in it)"
            raise ParameterError(f"guess.x[{name}]", "not increasing", rule)
        tol = 1e-9 * (pts[-1] - pts[0])
        if row[0] > pts[0] + tol or row[-1] < pts[-1] - tol:
            rule = f"must span the mesh points [{pts[0]!r}, {pts[-1]!r}]"
            raise ParameterError(f"guess.x[{name}]", (float(row[0]), float(row[-1])), rule)
        return np.diff(np.interp(pts, row, t))

    def initial(self, guess: Guess, P=None) -> np.ndarray:
        """The scaled decision vector of a :class:`Guess` (interpolated)."""
        return self._initial(guess, self.parameters(P))

    def _initial(self, guess: Guess, P: np.ndarray) -> np.ndarray:
        """:meth:`initial` at the checked parameters ``P``."""
        pr, sc, lay = self.problem, self.scaled, self.layout
        fixed = None if pr.end_time.free else pr.value(pr.end_time.value, P)
        T = guess.end_time or fixed or pr.end_time.guess
        scales, time_scale = sc.numeric(P)
        if self.transcription.is_placed:  # each interval's T_k from the guess's times
            h = self._guess_durations(guess)
            t, nodes = self.placed_times(h)
            # the controls at the intervals' midpoints: an answer's u along t holds interval
            # k's value from its first collocation point to its last, at t_(k+1)
            T_s, mid = h / (np.diff(self.transcription.mesh()) * time_scale), nodes[:-1] + h / 2
        else:
            t, mid = self.times(T), self.transcription.mesh()[:-1] * T
            T_s = T / time_scale
        x = np.array([np.interp(t, guess.t, row) for row in np.atleast_2d(guess.x)])
        u = np.array([np.interp(t, guess.t, row) for row in np.atleast_2d(guess.u)])
        names = tuple(st.name for st in pr.states)
        for slip, w in zip(sc.slips, sc.wheels, strict=True):
            sv = {k: float(v) for k, v in slip.values(pr.parameters, ca.DM(P)).items()}
            v = np.array(speed_value(slip, names, x, ca.DM(P)), dtype=float).ravel()
            sigma = slip_variable(v, np.maximum(x[w], 0.0), sv["r"], sv["vN"], sv["hx"])
            x[w] = np.clip(sigma, -slip.sigma_max / sv["hx"], slip.sigma_max / sv["hx"])
        rows = [x, u[list(sc.rated)]]
        if guess.z is not None and not sc.algebraic:
            raise ParameterError("guess.z", "given", "the problem has no algebraic states")
        if sc.algebraic:
            if guess.z is None:
                rows.append(np.zeros((sc.algebraic, t.size)))
            else:
                zg = np.atleast_2d(np.asarray(guess.z, dtype=float))
                if zg.shape[0] != sc.algebraic:
                    rule = f"must have one row per algebraic state ({sc.algebraic})"
                    raise ParameterError("guess.z", zg.shape[0], rule)
                rows.append(np.array([np.interp(t, guess.t, row) for row in zg]))
        z = np.vstack(rows) / scales[:, None]
        U = np.array([np.interp(mid, guess.t, row) for row in np.atleast_2d(guess.u)])
        for i in sc.rated:
            U[i] = np.gradient(U[i], mid) if mid.size > 1 else 0.0
        U = U / sc.numeric_controls(P)[:, None]
        return lay.join(z[:, 0], z[:, 1:], U, T_s)

    def solve(self, initial, *, P=None, max_wall_time=None, max_iter=None, lam=None):
        """Solve from ``initial`` (a Guess, a scaled vector or an OcpSolution).

        Returns an :class:`OcpSolution` (``success`` False where IPOPT failed;
        never raises for a failed solve).
        """
        P = self.parameters(P)
        if isinstance(initial, Guess):
            w0 = self._initial(initial, P)
        elif isinstance(initial, OcpSolution):
            w0 = np.asarray(initial.w)
        else:
            w0 = np.asarray(initial, dtype=float).ravel()
        if w0.size != self.layout.size or not np.all(np.isfinite(w0)):
            raise ParameterError("initial", w0.size, f"must be {self.layout.size} finite numbers")
        b = self.bounds.at(P, start_time=self._end_time(w0, P))
        w0 = np.clip(w0, b["lbx"], b["ubx"])
        args = {"x0": w0, "p": P, **b}
        if lam is not None:
            args.update(lam_x0=lam[0], lam_g0=lam[1])
        out, stats = self.ipopt(max_wall_time=max_wall_time, max_iter=max_iter, **args)
        status, elapsed = str(stats["return_status"]), stats["t_wall_total"]
        return self._solution(out, P, status, int(stats["iter_count"]), elapsed)

    def _end_time(self, w, P) -> float | None:
        """The end time [s] of the scaled vector ``w`` (None with a fixed one)."""
        if not self.problem.end_time.free:
            return None
        _, _, _, T = self.layout.split(ca.DM(w))
        if self.transcription.is_placed:
            return float(self._durations(T, self.scaled.numeric(P)[1]).sum())
        return float(T[0, -1]) * self.scaled.numeric(P)[1]

    def _durations(self, T, time_scale: float) -> np.ndarray:
        """The interval durations [s] of a placed mesh's scaled times T_k: T_k*dtau_k."""
        return np.array(T).ravel() * np.diff(self.transcription.mesh()) * time_scale

    def _solution(self, out, P, status, iterations, elapsed) -> OcpSolution:
        pr, sc, lay = self.problem, self.scaled, self.layout
        w = np.array(out["x"]).ravel()
        z0, Z, U, T = lay.split(ca.DM(w))
        _, time_scale = sc.numeric(P)
        if self.transcription.is_placed:
            t, mesh = self.placed_times(self._durations(T, time_scale))
            T_end = float(mesh[-1])
        else:
            if T is not None:
                T_end = float(T[0, -1]) * time_scale
            else:
                T_end = pr.value(pr.end_time.value, P)
            t, mesh = self.times(T_end), self.transcription.mesh() * T_end
        Ucol = np.repeat(np.array(U), lay.degree, axis=1)
        zall = np.hstack([np.array(z0), np.array(Z)])
        uall = np.hstack([Ucol[:, :1], Ucol])
        x, u = self._physical.map(zall.shape[1])(zall, uall, P)
        alg = self._algebraic.map(zall.shape[1])(zall, P)
        rates = np.array(U) * sc.numeric_controls(P)[:, None]
        success = status in SOLVED
        message = f"IPOPT: {status} after {iterations} iterations"
        return OcpSolution(
            t=t,
            x=np.array(x),
            u=np.array(u),
            rates=rates,
            mesh=mesh,
            end_time=T_end,
            cost=float(out["f"]),
            success=success,
            status=status,
            message=message,
            iterations=iterations,
            solve_time_s=elapsed,
            w=w,
            lam_x=np.array(out["lam_x"]).ravel(),
            lam_g=np.array(out["lam_g"]).ravel(),
            P=P,
            state_names=tuple(s.name for s in pr.states),
            control_names=tuple(c.name for c in pr.controls),
            z=np.array(alg).reshape(sc.algebraic, zall.shape[1]),
            algebraic_names=tuple(z.name for z in pr.algebraic),
        )


def solve_ocp(problem, initial, *, transcription=None, options=None, P=None, throw=True):
    """Build and solve once: the one-call entry (:class:`CoreSolver` to re-solve).

    Raises
    ------
    SolverError
        IPOPT failed (with ``throw``), naming its status.
    """
    solution = CoreSolver(problem, transcription, options).solve(initial, P=P)
    if throw and not solution.success:
        raise SolverError(f"{problem.name}: {solution.message}")
    return solution
