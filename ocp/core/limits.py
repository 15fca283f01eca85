"""Per-solve limits of IPOPT: a wall-time limit and an iteration cap, set at each solve.

Why not IPOPT's own options
---------------------------
IPOPT's ``max_wall_time`` and ``max_iter`` are fixed when CasADi builds the
``nlpsol`` Function (``Function.change_option`` refuses the ``ipopt``
options), and :func:`ocp.problems.braking.solve.braking_solver` caches one solver per option
set.  A limit that changes at every solve (the time left of a budget, an
iteration cap from the starts before) would build a new solver each time
(0.06 to 0.3 s at N = 40 to 640, measured) and push the solvers of other
meshes out of the bounded cache.  So every :class:`ocp.problems.braking.solve.BrakingSolver`
carries one :class:`StopRule` as ``nlpsol``'s ``iteration_callback``: IPOPT
calls it once per iteration (the restoration phase's too), where it checks
its own ``max_wall_time``, and a nonzero return stops IPOPT
(``User_Requested_Stop``), which :meth:`ocp.problems.braking.solve.BrakingSolver.solve`
reports as :data:`TIME_BUDGET` or ``Maximum_Iterations_Exceeded``.  Without
limits the rule only counts: the iterates, and so every answer, are IPOPT's
own.
"""

from __future__ import annotations

import math
import time

import casadi as ca

#: Speed range [m/s] of a maneuver the OCPs pose (a stop's brake onset, a lane change's entry).
V0_MIN, V0_MAX = 0.1, 100.0
#: Status of a solve (and of a search) stopped by its wall-time limit.
TIME_BUDGET = "Time_Budget"
#: Status of a solve stopped by its iteration cap (IPOPT's name for its own limit).
ITERATION_CAP = "Maximum_Iterations_Exceeded"


class StopRule(ca.Callback):
    """IPOPT's intermediate callback: stops a solve past a deadline or an iteration cap.

    Its inputs are ``nlpsol``'s outputs (x, f, g, lam_x, lam_g, lam_p), each
    declared empty: the rule reads none of them, so no vector is copied to
    Python at an iteration.  Its cost is within the noise: CPU time per
    iteration at 5 m/s on -20 deg (paper tire), solvers with and without it
    alternating in one process, best of 5: 5.24 against 5.21 ms at N = 80,
    15.9 against 15.3 ms at N = 320, the same iterations.

    Parameters
    ----------
    name : str

    Attributes
    ----------
    reason : str
        Why the last solve was stopped: :data:`TIME_BUDGET`,
        :data:`ITERATION_CAP` or "" (not by this rule).
    """

    def __init__(self, name: str) -> None:
        ca.Callback.__init__(self)
        self.deadline, self.max_iter = math.inf, None
        self.calls, self.reason = 0, ""
        self.construct(name, {})

    def arm(self, max_wall_time: float | None = None, max_iter: int | None = None) -> None:
        """Limits of the next solve: ``max_wall_time`` [s] from now, ``max_iter`` iterations."""
        now = time.perf_counter()
        self.deadline = math.inf if max_wall_time is None else now + max_wall_time
        self.max_iter, self.calls, self.reason = max_iter, 0, ""

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "ret"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity(0, 0)

    def eval(self, arg):
        # the first call is IPOPT's iteration 0 (the start), before any step
        iterations, self.calls = self.calls, self.calls + 1
        if time.perf_counter() >= self.deadline:
            self.reason = TIME_BUDGET
            return [1]
        if self.max_iter is not None and iterations >= self.max_iter:
            self.reason = ITERATION_CAP
            return [1]
        return [0]


class Budget:
    """The wall time of a search: a deadline, and what is left of it.

    Parameters
    ----------
    seconds : float or None
        The budget [s], > 0 and finite; None is no budget.
    """

    def __init__(self, seconds: float | None) -> None:
        self.seconds = seconds
        self.started = time.perf_counter()

    def left(self) -> float | None:
        """Seconds left (<= 0 when spent), None without a budget."""
        if self.seconds is None:
            return None
        return self.seconds - (time.perf_counter() - self.started)

    def spent(self) -> bool:
        left = self.left()
        return left is not None and left <= 0


def check_time_budget(value: object, name: str = "time_budget") -> float | None:
    """``value`` as a budget [s]: None, or a number > 0 and finite.

    Raises
    ------
    ParameterError
        Naming ``name``, the value and the rule.
    """
    from tmeasy_sym.errors import ParameterError

    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(name, value, "must be a number of seconds > 0 and finite")
    if not (math.isfinite(value) and value > 0):
        raise ParameterError(name, value, "must be a number of seconds > 0 and finite")
    return float(value)
