"""The ISO 3888-2 double lane change: the course, the vehicle's outline, the gate windows.

Course (ISO 3888-2:2011, the obstacle-avoidance test), for a vehicle of width
w, in the road frame of the OCP: X along the course from the entry of lane 1,
Y to the left, Y = 0 the right edge of lane 1 (and of lane 5):

====  =========  ==========  ==================================  ====================
lane  X [m]      length [m]  width [m]                           right edge Y [m]
====  =========  ==========  ==================================  ====================
1     0 - 12     12          1.1 w + 0.25                        0
2     12 - 25.5  13.5        (free)
3     25.5-36.5  11          w + 1                               lane 1's left edge + 1
4     36.5 - 49  12.5        (free)
5     49 - 61    12          1.3 w + 0.25, at least 3            0
====  =========  ==========  ==================================  ====================

The lanes are marked by cones on their edges; here a lane is the rectangle
[X_start, X_end] x [Y_right, Y_left], and the rule is that no point of the
vehicle's body whose X lies in [X_start, X_end] leaves [Y_right, Y_left]
(:func:`gate_violation` measures exactly that).  The cones of the plot stand
on the edges (at most :data:`CONE_SPACING` apart, the lanes' ends included).

The body is a rectangle (:class:`VehicleBody`): width w, ``front`` ahead of
and ``rear`` behind the centre of gravity.  The vehicle parameters
(:class:`~tmeasy_sym.params.vehicles.TwoTrackParameters`) have no outline, so
:func:`body_of` takes the wheels' envelope: w = the larger track + the tire
width, front = a + r0, rear = b + r0 (HMMWV: 2.1375 m x (2.1149 + 2.2029) m;
Chrono's HMMWV is 2.16 m wide and 4.57 m long).

Gate windows (:func:`windows`)
------------------------------
The OCP has the centre of gravity's X at fixed mesh points, so every rule
is put on the mesh intervals where it holds for the whole interval:

- corner windows: a corner (l, s), l = front or -rear along the body and
  s = +-w/2 across it, is inside lane j's X range while the CG's X is in
  [X_start - l, X_end - l] (at psi = 0); its Y = Y + l*sin(psi) +
  s*cos(psi) must then be in [Y_right, Y_left].  At a yaw angle psi the
  corner's X differs from X + l by up to |l|*(1 - cos psi) + w/2*|sin psi|
  (0.18 m at 0.15 rad), so the window is widened by :data:`CORNER_MARGIN` on
  both sides (conservative: the corner is held inside the lane a little
  longer than it needs).
- edge windows: a lane's ends X_e (its first and last cones on both sides)
  lie within the body's length while the CG's X is in [X_e - front,
  X_e + rear]; there the body's side line must pass the cone on its side:
  the cone's lateral coordinate in the body frame eta = -(X_e - X)*sin(psi)
  + (Y_c - Y)*cos(psi) at most -w/2 (a right cone) or at least w/2 (a left one).

The lowest point of the body within a lane's X range is a corner in that
range or a point of the side line at one of the lane's ends (the body is
convex, its lower boundary piecewise linear), so corners and ends together
are the whole rule, up to the yaw angle's shift of the windows.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.checks import require_finite

#: ISO 3888-2 section lengths [m]: lane 1, free, lane 3, free, lane 5.
SECTIONS = (12.0, 13.5, 11.0, 12.5, 12.0)
#: Largest spacing of the cones drawn along a lane's edge [m].
CONE_SPACING = 3.0
#: Widening [m] of the corner windows on each side (module docstring).
CORNER_MARGIN = 0.25


@dataclass(frozen=True, slots=True, kw_only=True)
class Lane:
    """One lane of the course: [x_start, x_end] x [y_right, y_left] [m]."""

    name: str
    x_start: float
    x_end: float
    y_right: float
    y_left: float

    @property
    def width(self) -> float:
        """y_left - y_right [m]."""
        return self.y_left - self.y_right

    @property
    def length(self) -> float:
        """x_end - x_start [m]."""
        return self.x_end - self.x_start

    def cones(self) -> np.ndarray:
        """Cone positions (X, Y) [m] on both edges, as an n x 2 array."""
        count = max(2, math.ceil(self.length / CONE_SPACING) + 1)
        xs = np.linspace(self.x_start, self.x_end, count)
        return np.array([(x, y) for y in (self.y_right, self.y_left) for x in xs])


@dataclass(frozen=True, slots=True, kw_only=True)
class VehicleBody:
    """The vehicle's outline, a rectangle about the centre of gravity [m].

    Attributes
    ----------
    width : float
        Width w [m] > 0 (the course's lane widths are made from it).
    front, rear : float
        Length [m] > 0 ahead of and behind the centre of gravity.
    """

    width: float = field(metadata={"unit": "m"})
    front: float = field(metadata={"unit": "m"})
    rear: float = field(metadata={"unit": "m"})

    def __post_init__(self) -> None:
        for name in ("width", "front", "rear"):
            if not require_finite(name, getattr(self, name)) > 0:
                raise ParameterError(name, getattr(self, name), "must be > 0 m")

    def corners(self) -> tuple[tuple[float, float], ...]:
        """(l, s) of the corners in the body frame: front left, front right, rear right,
        rear left (l forward, s to the left) [m]."""
        h = 0.5 * self.width
        return ((self.front, h), (self.front, -h), (-self.rear, -h), (-self.rear, h))

    def outline(self, X, Y, psi) -> np.ndarray:
        """World (X, Y) [m] of the four corners at the poses (X, Y, psi): shape (..., 4, 2)."""
        X, Y, psi = (np.asarray(v, dtype=float)[..., None] for v in (X, Y, psi))
        l, s = np.array(self.corners()).T
        c, n = np.cos(psi), np.sin(psi)
        return np.stack([X + l * c - s * n, Y + l * n + s * c], axis=-1)


def body_of(vehicle, tire) -> VehicleBody:
    """The wheels' envelope: width = larger track + tire width, front = a + r0, rear = b + r0."""
    width = max(vehicle.track_front, vehicle.track_rear) + tire.width
    return VehicleBody(width=width, front=vehicle.a + tire.r0, rear=vehicle.b + tire.r0)


@dataclass(frozen=True, slots=True)
class Course:
    """The lanes of a course (in X order) and the width w they were made for [m]."""

    lanes: tuple[Lane, ...]
    vehicle_width: float

    @property
    def x_end(self) -> float:
        """X of the last lane's end [m]."""
        return self.lanes[-1].x_end


def iso3888_2(vehicle_width: float) -> Course:
    """The ISO 3888-2 double lane change for a vehicle of width ``vehicle_width`` [m].

    Raises
    ------
    ParameterError
        A width that is not a positive number.
    """
    w = require_finite("vehicle_width", vehicle_width)
    if not w > 0:
        raise ParameterError("vehicle_width", vehicle_width, "must be > 0 m")
    l1, free2, l3, free4, l5 = SECTIONS
    width1, width3, width5 = 1.1 * w + 0.25, w + 1.0, max(1.3 * w + 0.25, 3.0)
    x3 = l1 + free2
    x5 = x3 + l3 + free4
    lanes = (
        Lane(name="lane 1", x_start=0.0, x_end=l1, y_right=0.0, y_left=width1),
        Lane(name="lane 3", x_start=x3, x_end=x3 + l3, y_right=width1 + 1.0,
             y_left=width1 + 1.0 + width3),
        Lane(name="lane 5", x_start=x5, x_end=x5 + l5, y_right=0.0, y_left=width5),
    )  # fmt: skip
    return Course(lanes, w)


@dataclass(frozen=True, slots=True)
class Window:
    """A rule held while the CG's X is in [x_lo, x_hi] [m] (module docstring).

    ``kind`` "corner": corner ``corner`` (index into :meth:`VehicleBody.corners`)
    within lane ``lane``'s Y range; "edge": the cone at (``x_cone``, ``y_cone``)
    outside the body, on its ``side`` (+1 left, -1 right).
    """

    kind: str
    lane: int
    x_lo: float
    x_hi: float
    corner: int = -1
    x_cone: float = math.nan
    y_cone: float = math.nan
    side: int = 0


def windows(course: Course, body: VehicleBody, margin: float = CORNER_MARGIN) -> list[Window]:
    """The corner and edge windows of every lane (module docstring)."""
    out = []
    for j, lane in enumerate(course.lanes):
        for c, (l, _s) in enumerate(body.corners()):
            out.append(Window("corner", j, lane.x_start - l - margin, lane.x_end - l + margin,
                              corner=c))  # fmt: skip
        for x in (lane.x_start, lane.x_end):
            for y, side in ((lane.y_right, -1), (lane.y_left, 1)):
                out.append(Window("edge", j, x - body.front, x + body.rear, x_cone=x,
                                  y_cone=y, side=side))  # fmt: skip
    return out


def x_range(course: Course, body: VehicleBody) -> tuple[float, float]:
    """(start, end) of the CG's X [m]: the front at lane 1's entry, the rear at the end."""
    return course.lanes[0].x_start - body.front, course.x_end + body.rear


def mesh_points(course: Course, body: VehicleBody, nodes: int, pace=None) -> np.ndarray:
    """Mesh points of the CG's X [m]: every window's ends, the rest about evenly spaced.

    About ``nodes`` intervals: each stretch between two window ends gets
    ceil(length/h) equal intervals with h = (end - start)/nodes; the result
    has at least ``nodes`` intervals (a few more where short stretches round up).
    ``pace`` = (X [m], dt/dX [s/m]) of an answer spaces them evenly in
    tau(X) = X/L + t(X)/t_end instead (half the nodes by length, half by time:
    an answer that slows down gets shorter intervals there).
    """
    start, end = x_range(course, body)
    ends = {start, end, course.lanes[0].x_start, course.x_end}  # the timed stretch's ends
    for win in windows(course, body):
        ends.update(x for x in (win.x_lo, win.x_hi) if start < x < end)
    breaks = np.array(sorted(ends))
    fine = np.linspace(start, end, 2001)
    tau = (fine - start) / (end - start)
    if pace is not None:
        rate = np.interp(fine, *pace)
        t = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(fine))])
        tau = 0.5 * (tau + t / t[-1])
    tau_breaks = np.interp(breaks, fine, tau)
    h = 1.0 / nodes
    points = [breaks[:1]]
    for (_, b), (ta, tb) in zip(
        itertools.pairwise(breaks), itertools.pairwise(tau_breaks), strict=True
    ):
        count = max(1, math.ceil((tb - ta) / h - 1e-9))
        inner = np.interp(np.linspace(ta, tb, count + 1)[1:-1], tau, fine)
        points.append(np.concatenate([inner, [b]]))
    return np.concatenate(points)


