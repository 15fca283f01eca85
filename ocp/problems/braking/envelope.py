"""The braking OCP's envelope: a grid of maneuvers and the verdict on each case.

Axes (issue 10): v0 in {1, 5, 20, 40, 60} m/s, slope in {-20, 0, 20} deg,
TBmax in {300, 1000, 3000} N m, rate limit off or 20 kN m/s, road friction mu
and the tire (paper and a Chrono set, passed in).  ``MU`` holds the road
friction values, mu in {0.2, 0.5, 1.0}; :func:`with_mu` sets ``mu`` on the tire
(``None`` keeps the tire's own mu0).

:func:`run_case` gives each case one verdict:

- "solved": success, distance <= every baseline (where a baseline beats the
  discrete optimum within the mesh's error, :func:`.robust.solve_braking`
  returns the baseline: ``answer`` names it) and <= BOUND_FACTOR times
  ``lower_bound_m``;
- "refused": :class:`~.problem.CannotStopError` before solving, its limit
  recorded (the test checks it against the physics);
- "failed": anything else (solver failure, worse than a baseline, mesh, bound).

BOUND_FACTOR = 3: the point-mass bound ignores the tire's force build-up and
the torque ramp, which dominate short stops (measured worst: 1 m/s with the
20 kN m/s ramp; see the benchmark's table).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from itertools import product

from tmeasy_sym.errors import SolverError

from .problem import BrakingProblem, CannotStopError
from .robust import solve_braking

SPEEDS = (1.0, 5.0, 20.0, 40.0, 60.0)
SLOPES = (-20.0, 0.0, 20.0)
#: Road friction values (None would be the tire's own mu0).
MU: tuple[float | None, ...] = (0.2, 0.5, 1.0)
CAPACITIES = (300.0, 1000.0, 3000.0)
RATES: tuple[float | None, ...] = (None, 20_000.0)
#: Largest distance over the point-mass bound of a solved case.
BOUND_FACTOR = 3.0


@dataclass(frozen=True, slots=True, kw_only=True)
class Case:
    """One grid point: tire label, road friction, and the problem."""

    tire: str
    mu: float | None
    problem: BrakingProblem

    @property
    def label(self) -> str:
        p = self.problem
        rate = "off" if p.rate is None else f"{p.rate:g}"
        mu = "mu0" if self.mu is None else f"{self.mu:g}"
        return f"{self.tire}-v{p.v0:g}-s{p.slope_deg:g}-mu{mu}-TB{p.TBmax:g}-rate{rate}"


def grid(tires: tuple[str, ...], mus=None) -> list[Case]:
    """Every combination of the axes for the named tires."""
    mus = MU if mus is None else mus
    return [
        Case(tire=t, mu=mu, problem=BrakingProblem(v0=v, slope_deg=s, TBmax=tb, rate=rate))
        for t, v, s, mu, tb, rate in product(tires, SPEEDS, SLOPES, mus, CAPACITIES, RATES)
    ]


def with_mu(tire, mu: float | None):
    """The tire on a road of friction ``mu`` (unchanged for None)."""
    return tire if mu is None else replace(tire, mu=mu)


def run_case(case: Case, tire, car) -> dict:
    """Solve one case; returns the verdict and its figures (see module docstring)."""
    start = time.perf_counter()
    out: dict = {"case": case.label}
    try:
        result = solve_braking(
            case.problem, tire=with_mu(tire, case.mu), car=car, solver=_no_throw()
        )
    except SolverError as err:  # no solve ran at all
        return {
            **out,
            "verdict": "failed",
            "status": "no solve",
            "limit": "",
            "message": str(err),
            "time_s": time.perf_counter() - start,
        }
    except CannotStopError as err:
        return {
            **out,
            "verdict": "refused",
            "limit": err.limit,
            "message": str(err),
            "time_s": time.perf_counter() - start,
        }
    d = result.stopping_distance_m
    attempts = result.stats.get("attempts", [])
    baselines = [b for b in result.baselines.values() if b is not None]
    worst_baseline = max((d / b for b in baselines), default=0.0)
    to_bound = d / result.lower_bound_m
    solved = result.success and worst_baseline <= 1.0 and to_bound <= BOUND_FACTOR
    return {
        **out,
        "verdict": "solved" if solved else "failed",
        "status": result.status,
        "distance_m": d,
        "to_bound": to_bound,
        "to_baseline": worst_baseline,
        "limit": result.limit,
        "nodes": result.nodes,
        "start": result.stats.get("start"),
        "answer": result.stats.get("answer", "nlp"),
        "message": result.message,
        # the first start's solve on the user's mesh: what one BrakingSolver solve costs
        "first_solve_s": attempts[0]["time_s"] if attempts else None,
        "attempts": len(attempts),
        "time_s": time.perf_counter() - start,
    }


def _no_throw():
    from ...core.options import SolverOptions

    return SolverOptions(throw=False)
