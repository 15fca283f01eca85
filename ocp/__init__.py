"""Optimal control with the TMeasy tire: a generic core, its checks, a driver, and problems.

The layers
----------
- :mod:`ocp.core`: describe any optimal control problem
  (:class:`OptimalControlProblem` from :class:`State`, :class:`Control`,
  :class:`Constraint`, :class:`EndTime`, :class:`Cost`, the stand-still
  :class:`SlipVariable` on each wheel; the model a CasADi Function of tmeasy_sym
  made ``(x, u, p) -> xdot``, or a DAE, by :func:`model_function`), transcribe it (Radau
  IIA with per-interval time copies, :class:`Transcription`) and solve it
  with IPOPT (:class:`CoreSolver`, :func:`solve_ocp`).  Scales, bounds, start and
  end values and the end time may follow the parameters (:mod:`ocp.core.quantity`),
  so one built solver serves a sweep.  It also holds what the
  problems with their own NLP share (the mesh and Radau interval, their
  layout and options, the tire's peak at a load, the two-track vehicle's
  scaled model: :mod:`ocp.core.two_track`).  It imports no problem.
- :mod:`ocp.verify`: :func:`ocp.verify.replay`, the IDAS replay of a solution's
  controls through the model and the multiple-shooting defects.
- :mod:`ocp.drive`: :func:`ocp.drive.drive`, one driver for any core problem: starts,
  mesh refinement, never worse than the problem's baselines, a wall-time
  budget, the list of attempts.  The search underneath takes hooks
  (:class:`ocp.drive.StartSearch`, :func:`ocp.drive.try_starts`,
  :func:`ocp.drive.search_meshes`), so a problem that solves its own NLP runs
  on it too: the braking problems below and the lane change do.
- :mod:`ocp.problems`: the problems, one folder each:
  :mod:`ocp.problems.launch` (the standing start, ``tmeasy launch``), built
  on the three layers only; :mod:`ocp.problems.braking` (the quarter car's
  minimum-distance stop, ``tmeasy braking``) and
  :mod:`ocp.problems.two_track_braking` (the two-track vehicle's stop,
  ``tmeasy braking --vehicle two-track``), whose searches run on
  :mod:`ocp.drive.search`; :mod:`ocp.problems.lane_change` (the ISO 3888-2
  double lane change, ``tmeasy lane-change``), whose search does too.  No problem imports another:
  ``tmeasy braking --vehicle two-track`` finds the two-track stop's command
  line through an entry point (the group ``tmeasy.braking_vehicles``).  A lap-time problem (the
  two-track vehicle along a track, time as the cost) would be
  ``ocp/problems/lap/``.
- :mod:`ocp.control`: closed-loop braking on an unknown road (``tmeasy
  abs``), a real-time NMPC (one Gauss-Newton step per sample as generated C)
  with an online friction estimate, against an IDAS plant; its short fixed
  horizon is built with CasADi directly rather than on the core's free-end-time
  Radau transcription (why: :mod:`ocp.control.formulation`).

The core's names are exported here (``from ocp import OptimalControlProblem``);
the replay and the driver are imported from their packages
(``from ocp.verify import replay``, ``from ocp.drive import drive``: the
name ``ocp.drive`` is the package).

The braking problems (not yet on the core's transcription)
----------------------------------------------------------
Minimum-distance braking to stand-still: entry point
:func:`ocp.problems.braking.robust.solve_braking`, exported here with the
problem data :class:`~ocp.problems.braking.problem.BrakingProblem`, the
options :class:`~ocp.core.options.TranscriptionOptions` and
:class:`~ocp.core.options.SolverOptions`, the built NLP
:class:`~ocp.problems.braking.solve.BrakingSolver` and its results
(:class:`~ocp.problems.braking.result.BrakingResult`, with the NLP solution
and its multipliers :class:`~ocp.problems.braking.result.NlpSolution`, which
the post-optimal sensitivities of :mod:`studies.braking` use).  Both braking
problems are problem folders, and their searches over starts and meshes run
on :mod:`ocp.drive.search`, but they still build and solve their own
structured Radau NLP (:mod:`ocp.problems.braking.transcription`,
:mod:`ocp.problems.two_track_braking.nlp` and the lane change's, on the
core's :func:`ocp.core.transcription.radau_interval`) rather than
the core's :class:`Transcription` and :class:`CoreSolver`: moving them onto
the core is open.  One piece of the braking NLP the core has too: scales that
follow the parameters (the braking's follow the start speed and the stopping
time; a core problem's may: :mod:`ocp.core.quantity`).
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
from .core.options import SolverOptions, TranscriptionOptions
from .problems.braking.problem import BrakingProblem
from .problems.braking.result import BrakingResult, NlpSolution
from .problems.braking.robust import solve_braking
from .problems.braking.solve import BrakingSolver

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
