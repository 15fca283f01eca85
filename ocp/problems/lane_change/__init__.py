"""The ISO 3888-2 double lane change of the two-track vehicle as an optimal control problem.

The course and the body's outline (:mod:`.course`), the NLP (:mod:`.nlp`),
the solve (:mod:`.solve`), the result (:mod:`.result`), the IDAS replay
(:mod:`.replay`), the plot (:mod:`.plotting`) and the command ``tmeasy
lane-change`` (:mod:`.cli`).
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
