"""Starts of the two-track NLP: the ABS run, the linear guess, the mirror image, a coarser answer.

:func:`default_starts` gives the order in which :func:`.solve.solve_vehicle_braking`
tries them; each maker returns the scaled decision vector of the NLP's layout.
"""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace
from typing import TYPE_CHECKING

import numpy as np

from tmeasy_sym.model.vehicle import STATES
from tmeasy_sym.model.vehicle_loads import WHEELS

from ...core.transcription import mesh
from ...core.two_track import scaled_columns
from .problem import VehicleBrakingProblem

if TYPE_CHECKING:
    from .solve import VehicleBrakingSolver


def run_guess(bs: VehicleBrakingSolver, run, t0: float, ts: float, sc: dict, vp) -> np.ndarray:
    """The scaled decision vector of a simulated stop from t0 lasting ts [s]."""
    tc = t0 + bs.tau() * ts
    out = run.outputs
    states = {n: np.interp(tc, run.t, out[f"{n} [{_unit(n)}]"]) for n in STATES}
    acc = [np.interp(tc, run.t, out[f"{n} [m/s^2]"]) for n in ("ax", "ay")]
    Z = scaled_columns(states, acc, sc, vp)
    tau = mesh(bs.layout.nodes, bs.grading)
    tm = t0 + 0.5 * (tau[1:] + tau[:-1]) * ts
    U = [np.interp(tm, run.t, out["delta [rad]"]) / sc["delta"]]
    U += [np.clip(np.interp(tm, run.t, out[f"TB_{w} [N m]"]) / sc["TB"], -1, 0) for w in WHEELS]
    return bs.layout.join(ts / sc["time"], [], Z, np.array(U))


def linear_guess(bs: VehicleBrakingSolver, x0: np.ndarray, sc: dict, vp) -> np.ndarray:
    """A linear guess: the speed falls linearly over 1.1 point-mass stop times, wheels rolling.

    The brake torques are those that give the point-mass deceleration
    (a_ref*m*rS/4 on each wheel), the steering angle and slips are zero.
    """
    ts = 1.1 * sc["time"]
    tc = bs.tau() * ts
    v0 = x0[3]
    v = v0 * (1 - tc / ts)
    states = {n: np.full(tc.size, x0[i]) for i, n in enumerate(STATES)}
    states.update({"X": x0[0] + v0 * (tc - 0.5 * tc**2 / ts), "vx": v})
    for i, w in enumerate(WHEELS):
        states[f"Omega_{w}"] = v / vp["rD"] * (x0[6 + i] * vp["rD"] / max(v0, 1e-9))
    Z = scaled_columns(states, [np.full(tc.size, -v0 / ts), np.zeros(tc.size)], sc, vp)
    torque = min(1.0, sc["a"] * vp["m"] * vp["rS"] / 4.0 / sc["TB"])
    U = np.zeros((5, bs.layout.nodes))
    U[1:] = -torque
    return bs.layout.join(ts / sc["time"], [], Z, U)


def _unit(name: str) -> str:
    from tmeasy_sym.model.vehicle import STATE_UNITS

    return STATE_UNITS[STATES.index(name)]


def mirrored(t: np.ndarray, traj: dict) -> SimpleNamespace:
    """The mirror image (y -> -y) of a stop's trajectories, as a run to start from.

    Y, the yaw angle, vy, the yaw rate, the lateral deflections ye, ay, the
    lane offset and the steering angle change sign; the left and right wheels
    trade places (fl <-> fr, rl <-> rr).
    """
    swap = {"fl": "fr", "fr": "fl", "rl": "rr", "rr": "rl"}
    odd = {"Y", "psi", "vy", "r", "ay", "e", "delta", "ye"}
    out = {}
    for name, values in traj.items():
        base, _, unit = name.partition(" ")
        stem, _, wheel = base.rpartition("_")
        if wheel in swap:
            base = f"{stem}_{swap[wheel]}"
        else:
            stem = base
        out[f"{base} {unit}"] = -np.asarray(values) if stem in odd else np.asarray(values)
    return SimpleNamespace(t=np.asarray(t), outputs=out)


def mirror_guess(
    bs, problem, tire, vehicle, transcription, solver, sc, vp, nested, solve
) -> np.ndarray:
    """Start from the mirror image of the side-swapped problem's optimum.

    ``solve`` is the stop's own solve (:func:`.solve.solve_vehicle_braking`,
    passed in so that this module does not import the one that imports it).

    On mu-split the NLP has several local optima, and which one IPOPT
    reaches depends on the side: the problem is symmetric, IPOPT's path is
    not (measured at N = 30, HMMWV, 20 m/s, from the linear guess: 50.174 m
    for 0.8/0.2 in 61 iterations, 50.250 m for 0.2/0.8 in 199).  The side
    with the higher friction on the left is solved from its default starts,
    the other side from the mirror image of that answer
    (:func:`default_starts`), solved with the options of
    :func:`~ocp.core.two_track.polish` so that IPOPT stays at that optimum:
    both sides reach mirrored answers.
    """
    swapped = replace(problem, mu_left=problem.mu_right, mu_right=problem.mu_left)
    other = solve(
        swapped, tire=tire, vehicle=vehicle, transcription=transcription, solver=solver,
        starts=default_starts(swapped), check_mesh=False,
    )  # fmt: skip
    nested.append(other)
    run = mirrored(other.t, other.outputs)
    return run_guess(bs, run, 0.0, other.stopping_time_s, sc, vp)


def default_starts(problem: VehicleBrakingProblem) -> tuple[str, ...]:
    """The starts to try in turn, by road (the first that converges no worse than ABS wins).

    - Every road: the slip controller's run (ABS), then the linear guess.
      The ABS run is a simulation of the same model, so its states, slips
      and deflections agree with its torques, where the linear guess (wheels
      rolling under the braking torques, no tire force) starts IPOPT with an
      infeasibility of 1e4 and into its restoration phase.  Measured (HMMWV,
      20 m/s, mu-split 0.8/0.2; iterations, distance): from ABS 38 at N = 30
      (50.1828 m), 42 at N = 60 (50.1507 m), 53 at N = 100 (50.1450 m); from
      the linear guess 335 (50.8617 m, a worse local optimum), 373 (50.1811 m)
      and 72 (50.1450 m).  (Before the linear algebra of
      :class:`~ocp.core.options.SolverOptions` and the structured derivatives,
      IPOPT came near the optimum from the ABS run in 40 iterations on
      mu-split and then wandered to the iteration limit; no longer.)  On the
      uniform 0.8 road the linear guess ends in a worse local optimum
      (28.71 m against 28.50 m).
    - Straight mu-split with the higher friction on the right: first the
      mirror image of the side-swapped problem's answer (:func:`mirror_guess`),
      so that both sides give mirrored answers: IPOPT's path is not symmetric,
      although the problem is.
    """
    first = ("slip controller", "linear")
    if problem.path == "straight" and problem.mu_left < problem.mu_right:
        return ("mirror", *first)
    return first
