"""The braking OCP across its envelope: a fixed sample of ocp.problems.braking.envelope's grid.

Every case is either solved (success, distance <= every baseline, <= 3 times
the point-mass bound: ocp.problems.braking.envelope.run_case) or refused
with the "cannot stop:" reason the physics gives.  The expected reason is
computed here from the point-mass formulas (ocp/problems/braking/problem.py's rules written
out again): grip if m*g*|sin| >= mu/mu0*FxM downhill, brake capacity if
TBmax/r <= m*g*|sin| downhill.  The full grid runs in
benchmarks/bench_envelope.py.
"""

from __future__ import annotations

import math
import random

import pytest

from ocp.problems.braking.envelope import grid, run_case, with_mu
from tmeasy_sym.params.sets import paper_quarter_car, paper_tire
from tmeasy_sym.params.tires import load_tire

TIRES = {"paper": paper_tire(), "chrono": load_tire("hmmwv")}
CAR = paper_quarter_car()
#: 14 cases of the 540 drawn with a fixed seed (every axis varies), but those where
#: the locked wheel slides away (see below), plus a refusal
#: of each kind: brake capacity on each tire, grip (mu = 0.2 on -20 deg).
ALL = grid(tuple(TIRES))
REFUSED = [c for c in ALL if c.problem.slope_deg == -20 and c.problem.TBmax == 300]
GRIP = [c for c in ALL if c.problem.slope_deg == -20 and c.mu == 0.2 and c.problem.TBmax == 3000]


def expected_refusal(case) -> str | None:
    p, tire = case.problem, with_mu(TIRES[case.tire], case.mu)
    mg_sin = CAR.m * CAR.g * math.sin(math.radians(p.slope_deg))
    FxM = tire.characteristic_at("x", CAR.m * CAR.g * math.cos(math.radians(p.slope_deg)))[1]
    mu0 = getattr(tire, "mu0", 1.0) or 1.0
    ratio = (getattr(tire, "mu", None) or mu0) / mu0
    if -mg_sin >= ratio * FxM:
        return "grip"
    if p.TBmax / CAR.r <= -mg_sin:
        return "brake capacity"
    return None


DRAWN = [ALL[i] for i in sorted(random.Random(10).sample(range(len(ALL)), 14))]


def locked_wheel_slides_away(case) -> bool:
    """mu/mu0*min(FxS, FxM)/m + g*sin(alpha) <= 0: a locked wheel never stops, so both
    baselines fail and the solves start from the linear guess.  Drawn above: 2 cases of
    the HMMWV set at mu = 0.5 on -20 deg, solved in 5.3 s (5 m/s) and 56 s (60 m/s,
    N = 640) on an idle machine: in benchmarks/bench_envelope.py, not here."""
    p, tire = case.problem, with_mu(TIRES[case.tire], case.mu)
    _, FxM, _, FxS, _ = tire.characteristic_at("x", CAR.m * CAR.g * math.cos(p.alpha))
    ratio = tire.mu / tire.mu0
    return ratio * min(FxS, FxM) / CAR.m + CAR.g * math.sin(p.alpha) <= 0


#: The cases the onset refinement (ocp.problems.braking.robust.refined) made pass: the wheel
#: locks within milliseconds of the onset, and doubling N alone never resolved it.
ONSET = [
    c
    for c in ALL
    if c.tire == "paper"
    and c.problem.slope_deg == -20
    and c.problem.rate is None
    and c.problem.TBmax == 3000
    and (c.problem.v0, c.mu) in ((1.0, 0.5), (5.0, 1.0))
]

SAMPLE = [
    *(c for c in DRAWN if expected_refusal(c) is not None or not locked_wheel_slides_away(c)),
    REFUSED[5],
    REFUSED[-1],
    GRIP[0],
    *ONSET,
]


def test_the_onset_cases_are_in_the_sample():
    assert len(ONSET) == 2


@pytest.mark.parametrize("case", SAMPLE, ids=lambda c: c.label)
def test_case_is_solved_or_rightly_refused(case):
    row = run_case(case, TIRES[case.tire], CAR)
    expected = expected_refusal(case)
    if expected is not None:
        assert row["verdict"] == "refused", row
        assert row["limit"] == expected and row["message"].startswith("cannot stop: " + expected)
    else:
        assert row["verdict"] == "solved", row


def test_a_weak_brake_at_its_rate_is_never_beaten_by_its_baseline():
    """TBmax = 300 N m at 20 kN m/s from 20 m/s: the brake limits, so applying it at
    its rate (the full-brake baseline) is the optimum itself, which the piecewise
    constant control on the mesh matches only up to the mesh's error (measured
    1.3e-5 longer).  The result must still not be longer than any baseline, and when
    the baseline is returned the NLP's own distance is kept and is the longer one."""
    from ocp.problems.braking.problem import BrakingProblem
    from ocp.problems.braking.robust import solve_braking

    problem = BrakingProblem(v0=20.0, TBmax=300.0, rate=20000.0)
    result = solve_braking(problem, tire=TIRES["paper"], car=CAR)
    assert result.success, result.message
    baselines = [b for b in result.baselines.values() if b is not None]
    assert baselines and result.stopping_distance_m <= min(baselines)
    answer = result.stats["answer"]
    if answer != "nlp":
        assert answer.startswith("baseline: ")
        assert result.stats["nlp_distance_m"] > result.stopping_distance_m
        assert result.replay_distance_m == result.stopping_distance_m
        assert result.outputs["x [m]"][-1] == pytest.approx(result.stopping_distance_m)
