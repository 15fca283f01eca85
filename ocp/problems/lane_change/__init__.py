"""The ISO 3888-2 double lane change of the two-track vehicle as an optimal control problem.

The course and the body's outline (:mod:`.course`), the NLP (:mod:`.nlp`),
the solve (:mod:`.solve`), the result (:mod:`.result`), the IDAS replay
(:mod:`.replay`), the plot (:mod:`.plotting`) and the command ``tmeasy
lane-change`` (:mod:`.cli`).  The same lane change written as a core
problem on a mesh placed in X, a step of its move onto the core:
:mod:`.on_core` (the search stays on :mod:`.nlp`; its docstring says
why).

What it takes from other packages
---------------------------------
No other problem.

- :mod:`ocp.core`: the problem description, the placed mesh and the solver
  (:mod:`.on_core`); the two-track vehicle's scaled model, parameter vector,
  start, row layout and solver settings (:mod:`ocp.core.two_track`, the
  two-track stop's too), the Radau collocation of one interval
  (:mod:`ocp.core.transcription`), the NLP's layout and the structured
  derivatives (:mod:`ocp.core.structured`), the slip bound
  (:data:`~ocp.core.slip.SIGMA_MAX`), the speed range, the budget, its check and the
  per-solve stop rule (:mod:`ocp.core.limits`), :data:`~ocp.core.options.MAX_NODES` and the
  solver's options (:mod:`ocp.core.options`), the IPOPT settings and
  statuses (:mod:`ocp.core.solve`) and the BLAS threads;
- :mod:`ocp.verify`: the vehicle's IDAS interval (:mod:`ocp.verify.two_track`);
- :mod:`ocp.drive`: the search over meshes with its wall-time budget and its
  attempts (:mod:`ocp.drive.search`: :func:`~ocp.drive.search.search_meshes`,
  :func:`~ocp.drive.search.try_starts`, :class:`~ocp.drive.search.StartSearch`).
"""

from .course import Course, Lane, VehicleBody, body_of, gate_violation, iso3888_2
from .result import LaneChangeResult
from .solve import LaneChangeProblem, solve_lane_change

__all__ = [
    "Course",
    "Lane",
    "LaneChangeProblem",
    "LaneChangeResult",
    "VehicleBody",
    "body_of",
    "gate_violation",
    "iso3888_2",
    "solve_lane_change",
]
