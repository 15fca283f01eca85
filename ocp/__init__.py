"""Minimum-distance braking to stand-still as an optimal control problem (IPOPT).

Entry point :func:`ocp.robust.solve_braking` (the low-level solve of one
mesh from one start is :func:`ocp.solve.solve_mesh`); problem data
:class:`ocp.problem.BrakingProblem`; options
:class:`ocp.options.TranscriptionOptions` and :class:`ocp.options.SolverOptions`;
baselines in :mod:`ocp.baselines`; the search's time budget and each
solve's limits in :mod:`ocp.limits`; the ``tmeasy braking`` command in
:mod:`ocp.cli`.  :class:`ocp.solve.BrakingSolver` is the built NLP of one
tire structure; its results carry the NLP solution with its multipliers
(:class:`ocp.result.NlpSolution`), which the post-optimal sensitivities of
:mod:`studies.braking` use.

The two-track vehicle's stop (``tmeasy braking --vehicle two-track``):
:func:`ocp.two_track_solve.solve_vehicle_braking` with
:class:`ocp.two_track.VehicleBrakingProblem`, on the same transcription
(:mod:`ocp.two_track_nlp`).
"""

from .options import SolverOptions, TranscriptionOptions
from .problem import BrakingProblem
from .result import BrakingResult, NlpSolution
from .robust import solve_braking
from .solve import BrakingSolver

__all__ = [
    "BrakingProblem",
    "BrakingResult",
    "BrakingSolver",
    "NlpSolution",
    "SolverOptions",
    "TranscriptionOptions",
    "solve_braking",
]
