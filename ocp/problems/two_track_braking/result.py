"""The two-track stop's result, and its distances measured one way for the NLP and ABS.

Distances (docs/ocp.md, two-track section): ``stopping_distance_m`` and
``abs_distance_m`` are both the distance along the lane's centre line from
the brake onset to the stop (X on the straight, R times the arc angle about
the curve's centre; :func:`.nlp.along`, the NLP's objective);
``path_length_m`` and ``abs_path_length_m`` are both the length of the
path of the centre of gravity (the speed sqrt(vx^2 + vy^2) integrated).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from .nlp import along
from .problem import VehicleBrakingProblem

#: Keys of :meth:`VehicleBrakingResult.summary` (the JSON of ``tmeasy braking --vehicle``).
SUMMARY_KEYS = (
    "success", "status", "message", "stopping_distance_m", "path_length_m",
    "stopping_time_s", "lower_bound_m", "abs_distance_m", "abs_path_length_m",
    "max_lateral_offset_m", "iterations", "solve_time_s", "nodes", "start",
    "replay_distance_m", "replay_relative_error", "replay_max_lateral_offset_m",
    "replay_defect", "attempts", "time_budget_s", "best_so_far",
)  # fmt: skip


@dataclass(frozen=True, slots=True, kw_only=True)
class VehicleBrakingResult:
    """An optimal stop of the two-track vehicle (lengths [m], times [s]).

    ``stopping_distance_m`` and ``abs_distance_m`` are distances along the
    lane's centre line, ``path_length_m`` and ``abs_path_length_m`` path
    lengths (module docstring).  ``replay_*`` are the open-loop IDAS replay's
    figures (:mod:`.replay`; nan where not replayed),
    ``mesh_check`` says how the mesh was checked (:meth:`summary`'s
    ``"mesh"``).  ``outputs`` maps names with units to arrays on ``t`` (the
    start and the collocation points); ``mesh`` holds the mesh points [s];
    ``start`` names the guess of the kept answer; ``attempts`` lists every
    start solved (start, nodes, status, iterations, ``time_s``), and
    ``iterations`` and ``solve_time_s`` are their sums.  ``time_budget_s`` is
    the search's wall-time budget (None: none), ``best_so_far`` True where the
    budget ran out and the answer is the best adequate one found by then
    (status "Time_Budget"; :func:`.solve.solve_vehicle_braking`).
    """

    success: bool
    status: str
    message: str
    stopping_distance_m: float
    stopping_time_s: float
    lower_bound_m: float
    abs_distance_m: float | None
    max_lateral_offset_m: float
    iterations: int
    solve_time_s: float
    nodes: int
    start: str | None
    t: np.ndarray = field(repr=False)
    outputs: dict[str, np.ndarray] = field(repr=False)
    mesh: np.ndarray = field(repr=False)
    problem: VehicleBrakingProblem | None = field(default=None, repr=False)
    path_length_m: float = math.nan
    abs_path_length_m: float | None = None
    replay_distance_m: float = math.nan
    replay_relative_error: float = math.nan
    replay_max_lateral_offset_m: float = math.nan
    replay_defect: float = math.nan
    mesh_check: dict[str, Any] = field(default_factory=dict, repr=False)
    attempts: tuple[dict[str, Any], ...] = ()
    time_budget_s: float | None = None
    best_so_far: bool = False

    def summary(self) -> dict[str, Any]:
        """The JSON keys of ``tmeasy braking --vehicle two-track``, and ``"mesh"``."""
        return {**{k: getattr(self, k) for k in SUMMARY_KEYS}, "mesh": dict(self.mesh_check)}


def path_length(t: np.ndarray, outputs: dict, nodes: int, degree: int) -> float:
    """Length [m] of a collocated path: Radau quadrature of the speed on each interval.

    ``t`` is the start and the d collocation points of each of the N intervals
    (the last one the interval's end), as in :attr:`VehicleBrakingResult.t`.
    """
    c = ca.collocation_points(degree, "radau")
    weights = np.array(ca.collocation_coeff(c)[2]).ravel()
    speed = np.hypot(outputs["vx [m/s]"], outputs["vy [m/s]"])[1:].reshape(nodes, degree)
    ends = t[degree::degree]
    widths = np.diff(np.concatenate([[t[0]], ends]))
    return float(np.sum(widths * (speed @ weights)))


def abs_distances(run, t0: float, summary: dict, problem) -> tuple[float | None, float | None]:
    """(distance along the centre line, path length) [m] of the ABS run from t0 to its stop."""
    if not summary.get("stopped"):
        return None, None
    ts = t0 + summary["stopping_time_s"]
    X, Y = (np.interp([t0, ts], run.t, run.outputs[n]) for n in ("X [m]", "Y [m]"))
    radius = problem.curve_radius or 0.0
    s = np.ravel(np.array(along(X, Y, radius, problem.path), dtype=float))
    return float(s[1] - s[0]), summary["stopping_distance_m"]
