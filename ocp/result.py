"""The result of a braking OCP solve: frozen, with units in the output names."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: Trajectory names of :class:`BrakingResult`, with units.
TRAJECTORIES = ("x [m]", "v [m/s]", "r*Omega [m/s]", "xe [m]", "sxN [-]", "Fx [N]", "TB [N m]")


@dataclass(frozen=True, slots=True, kw_only=True)
class BrakingResult:
    """Minimum-distance braking to stand-still, as IPOPT solved it.

    Attributes
    ----------
    status : str
        IPOPT's return status, e.g. ``"Solve_Succeeded"``.
    success : bool
        True if IPOPT converged (``Solve_Succeeded`` or
        ``Solved_To_Acceptable_Level``).
    message : str
        A sentence on the outcome.
    stopping_distance_m : float
        x(tf) - x(0) [m].
    stopping_time_s : float
        tf [s].
    t : ndarray
        Time [s] of the start and of every collocation point.
    trajectories : dict
        ``"x [m]"``, ``"v [m/s]"``, ``"r*Omega [m/s]"``, ``"xe [m]"``,
        ``"sxN [-]"``, ``"Fx [N]"`` and ``"TB [N m]"`` along ``t`` (TB at a
        collocation point is the torque of its interval; at t = 0 the first
        interval's).
    iterations : int
        IPOPT iterations.
    solve_time_s : float
        Wall time of IPOPT [s] (the solver is built beforehand, once).
    nodes : int
        Mesh intervals N.
    mesh : ndarray
        Mesh points [s] (N + 1).
    objective : float
        Scaled objective (distance / point-mass distance + control penalty).
    stats : dict
        More solver statistics (build time, guess, IPOPT counters).
    problem : object
        The :class:`~ocp.problem.BrakingProblem` solved.
    lower_bound_m : float
        Point-mass bound of the binding limit [m] (:func:`ocp.problem.stop_bound`).
    limit : str
        The limit that binds in the bound: "grip" or "brake" ("" if not computed).
    baselines : dict
        Stopping distance [m] of each baseline by name, None where it did not stop.
    replay_distance_m : float
        Distance [m] of the optimum's control re-simulated with IDAS
        (:mod:`ocp.replay`; nan if not replayed).
    replay_error : float
        |replay_distance_m - stopping_distance_m| / stopping_distance_m [-].
    """

    status: str
    success: bool
    message: str
    stopping_distance_m: float
    stopping_time_s: float
    t: np.ndarray
    trajectories: dict[str, np.ndarray]
    iterations: int
    solve_time_s: float
    nodes: int
    mesh: np.ndarray
    objective: float
    stats: dict[str, Any] = field(default_factory=dict)
    problem: Any = field(default=None, repr=False)
    lower_bound_m: float = math.nan
    limit: str = ""
    baselines: dict[str, float | None] = field(default_factory=dict)
    replay_distance_m: float = math.nan
    replay_error: float = math.nan

    def summary(self) -> dict[str, Any]:
        """The scalar figures as a JSON-able dict."""
        return {
            "success": self.success,
            "status": self.status,
            "stopping_distance_m": self.stopping_distance_m,
            "stopping_time_s": self.stopping_time_s,
            "iterations": self.iterations,
            "solve_time_s": self.solve_time_s,
            "nodes": self.nodes,
        }
