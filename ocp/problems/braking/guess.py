"""Initial guesses of the braking NLP.

- ``"slip_controller"`` (default): the closed-loop simulation of the
  slip-tracking controller of :mod:`.baselines` up to its stop, resampled
  at the collocation points; tf is its stopping time.
- ``"linear"``: no simulation: constant deceleration a_ref over
  tf = 1.05 v0/a_ref, r*Omega = 0.9 v, xe = -0.95 FxM/cx, TB = -r*FxM.

The locked-wheel run is no guess: its slip (-v/vN) lies far outside the
slip bound of the main phase, and from it IPOPT ended at spurious stationary
points, e.g. with the brake released in mid-stop (measured: 4 of the 15
grid cases at the iteration limit, the other 11 from 0.5 % to 53 % above the
optimum).  Any
solution of another case is a good guess, since the NLP variables are
scaled: pass its ``result.stats["w"]`` as ``initial``.

With a rate limit the guess of the state TB is the simulated (or constant)
torque and dTB/dt its finite difference, clipped to the limit.
"""

from __future__ import annotations

import math

import numpy as np

from tmeasy_sym.errors import ParameterError

from ...core.slip import SIGMA_MAX, slip_variable
from ...core.structured import Layout
from ...core.transcription import collocation_times, mesh
from .baselines import BaselineRun, slip_controller
from .problem import BrakingProblem, check_can_stop, free_rolling_state, friction_ratio

_STATE_KEYS = ("x [m]", "v [m/s]", "r*Omega [m/s]", "xe [m]", "TB [N m]")


def _linear_run(problem: BrakingProblem, tire, car) -> BaselineRun:
    a = check_can_stop(problem, tire, car)
    FxM = tire.characteristic_at("x", car.m * car.g * math.cos(problem.alpha))[1]
    FxM *= friction_ratio(tire)  # the peak on the road
    tf = 1.05 * problem.v0 / a
    t = np.linspace(0.0, tf, 201)
    v = problem.v0 * (1 - t / tf)
    n = t.size
    outputs = {
        "x [m]": problem.v0 * (t - t**2 / (2 * tf)),
        "v [m/s]": v,
        "r*Omega [m/s]": 0.9 * v,
        "xe [m]": np.full(n, -0.95 * FxM / tire.cx),
        "TB [N m]": np.full(n, -car.r * FxM),
    }
    return BaselineRun(
        name="linear",
        stopping_distance_m=float(outputs["x [m]"][-1]),
        stopping_time_s=tf,
        t=t,
        outputs=outputs,
    )


def guess_run(problem: BrakingProblem, tire, car, kind: str) -> BaselineRun:
    """The trajectory a guess of ``kind`` is made from."""
    if kind == "slip_controller":
        return slip_controller(problem, tire=tire, car=car)
    return _linear_run(problem, tire, car)


def initial_guess(
    problem, tire, car, layout: Layout, grading: tuple[float, float], scales: dict, kind: str
) -> np.ndarray:
    """Scaled decision vector w0 (see :class:`ocp.core.structured.Layout`).

    ``scales`` holds the numeric scales of :func:`.transcription.scales`.
    """
    return guess_from_run(
        guess_run(problem, tire, car, kind), problem, tire, car, layout, grading, scales
    )


def guess_from_run(
    run: BaselineRun, problem, tire, car, layout: Layout, grading: tuple[float, float], scales
) -> np.ndarray:
    """Scaled decision vector w0 resampled from a run (a baseline, or a solution's
    trajectories on another mesh: any object with ``t``, ``outputs`` with the keys
    x, v, r*Omega, xe, TB, and ``stopping_time_s``)."""
    tf = run.stopping_time_s
    t = collocation_times(mesh(layout.nodes, grading), layout.degree) * tf
    y = {k: np.interp(t, run.t, run.outputs[k]) for k in _STATE_KEYS}
    v = np.maximum(y["v [m/s]"], 0.0)
    Omega = np.maximum(y["r*Omega [m/s]"], 0.0) / car.r
    sigma = slip_variable(v, Omega, car.r, scales["vN"], scales["hx"])
    limit = SIGMA_MAX if problem.slip_margin is None else scales["sigma"]
    sigma = np.clip(sigma, -2 * problem.v0 / scales["vN"], limit)
    rows = [
        y["x [m]"] / scales["x"],
        v / scales["v"],
        sigma / scales["sigma"],
        y["xe [m]"] / scales["xe"],
        y["TB [N m]"] / scales["TB"],
    ]
    Z = np.vstack(rows[: layout.states])
    Z[1:3, -1] = 0.0
    x0 = free_rolling_state(problem, tire, car)
    sigma0 = slip_variable(x0[1], x0[2], car.r, scales["vN"], scales["hx"])
    start = (sigma0 / scales["sigma"], x0[3] / scales["xe"])
    U = _controls(run, layout, grading, tf, scales)
    return layout.join(tf / scales["time"], start, Z, U)


def check_initial(initial, layout: Layout) -> np.ndarray:
    """``initial`` as a float vector of the layout's size with finite entries.

    Raises
    ------
    ParameterError
        If it is no 1-D sequence of numbers, has the wrong length or non-finite entries.
    """
    try:
        w = np.asarray(initial, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(
            "initial", type(initial).__name__, "must be a vector of numbers"
        ) from None
    if w.ndim != 1 or w.size != layout.size:
        raise ParameterError(
            "initial",
            f"shape {w.shape}",
            f"must be a vector of {layout.size} scaled decision variables (N = {layout.nodes},"
            f" degree {layout.degree}, {layout.states} states): result.stats['w'] of a solve"
            " with the same transcription",
        )
    bad = np.flatnonzero(~np.isfinite(w))
    if bad.size:
        raise ParameterError("initial", f"entry {bad[0]} = {w[bad[0]]}", "must be finite")
    return w


def _controls(
    run: BaselineRun, layout: Layout, grading: tuple[float, float], tf: float, scales
) -> np.ndarray:
    tau = mesh(layout.nodes, grading) * tf
    TB = np.interp(0.5 * (tau[1:] + tau[:-1]), run.t, run.outputs["TB [N m]"])
    if layout.states == 4:
        return np.clip(TB / scales["TB"], -1.0, 0.0)
    TBn = np.interp(tau, run.t, run.outputs["TB [N m]"])
    return np.clip(np.diff(TBn) / np.diff(tau) / scales["rate"], -1.0, 1.0)
