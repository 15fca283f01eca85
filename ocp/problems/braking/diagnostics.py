"""IPOPT's derivative checker on the braking NLP, with its log parsed.

IPOPT compares the NLP's derivatives with forward differences and flags an
entry whose relative error exceeds ``derivative_test_tol``.  The check runs
at the initial guess, moved off the stand-still point: there the terminal
states are fixed at v = sigma = 0, where the smoothed |r*Omega| is even in v
and forward differences see its curvature ~1/eps_v rather than the (zero)
slope; the terminal bounds are opened for the check.  Forward differences at
h = 1e-8 of terms ~1e2 err by ~1e-6 absolutely, so entries of ~1e-4 show
relative errors of 1e-3 (measured); the default tolerance 1e-2 still flags
any wrong derivative term, which errs by O(1).
"""

from __future__ import annotations

import re
import tempfile
from dataclasses import dataclass
from pathlib import Path

from ...core.options import SolverOptions, TranscriptionOptions
from .guess import initial_guess
from .problem import BrakingProblem, parameter_vector
from .solve import braking_solver, numeric_scales

_DETECTED = re.compile(r"Derivative checker detected\s+(\d+)\s+error")
_STARTED = "Starting derivative checker"
_CLEAN = "No errors detected by derivative checker"


@dataclass(frozen=True, slots=True)
class DerivativeCheck:
    """Outcome of IPOPT's derivative checker.

    Attributes
    ----------
    ran : bool
        The log shows the checker started.
    errors : int
        Entries IPOPT flagged (0 when it reported none).
    log : str
        IPOPT's output file.
    """

    ran: bool
    errors: int
    log: str


def parse_derivative_checker(log: str) -> DerivativeCheck:
    """Read the derivative checker's verdict from an IPOPT log.

    Raises
    ------
    ValueError
        If the checker started but the log holds no verdict.
    """
    ran = _STARTED in log
    found = _DETECTED.search(log)
    if found:
        return DerivativeCheck(ran=ran, errors=int(found.group(1)), log=log)
    if _CLEAN in log:
        return DerivativeCheck(ran=ran, errors=0, log=log)
    if ran:
        raise ValueError("IPOPT's derivative checker started but its log holds no verdict")
    return DerivativeCheck(ran=False, errors=0, log=log)


def check_derivatives(
    problem: BrakingProblem,
    *,
    tire,
    car,
    transcription: TranscriptionOptions | None = None,
    order: str = "second-order",
    tol: float = 1e-2,
) -> DerivativeCheck:
    """Run IPOPT's ``derivative_test`` of the given ``order`` on the NLP.

    Parameters
    ----------
    problem, tire, car : the case
    transcription : TranscriptionOptions, optional (small N is enough)
    order : "first-order", "second-order" or "only-second-order"
    tol : relative error IPOPT flags (``derivative_test_tol``)
    """
    transcription = transcription or TranscriptionOptions(nodes=8)
    with tempfile.TemporaryDirectory() as folder:
        path = str(Path(folder) / "ipopt.log")
        options = SolverOptions(
            derivative_test=order,
            output_file=path,
            max_iter=0,
            throw=False,
            ipopt=(("point_perturbation_radius", 0.0), ("derivative_test_tol", tol)),
        )
        bs = braking_solver(tire, problem.rate_limited, transcription, options, problem.friction)
        P = parameter_vector(problem, tire, car)
        sc = numeric_scales(bs, P)
        w0 = initial_guess(problem, tire, car, bs.layout, bs.grading, sc, transcription.guess)
        bounds = _opened(bs, bs.bounds(sc, problem, bs.slip_free(problem, w0, sc)), w0)
        bs.solver(x0=w0, p=P, **bounds)
        return parse_derivative_checker(Path(path).read_text())


def _opened(bs, bounds: dict, w0) -> dict:
    """Move the terminal v and sigma (scaled) off zero, in w0, and free their bounds."""
    layout = bs.layout
    last = layout.degree * layout.nodes - 1
    v_end, sigma_end = layout.state_index(1, last), layout.state_index(2, last)
    lbx, ubx = bounds["lbx"].copy(), bounds["ubx"].copy()
    for i, value, low, high in ((v_end, 0.01, 0.0, 2.0), (sigma_end, -0.5, -0.99, 0.99)):
        w0[i], lbx[i], ubx[i] = value, low, high
    return {**bounds, "lbx": lbx, "ubx": ubx}