def gate_violation(course: Course, body: VehicleBody, X, Y, psi) -> np.ndarray:
    """How far [m] the body leaves a lane at each pose (0 inside): exact for the rectangle.

    The body's outline at each pose is clipped to each lane's X range; the
    violation is the largest of Y_right - min Y and max Y - Y_left over the
    clipped polygon's vertices (the extremes of a convex polygon), over lanes.
    """
    corners = body.outline(X, Y, psi).reshape(-1, 4, 2)
    out = np.zeros(corners.shape[0])
    for k, poly in enumerate(corners):
        for lane in course.lanes:
            clipped = _clip(_clip(poly, lane.x_start, 1.0), lane.x_end, -1.0)
            if clipped.size:
                ys = clipped[:, 1]
                out[k] = max(out[k], lane.y_right - ys.min(), ys.max() - lane.y_left)
    return out.reshape(np.shape(X))


def _clip(poly: np.ndarray, x: float, sign: float) -> np.ndarray:
    """The polygon's part where sign*(X - x) >= 0 (Sutherland-Hodgman, one half-plane)."""
    out = []
    n = len(poly)
    for i in range(n):
        p, q = poly[i], poly[(i + 1) % n]
        dp, dq = sign * (p[0] - x), sign * (q[0] - x)
        if dp >= 0:
            out.append(p)
        if dp * dq < 0:
            out.append(p + (q - p) * (dp / (dp - dq)))
    return np.array(out).reshape(-1, 2)
