"""Post-optimal sensitivities of the minimum-distance braking OCP (package ``ocp``).

The NLP of :mod:`ocp` has the parameters P = (v0, alpha, TBmax, rate,
p_tire, p_car) and the scaled objective f = x(tf)/x_ref(P) + w*penalty(u),
x_ref the point-mass distance and w a small weight on the control's changes
(it damps the chattering of the singular arc).

1. The ocp's NLP is solved as the ocp configures it (its guess, its w).
2. It is polished: re-solved with w = 0 on the same mesh and bounds,
   warm-started from (1) with its multipliers (about 20 iterations).  Its
   optimum J* = x_ref*f* is the stopping distance D itself; the ocp's
   penalized figure is kept in the stats (``ocp_distance_m``, 1 mm more).
3. Cost sensitivity (envelope theorem): dD/dP = (dx_ref/dP)*f* + x_ref*df*/dP
   with df*/dP = -lam_p (CasADi's multiplier of the parameters) minus
   lam * d(bound)/dP for bounds that move with P.  It needs neither a unique
   primal solution nor strict complementarity, unlike primal sensitivities
   dw*/dP through the KKT matrix, which is singular here (the slip bound is
   touched along the whole stop with vanishing multipliers).  Without step
   2, -lam_p would differentiate D plus the penalty and miss dD/dvN and
   dD/dcx by about 0.3 % and 0.6 %.
4. The check is central differences of warm-started re-solves of the same
   penalty-free NLP (:func:`studies.braking_sweep.resolve_differences`).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ocp.guess import initial_guess
from ocp.options import SolverOptions, TranscriptionOptions
from ocp.problem import PROBLEM_PARAMETERS, BrakingProblem, check_can_stop, parameter_vector
from ocp.solve import braking_solver, numeric_scales, trajectories
from tmeasy_sym.errors import ParameterError, SolverError

from .options import model_names
from .results import SensitivityResult, output_sensitivity

#: The default maneuver: braking from 20 m/s on a flat road.
DEFAULT_PROBLEM = {"v0": 20.0, "slope_deg": 0.0}
#: IPOPT options of the warm-started re-solves (docs/studies.md#braking, step 2).
WARM = (
    ("warm_start_init_point", "yes"),
    ("mu_init", 1e-7),
    ("warm_start_bound_push", 1e-9),
    ("warm_start_mult_bound_push", 1e-9),
    ("warm_start_slack_bound_push", 1e-9),
)


def braking_problem(**fields) -> BrakingProblem:
    """A :class:`ocp.problem.BrakingProblem`, default 20 m/s on a flat road."""
    known = {f.name for f in dataclasses.fields(BrakingProblem)}
    for name, value in fields.items():
        if name not in known:
            raise ParameterError(name, value, f"is not a braking option; known: {sorted(known)}")
    return BrakingProblem(**{**DEFAULT_PROBLEM, **fields})


def nlp_parameter_names(tire) -> tuple[str, ...]:
    """Names of the entries of the NLP parameter vector P."""
    return (*PROBLEM_PARAMETERS, *model_names(tire))


def nlp_indices(tire, parameters: Sequence[str]) -> list[int]:
    """Positions of ``parameters`` in P; an unknown name is a ParameterError."""
    known = nlp_parameter_names(tire)
    for name in parameters:
        if name not in known:
            raise ParameterError("parameters", name, f"known: {', '.join(known)}")
    return [known.index(n) for n in parameters]


@dataclass(frozen=True)
class Bounds:
    """lbx, ubx, lbg, ubg of the ocp's NLP as a function of P.

    The ocp lays its bounds out for a stop time ``tf`` [s] (the guess's; a
    window after the brake onset is left free), so a problem keeps the
    ``tf`` of its first solve for re-solves and derivatives: the NLP then
    stays the same.
    """

    solver: Any
    problem: BrakingProblem
    tf: float

    def __call__(self, P) -> dict:
        """The bounds at the parameters P."""
        return self.solver.bounds(numeric_scales(self.solver, P), self.problem, self.tf)


def solve_nlp(bs, bounds: Bounds, P, x0, lam_x0=None, lam_g0=None) -> dict:
    """Call the ocp's IPOPT solver; the solution with its multipliers and ``iterations``.

    Raises
    ------
    SolverError
        IPOPT did not succeed; the message holds its status.
    """
    args = {"x0": x0, "p": P, **bounds(P)}
    if lam_x0 is not None:
        args.update(lam_x0=lam_x0, lam_g0=lam_g0)
    sol = {k: np.array(v).ravel() for k, v in bs.solver(**args).items()}
    stats = bs.solver.stats()
    if not stats["success"]:
        raise SolverError(
            f"IPOPT: {stats['return_status']} after {stats['iter_count']} iterations"
        )
    return {**sol, "iterations": int(stats["iter_count"]), "bounds": bounds}


def bound_rates(bounds: Bounds, P, step: float = 1e-6) -> dict[str, np.ndarray]:
    """d(bound)/dP of lbx, ubx, lbg, ubg (n x len(P)) by central differences.

    The bounds are numbers computed from P by the ocp (affine in its scales),
    so the differences are exact to rounding; absent (infinite) bounds give 0.
    """
    rates = {k: [] for k in ("lbx", "ubx", "lbg", "ubg")}
    for i in range(P.size):
        h = step * max(abs(P[i]), 1.0)
        up, down = P.copy(), P.copy()
        up[i] += h
        down[i] -= h
        bu, bd = bounds(up), bounds(down)
        for k in rates:
            with np.errstate(invalid="ignore"):  # inf - inf of absent bounds
                d = (np.asarray(bu[k], float) - np.asarray(bd[k], float)) / (2 * h)
            rates[k].append(np.where(np.isfinite(d), d, 0.0))
    return {k: np.column_stack(v) for k, v in rates.items()}


def _bound_terms(sol, rates) -> np.ndarray:
    """-sum(lam * d(active bound)/dP): the bounds' part of df*/dP."""
    out = np.zeros(rates["lbx"].shape[1])
    for lam, lo, hi in ((sol["lam_x"], "lbx", "ubx"), (sol["lam_g"], "lbg", "ubg")):
        d = np.where(lam[:, None] < 0, rates[lo], rates[hi])
        out -= lam @ d
    return out


