"""The ISO 3888-2 course, the body's outline and the gate measure (lane_change.course)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ocp.problems.lane_change.course import (
    VehicleBody,
    body_of,
    gate_violation,
    iso3888_2,
    mesh_points,
    windows,
    x_range,
)
from ocp.problems.lane_change.solve import LaneChangeProblem
from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.tires import load_tire
from tmeasy_sym.params.vehicles import load_vehicle


@pytest.mark.parametrize("w", [1.6, 2.1375, 2.5])
def test_the_lanes_are_those_of_iso_3888_2(w):
    l1, l3, l5 = iso3888_2(w).lanes
    # lane 1: 12 m long, 1.1 w + 0.25 wide; 13.5 m free; lane 3: 11 m, w + 1 wide, its
    # right edge 1 m left of lane 1's left edge; 12.5 m free; lane 5: 12 m, 1.3 w + 0.25
    # (at least 3 m) wide, its right edge in line with lane 1's
    assert (l1.x_start, l1.x_end) == (0.0, 12.0)
    assert l1.width == pytest.approx(1.1 * w + 0.25, abs=1e-12)
    assert l3.x_start - l1.x_end == pytest.approx(13.5)
    assert l3.length == pytest.approx(11.0) and l3.width == pytest.approx(w + 1.0)
    assert l3.y_right - l1.y_left == pytest.approx(1.0)
    assert l5.x_start - l3.x_end == pytest.approx(12.5)
    assert l5.length == pytest.approx(12.0) and l5.x_end == pytest.approx(61.0)
    assert l5.width == pytest.approx(max(1.3 * w + 0.25, 3.0))
    assert l5.y_right == l1.y_right


def test_lane_5_is_at_least_3_m_wide():
    assert iso3888_2(1.6).lanes[2].width == 3.0  # 1.3*1.6 + 0.25 = 2.33 < 3
    assert iso3888_2(2.5).lanes[2].width == pytest.approx(3.5)


def test_cones_stand_on_the_edges_at_the_ends_and_at_most_3_m_apart():
    for lane in iso3888_2(2.0).lanes:
        cones = lane.cones()
        assert set(np.round(cones[:, 1], 12)) == {round(lane.y_right, 12), round(lane.y_left, 12)}
        for y in (lane.y_right, lane.y_left):
            xs = np.sort(cones[np.isclose(cones[:, 1], y), 0])
            assert xs[0] == lane.x_start and xs[-1] == lane.x_end
            assert np.diff(xs).max() <= 3.0 + 1e-12


def test_bad_widths_and_bodies_are_refused():
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ParameterError, match="vehicle_width"):
            iso3888_2(bad)
    with pytest.raises(ParameterError, match="front"):
        VehicleBody(width=2.0, front=0.0, rear=2.0)


def test_the_hmmwv_body_is_the_wheels_envelope():
    tire, vehicle = load_tire("hmmwv"), load_vehicle("hmmwv")
    body = body_of(vehicle, tire)
    assert body.width == pytest.approx(vehicle.track_front + tire.width)
    assert body.front == pytest.approx(vehicle.a + tire.r0)
    assert body.rear == pytest.approx(vehicle.b + tire.r0)


BODY = VehicleBody(width=2.0, front=2.0, rear=2.5)
COURSE = iso3888_2(2.0)


def test_outline_corners_rotate_about_the_centre_of_gravity():
    corners = BODY.outline(10.0, 1.0, math.pi / 2)  # pointing to +Y
    np.testing.assert_allclose(corners, [[9.0, 3.0], [11.0, 3.0], [11.0, -1.5], [9.0, -1.5]],
                               atol=1e-12)  # fmt: skip


def test_gate_violation_is_exact_for_a_straight_body():
    l1 = COURSE.lanes[0]
    centre = 0.5 * (l1.y_left + l1.y_right)
    # straight, centred in lane 1: inside, the margin on each side (l1.width - 2)/2
    assert gate_violation(COURSE, BODY, 6.0, centre, 0.0) == 0.0
    # 0.3 m too far left: the left side 0.3 - margin beyond lane 1's left edge
    margin = 0.5 * (l1.width - BODY.width)
    assert gate_violation(COURSE, BODY, 6.0, centre + margin + 0.3, 0.0) == pytest.approx(0.3)
    # far out in the free stretch between the lanes: no lane under the body
    assert gate_violation(COURSE, BODY, 19.0, 20.0, 0.0) == 0.0


def test_gate_violation_counts_only_the_part_of_the_body_inside_a_lane():
    l1 = COURSE.lanes[0]
    # the front 1 m past lane 1's end, yawed to the left: the front corners are past
    # X = 12 and do not count; the highest point of the body inside X <= 12 is its left
    # side line at X = 12 (the rear corners are inside the lane)
    psi, X = 0.2, 12.0 - 1.0
    Y = 0.5 * (l1.y_left + l1.y_right) + 0.5
    v = gate_violation(COURSE, BODY, X, Y, psi)
    s = 1.0  # the left edge: body coordinates (lam, s) with X + lam cos - s sin = 12
    lam = (12.0 - X + s * math.sin(psi)) / math.cos(psi)
    y_edge = Y + lam * math.sin(psi) + s * math.cos(psi)
    assert v == pytest.approx(y_edge - l1.y_left, abs=1e-12)
    front_left = BODY.outline(X, Y, psi)[0]
    assert front_left[0] > 12.0 and front_left[1] - l1.y_left > v + 0.1


def test_windows_and_mesh_points():
    start, end = x_range(COURSE, BODY)
    assert (start, end) == (-2.0, 63.5)
    points = mesh_points(COURSE, BODY, 60)
    assert points[0] == start and points[-1] == end and np.all(np.diff(points) > 0)
    assert points.size - 1 >= 60
    wins = windows(COURSE, BODY)
    # 3 lanes x (4 corners + 2 ends x 2 sides)
    assert len(wins) == 3 * (4 + 4)
    for win in wins:  # every window's ends inside the run are mesh points
        for x in (win.x_lo, win.x_hi):
            if start < x < end:
                assert np.min(np.abs(points - x)) < 1e-12
    for x in (0.0, 61.0):  # the timed stretch's ends
        assert np.min(np.abs(points - x)) < 1e-12


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"objective": "fastest"}, "objective"),
        ({"objective": "min-time"}, "v0"),
        ({"objective": "min-time", "v0": -1.0}, "v0"),
        ({"objective": "min-time", "v0": math.nan}, "v0"),
        ({"v0": 15.0}, "v0"),
        ({"mu": 0.0}, "mu"),
        ({"gate_margin": -0.01}, "gate_margin"),
    ],
)
def test_bad_problems_are_refused_naming_the_field(kwargs, field):
    with pytest.raises(ParameterError) as info:
        LaneChangeProblem(**kwargs)
    assert info.value.field == field


def test_the_windows_rules_keep_the_body_inside_the_lanes():
    """Where every rule whose window holds the CG's X is met, the exact measure is 0:
    corners and lane-end side lines are the whole rule (course docstring), up to yaw
    angles whose shift of a corner's X, |l|(1 - cos psi) + w/2 |sin psi|, is within
    CORNER_MARGIN (0.18 rad for this body)."""
    from ocp.problems.lane_change.nlp import window_terms

    rng = np.random.default_rng(24)
    wins = windows(COURSE, BODY)
    start, end = x_range(COURSE, BODY)
    n, met, outside = 20000, 0, 0
    X = rng.uniform(start, end, n)
    Y = rng.uniform(-0.5, 7.5, n)
    psi = rng.uniform(-0.18, 0.18, n)
    for k in range(n):
        terms = [t for win in wins if win.x_lo <= X[k] <= win.x_hi
                 for t in window_terms(win, COURSE, BODY, X[k], Y[k], psi[k],
                                       trig=(np.sin, np.cos))]  # fmt: skip
        v = gate_violation(COURSE, BODY, X[k], Y[k], psi[k])
        if min(terms, default=1.0) >= 0.0:
            met += 1
            assert v <= 1e-12, (X[k], Y[k], psi[k], v)
        elif v > 0.0:
            outside += 1
    assert met > 1000 and outside > 1000  # both cases sampled
