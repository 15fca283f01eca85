"""The ISO 3888-2 double lane change of the two-track vehicle as an optimal control problem.

The course and the body's outline (:mod:`.course`), the NLP (:mod:`.nlp`),
the solve (:mod:`.solve`), the result (:mod:`.result`), the IDAS replay
(:mod:`.replay`), the plot (:mod:`.plotting`) and the command ``tmeasy
lane-change`` (:mod:`.cli`).

What it takes from other packages
---------------------------------
- :mod:`ocp.problems.two_track_braking`, the two-track stop: its scaled
  model, layout, start and scales (:mod:`ocp.problems.two_track_braking.problem`),
  its numeric vehicle and row layout (:mod:`ocp.problems.two_track_braking.nlp`),
  its replay's integrator (:mod:`ocp.problems.two_track_braking.replay`) and
  its IPOPT settings (:mod:`ocp.problems.two_track_braking.solve`);
- :mod:`ocp.problems.braking`, the quarter car's stop: the Radau collocation
  of one interval and its layout (:mod:`ocp.problems.braking.transcription`),
  the slip variable's bound (:mod:`ocp.problems.braking.states`), the speed
  range (:mod:`ocp.problems.braking.problem`), the IPOPT settings and status
  (:mod:`ocp.problems.braking.solve`) and
  :data:`~ocp.core.options.MAX_NODES`;
- :mod:`ocp.core`: the solver's options, the budget check, the structured
  derivatives and the BLAS threads.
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