def distance_at(bs, tire, P, w) -> tuple[float, float, np.ndarray]:
    """D [m], x_ref [m] and dx_ref/dP at the solution w."""
    sc = numeric_scales(bs, P)
    _, traj, _ = trajectories(bs, tire, P, sc, w)
    Ps = ca.MX.sym("P", P.size)
    x_ref = bs.scales(P=Ps)["x"]
    dx = ca.Function("dx_ref", [Ps], [ca.jacobian(x_ref, Ps)])
    return float(traj["x [m]"][-1]), sc["x"], np.array(dx(P)).ravel()


def braking_sensitivities(
    *,
    tire,
    car,
    problem: BrakingProblem | None = None,
    parameters: Sequence[str] = ("vN", "cx"),
    transcription: TranscriptionOptions | None = None,
    solver: SolverOptions | None = None,
    initial: dict | None = None,
) -> SensitivityResult:
    """The optimal stopping distance and its exact post-optimal derivatives.

    Parameters
    ----------
    tire, car : parameters
    problem : BrakingProblem, optional
        Default :func:`braking_problem` (20 m/s, flat road).
    parameters : sequence of str
        Entries of the NLP parameters by name (:func:`nlp_parameter_names`).
    transcription, solver : ocp options, optional
    initial : dict, optional
        ``stats["solution"]`` of a nearby solve: warm start.

    Returns
    -------
    SensitivityResult with the output ``stopping_distance_m`` [m]; its stats
    hold the ocp's penalized distance, IPOPT's iterations and the solution
    (for warm starts).
    """
    problem = problem or braking_problem()
    transcription = transcription or TranscriptionOptions()
    solver = solver or SolverOptions()
    indices = nlp_indices(tire, parameters)
    start = time.perf_counter()
    bs, P, sol = solve_optimum(problem, tire, car, transcription, solver, initial=initial)
    gradient, stats = _distance_gradient(bs, tire, P, sol, indices)
    values = dict(zip(nlp_parameter_names(tire), P, strict=True))
    chosen = {n: float(values[n]) for n in parameters}
    out = output_sensitivity(stats["distance_m"], "m", gradient, tuple(parameters), chosen)
    stats.update(
        wall_time_s=time.perf_counter() - start,
        iterations=sol["iterations"],
        ocp_distance_m=sol["ocp_distance_m"],
    )
    stats["solution"] = {k: sol[k] for k in ("x", "lam_x", "lam_g", "bounds")}
    return SensitivityResult(
        parameters=chosen,
        outputs={"stopping_distance_m": out},
        method="cost sensitivity -lam_p of the penalty-free NLP (envelope theorem)",
        stats=stats,
    )


