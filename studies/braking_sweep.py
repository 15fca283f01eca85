"""Checks and sweeps of the braking optimum: re-solves and warm-started sequences."""

from __future__ import annotations

import numpy as np

from ocp.core.options import SolverOptions, TranscriptionOptions

from .braking import (
    braking_problem,
    braking_sensitivities,
    nlp_indices,
    solve_nlp,
    solve_optimum,
)
from .progress import progress_bar


def resolve_differences(
    *,
    tire,
    car,
    problem=None,
    parameters=("vN", "cx"),
    step: float = 1e-3,
    transcription=None,
    solver=None,
) -> dict[str, float]:
    """d(stopping distance)/dp by central differences of warm-started re-solves [m per unit].

    Each perturbed problem p*(1 +- step) is the same penalty-free NLP as in
    :func:`studies.braking.solve_optimum`, solved from the optimum at p with
    its multipliers.  ``solver`` (e.g. a tighter ``tol``) applies to all solves.
    """
    problem = problem or braking_problem()
    transcription = transcription or TranscriptionOptions()
    solver = solver or SolverOptions()
    bs, optimum, _ = solve_optimum(problem, tire, car, transcription, solver)
    P0 = optimum.nlp.p
    out = {}
    for name, i in zip(parameters, nlp_indices(tire, parameters), strict=True):
        h = step * max(abs(P0[i]), 1e-12)
        distance = []
        for sign in (1.0, -1.0):
            P = P0.copy()
            P[i] += sign * h
            s = solve_nlp(bs, problem, tire, car, optimum.nlp, parameters=P)
            distance.append(s.stopping_distance_m)
        out[name] = (distance[0] - distance[1]) / (2 * h)
    return out


def braking_sweep(points, parameter: str, *, problem=None, progress: bool = True, **options):
    """Optimal stopping distance [m] and its derivative along ``parameter`` per point.

    The points are solved in order, each warm-started from the previous
    optimum (the solver is built once), and differentiated at the optimum
    (:func:`studies.braking.braking_sensitivities`; ``options`` go there).
    """
    problem = problem or braking_problem()
    distance, derivative, initial = [], [], None
    with progress_bar(len(points), f"braking sweep of {parameter}", progress) as bar:
        for tire, car in points:
            result = braking_sensitivities(
                tire=tire,
                car=car,
                problem=problem,
                parameters=(parameter,),
                initial=initial,
                **options,
            )
            initial = result.stats["solution"]
            out = result.outputs["stopping_distance_m"]
            distance.append(out.value)
            derivative.append(out.derivatives[parameter])
            bar.update(1)
    return np.array(distance), np.array(derivative)
