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
   lam * d(bound)/dP for bounds that move with P; dx_ref/dP and d(bound)/dP
   by automatic differentiation of CasADi Functions of P.  It needs neither a unique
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

import casadi as ca
import numpy as np

from ocp.core.options import SolverOptions, TranscriptionOptions
from ocp.problems.braking.problem import PROBLEM_PARAMETERS, BrakingProblem
from ocp.problems.braking.result import BrakingResult, NlpSolution
from ocp.problems.braking.solve import BrakingSolver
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
    """A :class:`ocp.problems.braking.problem.BrakingProblem`, default 20 m/s on a flat road."""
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


def solve_nlp(bs: BrakingSolver, problem, tire, car, initial, parameters=None) -> BrakingResult:
    """One solve of ``bs``; a SolverError when IPOPT does not succeed.

    ``initial`` None (the guess), a decision vector or an
    :class:`~ocp.problems.braking.result.NlpSolution` (warm start, same slip-bound layout);
    ``parameters`` a P to use instead of the problem's, tire's and car's.
    """
    result = bs.solve(problem, tire=tire, car=car, initial=initial, parameters=parameters)
    if not result.success:
        raise SolverError(result.message)
    return result


def bound_rates(bs: BrakingSolver, problem, nlp: NlpSolution) -> dict[str, np.ndarray]:
    """d(bound)/dP of lbx, ubx, lbg, ubg (n x len(P)) by automatic differentiation.

    The bounds are a CasADi Function of P
    (:meth:`ocp.problems.braking.solve.BrakingSolver.bounds_function`, with the solve's
    slip-bound layout); absent (infinite) bounds do not move.
    """
    F = bs.bounds_function(problem, nlp.slip_free)
    P = ca.SX.sym("P", nlp.p.size)
    out = F(P=P)
    J = ca.Function("bound_rates", [P], [ca.jacobian(out[k], P) for k in BOUND_KEYS])
    return {k: np.array(v) for k, v in zip(BOUND_KEYS, J(nlp.p), strict=True)}


#: Names of the bound vectors of the NLP.
BOUND_KEYS = ("lbx", "ubx", "lbg", "ubg")


def _bound_terms(nlp: NlpSolution, rates) -> np.ndarray:
    """-sum(lam * d(active bound)/dP): the bounds' part of df*/dP."""
    out = np.zeros(rates["lbx"].shape[1])
    for lam, lo, hi in ((nlp.lam_x, "lbx", "ubx"), (nlp.lam_g, "lbg", "ubg")):
        d = np.where(lam[:, None] < 0, rates[lo], rates[hi])
        out -= lam @ d
    return out


def reference_rate(bs: BrakingSolver, P) -> np.ndarray:
    """dx_ref/dP at P by automatic differentiation of the scales Function."""
    Ps = ca.SX.sym("P", np.size(P))
    x_ref = bs.scales(P=Ps)["x"]
    return np.array(ca.Function("dx_ref", [Ps], [ca.jacobian(x_ref, Ps)])(P)).ravel()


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
    initial : NlpSolution, optional
        ``stats["solution"]`` of a nearby solve: warm start.

    Returns
    -------
    SensitivityResult with the output ``stopping_distance_m`` [m]; its stats
    hold the ocp's penalized distance, IPOPT's iterations and the solution
    (``stats["solution"]``, the :class:`~ocp.problems.braking.result.NlpSolution`, for warm
    starts).
    """
    problem = problem or braking_problem()
    transcription = transcription or TranscriptionOptions()
    solver = solver or SolverOptions()
    indices = nlp_indices(tire, parameters)
    start = time.perf_counter()
    bs, result, solve_stats = solve_optimum(
        problem, tire, car, transcription, solver, initial=initial
    )
    gradient, stats = _distance_gradient(bs, problem, result, indices)
    values = dict(zip(nlp_parameter_names(tire), result.nlp.p, strict=True))
    chosen = {n: float(values[n]) for n in parameters}
    out = output_sensitivity(stats["distance_m"], "m", gradient, tuple(parameters), chosen)
    stats.update(
        wall_time_s=time.perf_counter() - start,
        iterations=solve_stats["iterations"],
        ocp_distance_m=solve_stats["ocp_distance_m"],
    )
    stats["solution"] = result.nlp
    return SensitivityResult(
        parameters=chosen,
        outputs={"stopping_distance_m": out},
        method="cost sensitivity -lam_p of the penalty-free NLP (envelope theorem)",
        stats=stats,
    )


def _penalty_free(solver, transcription, problem, tire) -> BrakingSolver:
    """The warm-start solver of the ocp's NLP with control_penalty = 0."""
    free = dataclasses.replace(transcription, control_penalty=0.0)
    warm = dataclasses.replace(solver, ipopt=(*solver.ipopt, *WARM))
    return BrakingSolver.for_problem(problem, tire=tire, transcription=free, solver=warm)


def solve_optimum(problem, tire, car, transcription, solver, *, initial=None):
    """The penalty-free braking optimum: ``(solver, result, stats)``.

    The ocp's NLP is solved from its guess, then polished with
    control_penalty = 0 from that solution and its multipliers (module
    docstring).  With ``initial`` (the ``nlp`` of a nearby problem's
    result) the polish solver starts there instead and the ocp's solve is
    the fallback.  ``stats`` holds ``ocp_distance_m`` (the penalized
    optimum's distance, NaN after a warm start) and ``iterations`` of both
    solves.
    """
    free = _penalty_free(solver, transcription, problem, tire)
    if initial is not None:
        try:
            result = solve_nlp(free, problem, tire, car, initial)
            return free, result, {"iterations": result.iterations, "ocp_distance_m": math.nan}
        except SolverError:
            pass  # fall back to the ocp's solve from its guess
    bs = BrakingSolver.for_problem(problem, tire=tire, transcription=transcription, solver=solver)
    first = solve_nlp(bs, problem, tire, car, None)
    polished = solve_nlp(free, problem, tire, car, first.nlp)
    stats = {
        "iterations": first.iterations + polished.iterations,
        "ocp_distance_m": first.stopping_distance_m,
    }
    return free, polished, stats


def _distance_gradient(bs, problem, result: BrakingResult, indices):
    """dD/dP from the cost sensitivity of the penalty-free NLP (module docstring)."""
    nlp, x_ref = result.nlp, result.scales["x"]
    df = -nlp.lam_p + _bound_terms(nlp, bound_rates(bs, problem, nlp))
    gradient = (reference_rate(bs, nlp.p) * nlp.f + x_ref * df)[indices]
    stats = {
        "distance_m": result.stopping_distance_m,
        "x_ref_m": x_ref,
        "objective_m": x_ref * nlp.f,
    }
    return gradient, stats
