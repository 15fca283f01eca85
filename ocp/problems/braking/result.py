"""The result of a braking OCP solve: frozen, with units in the output names."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tmeasy_sym.sim.results import ResultMixin

#: (trajectory, axis label) of the four panels of a braking result's figure
#: (:meth:`BrakingResult.plot`, :func:`.plotting.plot_braking`).
PANELS = (
    ("v [m/s]", "v, r*Omega [m/s]"),
    ("sxN [-]", "slip sxN [-]"),
    ("Fx [N]", "Fx [N]"),
    ("TB [N m]", "TB [N m]"),
)


@dataclass(frozen=True, slots=True, kw_only=True)
class NlpSolution:
    """The braking NLP as IPOPT left it: solution, multipliers, bounds, parameters.

    All in the NLP's scaled units (:mod:`.scaling`); the layout of ``x``
    is :class:`ocp.core.structured.Layout`.

    Attributes
    ----------
    x : ndarray
        Primal solution w*.
    f : float
        Objective f(w*) [-] (distance / point-mass distance + control penalty).
    g : ndarray
        Constraints g(w*).
    lam_x, lam_g : ndarray
        Multipliers of the bounds on x and of g (CasADi's sign convention:
        negative at an active lower bound, positive at an active upper bound).
    lam_p : ndarray
        Multipliers of the parameters P: df*/dP = -lam_p when the bounds do
        not move with P (otherwise add -lam . d(bound)/dP of the active ones).
    lbx, ubx, lbg, ubg : ndarray
        The bounds the solve used.
    p : ndarray
        The parameter vector P (:func:`.problem.parameter_vector`).
    slip_free : ndarray of bool
        Collocation points where the slip bound was lifted
        (:meth:`.solve.BrakingSolver.slip_free`); re-solves keep it so
        that the NLP stays the same.
    """

    x: np.ndarray
    f: float
    g: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    lam_p: np.ndarray
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    p: np.ndarray
    slip_free: np.ndarray


#: Trajectory names of :class:`BrakingResult`, with units.
TRAJECTORIES = ("x [m]", "v [m/s]", "r*Omega [m/s]", "xe [m]", "sxN [-]", "Fx [N]", "TB [N m]")


@dataclass(frozen=True, slots=True, kw_only=True)
class BrakingResult(ResultMixin):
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
    outputs : dict
        ``"x [m]"``, ``"v [m/s]"``, ``"r*Omega [m/s]"``, ``"xe [m]"``,
        ``"sxN [-]"``, ``"Fx [N]"`` and ``"TB [N m]"`` along ``t`` (TB at a
        collocation point is the torque of its interval; at t = 0 the first
        interval's).  (Named ``trajectories`` before; that name is a
        deprecated read-only alias.)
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
        The :class:`~.problem.BrakingProblem` solved.
    lower_bound_m : float
        Point-mass bound of the binding limit [m] (:func:`.problem.stop_bound`).
    limit : str
        The limit that binds in the bound: "grip" or "brake" ("" if not computed).
    baselines : dict
        Stopping distance [m] of each baseline by name, None where it did not stop.
    replay_distance_m : float
        Distance [m] of the optimum's control re-simulated with IDAS
        (:mod:`.replay`; nan if not replayed).
    replay_error : float
        |replay_distance_m - stopping_distance_m| / stopping_distance_m [-].
    replay_defect : float
        Largest multiple-shooting defect of the replay, in units of the state
        scales [-] (:func:`.replay.defects`; its state and time are
        ``stats["defect_state"]`` and ``stats["defect_time_s"]``).
    nlp : NlpSolution or None
        The NLP's solution with its multipliers (None for results that do
        not come from the NLP).
    scales : dict
        The numeric scales of the solve (:func:`.scaling.scales`), e.g.
        ``scales["x"]`` the point-mass distance [m] the objective is
        measured in.
    """

    status: str
    success: bool
    message: str
    stopping_distance_m: float
    stopping_time_s: float
    t: np.ndarray
    outputs: dict[str, np.ndarray]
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
    replay_defect: float = math.nan

    @property
    def trajectories(self) -> dict[str, np.ndarray]:
        """Deprecated alias of :attr:`outputs` (kept for one release)."""
        warnings.warn(
            "BrakingResult.trajectories is deprecated: use BrakingResult.outputs",
            DeprecationWarning,
            stacklevel=2,
        )
        return self.outputs

    def _extra_dict(self) -> dict[str, Any]:
        extra = {k: v for k, v in self.summary().items() if k not in ("success", "status")}
        return {**extra, "objective": self.objective, "mesh": self.mesh, "stats": self.stats}

    def plot(self, names=None, *, title: str | None = None):
        """A Figure of the optimal trajectories: the panels of :mod:`.plotting` by default.

        Parameters and return as :meth:`tmeasy_sym.sim.results.ResultMixin.plot`;
        pyplot and the global backend are not touched.
        """
        if names is not None:
            return ResultMixin.plot(self, names, title=title)
        from tmeasy_sym.sim.results import line_figure

        panels = [(key, "r*Omega [m/s]") if key == "v [m/s]" else (key,) for key, _ in PANELS]
        text = title or f"Minimum-distance braking: {self.stopping_distance_m:.3f} m"
        return line_figure(self._index(), self.outputs, panels, text)

    nlp: NlpSolution | None = field(default=None, repr=False)
    scales: dict[str, float] = field(default_factory=dict, repr=False)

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