def _penalty_free(solver, transcription, problem, tire):
    """The warm-start solver of the ocp's NLP with control_penalty = 0."""
    free = dataclasses.replace(transcription, control_penalty=0.0)
    warm = dataclasses.replace(solver, ipopt=(*solver.ipopt, *WARM))
    return braking_solver(tire, problem.rate_limited, free, warm)


def _warm(bs, problem, P, start: dict) -> dict:
    bounds = Bounds(bs, problem, start["bounds"].tf)
    return solve_nlp(bs, bounds, P, start["x"], start["lam_x"], start["lam_g"])


def solve_optimum(problem, tire, car, transcription, solver, *, initial=None):
    """The penalty-free braking optimum with its multipliers: ``(solver, P, solution)``.

    The ocp's :class:`~ocp.result.BrakingResult` holds the primal solution
    only, so the ocp's cached solvers (:func:`ocp.solve.braking_solver`) are
    called here directly: the ocp's NLP from its initial guess, then the
    polish with control_penalty = 0 (module docstring).  With ``initial``
    (``stats["solution"]`` of a nearby problem) the polish solver starts
    there instead and the ocp's solve is the fallback.  The solution holds
    ``ocp_distance_m`` (the penalized optimum's distance, NaN after a warm
    start) and ``iterations`` of both solves.
    """
    check_can_stop(problem, tire, car)
    P = parameter_vector(problem, tire, car)
    free = _penalty_free(solver, transcription, problem, tire)
    if initial is not None:
        try:
            return free, P, {**_warm(free, problem, P, initial), "ocp_distance_m": math.nan}
        except SolverError:
            pass  # fall back to the ocp's solve from its guess
    bs = braking_solver(tire, problem.rate_limited, transcription, solver)
    sc = numeric_scales(bs, P)
    w0 = initial_guess(problem, tire, car, bs.layout, bs.grading, sc, transcription.guess)
    # As ocp.solve.solve_braking: the bounds are laid out for the guess's stop time.
    first = solve_nlp(bs, Bounds(bs, problem, float(w0[0]) * sc["time"]), P, w0)
    polished = _warm(free, problem, P, first)
    polished["iterations"] += first["iterations"]
    polished["ocp_distance_m"] = distance_at(bs, tire, P, first["x"])[0]
    return free, P, polished


def _distance_gradient(bs, tire, P, sol, indices):
    """dD/dP from the cost sensitivity of the penalty-free NLP (module docstring)."""
    D, x_ref, dx_ref = distance_at(bs, tire, P, sol["x"])
    df = -sol["lam_p"] + _bound_terms(sol, bound_rates(sol["bounds"], P))
    gradient = (dx_ref * float(sol["f"][0]) + x_ref * df)[indices]
    return gradient, {"distance_m": D, "x_ref_m": x_ref, "objective_m": x_ref * float(sol["f"][0])}
