"""Optimal control with the TMeasy tire: a generic core, its checks, a driver, and problems.

The layers
----------
- :mod:`ocp.core`: describe any optimal control problem
  (:class:`OptimalControlProblem` from :class:`State`, :class:`Control`,
  :class:`Constraint`, :class:`EndTime`, :class:`Cost`, the stand-still
  :class:`SlipVariable`; the model a CasADi Function of tmeasy_sym made
  ``(x, u, p) -> xdot`` by :func:`model_function`), transcribe it (Radau
  IIA with per-interval time copies, :class:`Transcription`) and solve it
  with IPOPT (:class:`CoreSolver`, :func:`solve_ocp`).  It imports no problem.
- :mod:`ocp.verify`: :func:`ocp.verify.replay`, the IDAS replay of a solution's
  controls through the model and the multiple-shooting defects.
- :mod:`ocp.drive`: :func:`ocp.drive.drive`, one driver for any core problem: starts,
  mesh refinement, never worse than the problem's baselines, a wall-time
  budget, the list of attempts.  The search underneath takes hooks
  (:class:`ocp.drive.StartSearch`, :func:`ocp.drive.try_starts`,
  :func:`ocp.drive.search_meshes`), so a problem that solves its own NLP runs
  on it too: the braking problems below do.
- :mod:`ocp.problems`: problems built on these three only, e.g.
  :mod:`ocp.problems.launch` (the standing start, ``tmeasy launch``).  A
  lap-time problem (the two-track vehicle along a track, time as the cost)
  would be ``ocp/problems/lap/``.
- :mod:`ocp.control`: closed-loop braking on an unknown road (``tmeasy
  abs``), a real-time NMPC (one Gauss-Newton step per sample as generated C)
  with an online friction estimate, against an IDAS plant; its short fixed
  horizon is built with CasADi directly rather than on the core's free-end-time
  Radau transcription (why: :mod:`ocp.control.formulation`).

The core's names are exported here (``from ocp import OptimalControlProblem``);
the replay and the driver are imported from their packages
(``from ocp.verify import replay``, ``from ocp.drive import drive``: the
names ``ocp.replay`` and ``ocp.drive`` are modules).

The braking problems (to move onto the core later)
--------------------------------------------------
Minimum-distance braking to stand-still: entry point
:func:`ocp.robust.solve_braking` (its search is :mod:`ocp.drive.search`'s;
the low-level solve of one mesh from one start is :func:`ocp.solve.solve_mesh`); problem data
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
(:mod:`ocp.two_track_nlp`); its starts and refinement run on
:mod:`ocp.drive.search` too.
"""

from .core import (
    Constraint,
    Control,
    CoreSolver,
    Cost,
    EndTime,
    Guess,
    OcpSolution,
    OptimalControlProblem,
    SlipVariable,
    State,
    Transcription,
    model_function,
    solve_ocp,
)
from .options import SolverOptions, TranscriptionOptions
from .problem import BrakingProblem
from .result import BrakingResult, NlpSolution
from .robust import solve_braking
from .solve import BrakingSolver

__all__ = [
    "BrakingProblem",
    "BrakingResult",
    "BrakingSolver",
    "Constraint",
    "Control",
    "CoreSolver",
    "Cost",
    "EndTime",
    "Guess",
    "NlpSolution",
    "OcpSolution",
    "OptimalControlProblem",
    "SlipVariable",
    "SolverOptions",
    "State",
    "Transcription",
    "TranscriptionOptions",
    "model_function",
    "solve_braking",
    "solve_ocp",
]
