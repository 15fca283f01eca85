"""Roads as symbolic height functions z = h(x, y) (docs/model/contact.md#inputs).

Every road is a frozen, validated dataclass whose :meth:`height` returns a
CasADi expression (or a number for numbers), so the contact geometry built on
it stays differentiable.  Coordinates are global: x, y horizontal [m], z up
[m]; features (steps, bumps, waves) add their height vertically to what lies
beneath, and roads add up with ``+``: ``Plane(slope_deg=15) + Bump(...)``.

Every road is C2 in (x, y), so that the contact forces built on it and the
Jacobians the integrator needs are continuous:

- a ramp rises with the quintic smoothstep ``t^3 (10 - 15 t + 6 t^2)``
  (zero first and second derivative at both ends);
- a step is such a ramp over a short ``width`` (default 1 mm) centred at its
  position: steep (maximum slope 15/8 * height/width, about 94 for 5 cm over
  1 mm) but differentiable.  The four-point contact (:mod:`tmeasy_sym.road.contact`)
  then smooths it over the point spacing, as the tire does in reality;
- a bump is ``height * ((1 + cos(2 pi xi))/2)^2`` on ``|xi| <= 1/2``,
  ``xi = (x - position)/length``: C3, zero outside its base length;
- a measured profile (:mod:`tmeasy_sym.road.profile`) is interpolated by
  CasADi's cubic B-spline (C2) and fades C2-smoothly into its end heights.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..errors import ParameterError
from ..params.checks import require_finite, require_positive


def smoothstep(t):
    """C2 quintic ``t^3 (10 - 15 t + 6 t^2)`` of ``t`` clipped to ``[0, 1]`` [-]."""
    u = ca.fmin(ca.fmax(t, 0.0), 1.0)
    return u**3 * (10.0 - u * (15.0 - 6.0 * u))


class Road:
    """Base class of all roads: ``height(x, y)`` and addition."""

    def height(self, x, y):
        """Road height z [m] at the horizontal position (x, y) [m]."""
        raise NotImplementedError

    def base_height(self, x, y):
        """Height [m] of the road's base plane (the sum of its :class:`Plane` parts)."""
        return 0.0

    def base_gradient(self) -> tuple[float, float]:
        """Gradient (dz/dx, dz/dy) [-] of the base plane."""
        return (0.0, 0.0)

    @property
    def base_slope_deg(self) -> float:
        """Longitudinal slope of the base plane [deg], positive uphill in +x."""
        return math.degrees(math.atan(self.base_gradient()[0]))

    def base_normal(self) -> np.ndarray:
        """Unit normal (3,) of the base plane, pointing up."""
        gx, gy = self.base_gradient()
        n = np.array([-gx, -gy, 1.0])
        return n / np.linalg.norm(n)

    def feature_range(self) -> tuple[float, float] | None:
        """x range [m] where the road departs from its base plane, if bounded."""
        return None

    def __add__(self, other: Road) -> RoadSum:
        if not isinstance(other, Road):
            return NotImplemented
        return RoadSum(parts=(*_parts(self), *_parts(other)))


def _parts(road: Road) -> tuple[Road, ...]:
    return road.parts if isinstance(road, RoadSum) else (road,)


@dataclass(frozen=True, slots=True, kw_only=True)
class Plane(Road):
    """Inclined plane ``z = z0 + tan(slope) x + tan(cross_slope) y``.

    Attributes
    ----------
    slope_deg : float
        Longitudinal slope [deg], positive uphill in +x, |slope_deg| < 90.
    cross_slope_deg : float
        Lateral slope [deg], positive uphill in +y, |cross_slope_deg| < 90.
    z0 : float
        Height at the origin [m].
    """

    slope_deg: float = 0.0
    cross_slope_deg: float = 0.0
    z0: float = 0.0

    def __post_init__(self) -> None:
        for name in ("slope_deg", "cross_slope_deg"):
            if not abs(require_finite(name, getattr(self, name))) < 90:
                raise ParameterError(name, getattr(self, name), "must satisfy |value| < 90")
        require_finite("z0", self.z0)

    def height(self, x, y):
        """Plane height [m] at (x, y) [m]."""
        a, b = math.tan(math.radians(self.slope_deg)), math.tan(math.radians(self.cross_slope_deg))
        return self.z0 + a * x + b * y

    def base_height(self, x, y):
        """The plane itself [m]."""
        return self.height(x, y)

    def base_gradient(self) -> tuple[float, float]:
        """(tan(slope), tan(cross_slope)) [-]."""
        return (
            math.tan(math.radians(self.slope_deg)),
            math.tan(math.radians(self.cross_slope_deg)),
        )

    @property
    def base_slope_deg(self) -> float:
        """The longitudinal slope [deg]."""
        return self.slope_deg


@dataclass(frozen=True, slots=True, kw_only=True)
class Ramp(Road):
    """Rise of ``height`` over ``length`` from ``start`` (C2 quintic smoothstep).

    Attributes
    ----------
    height : float
        Rise [m] (negative: a drop), nonzero.
    length : float
        Horizontal length of the rise [m], > 0.
    start : float
        x where the rise begins [m].
    """

    height_m: float = field(metadata={"unit": "m"})
    length: float = field(metadata={"unit": "m"})
    start: float = field(default=0.0, metadata={"unit": "m"})

    def __post_init__(self) -> None:
        if require_finite("height_m", self.height_m) == 0:
            raise ParameterError("height_m", self.height_m, "must be nonzero")
        require_positive("length", self.length)
        require_finite("start", self.start)

    def height(self, x, y):
        """Ramp height [m] at (x, y) [m]."""
        return self.height_m * smoothstep((x - self.start) / self.length)

    def feature_range(self) -> tuple[float, float]:
        """``[start, start + length]`` [m]."""
        return (self.start, self.start + self.length)


@dataclass(frozen=True, slots=True, kw_only=True)
class Step(Road):
    """A step of ``height_m`` at x = ``position``: a C2 ramp ``width`` wide.

    The default width, 1 mm, is far below the contact point spacing (several
    cm), so the contact sees a true step; the ramp only makes the road
    differentiable.

    Attributes
    ----------
    height_m : float
        Rise [m] (negative: a drop), nonzero.
    position : float
        x of the middle of the step [m].
    width : float
        Width of the ramp [m], > 0.
    """

    height_m: float = field(metadata={"unit": "m"})
    position: float = field(default=0.0, metadata={"unit": "m"})
    width: float = field(default=1e-3, metadata={"unit": "m"})

    def __post_init__(self) -> None:
        if require_finite("height_m", self.height_m) == 0:
            raise ParameterError("height_m", self.height_m, "must be nonzero")
        require_finite("position", self.position)
        require_positive("width", self.width)

    def height(self, x, y):
        """Step height [m] at (x, y) [m]."""
        return self.height_m * smoothstep((x - self.position) / self.width + 0.5)

    def feature_range(self) -> tuple[float, float]:
        """The ramp of the step [m]."""
        return (self.position - self.width / 2, self.position + self.width / 2)


@dataclass(frozen=True, slots=True, kw_only=True)
class Bump(Road):
    """Cosine-squared bump ``height*((1 + cos(2 pi xi))/2)^2``, ``xi = (x - position)/length``.

    Attributes
    ----------
    height_m : float
        Peak height [m] (negative: a pothole), nonzero.
    length : float
        Base length [m], > 0 (zero height outside it).
    position : float
        x of the peak [m].
    """

    height_m: float = field(metadata={"unit": "m"})
    length: float = field(metadata={"unit": "m"})
    position: float = field(default=0.0, metadata={"unit": "m"})

    def __post_init__(self) -> None:
        if require_finite("height_m", self.height_m) == 0:
            raise ParameterError("height_m", self.height_m, "must be nonzero")
        require_positive("length", self.length)
        require_finite("position", self.position)

    def height(self, x, y):
        """Bump height [m] at (x, y) [m]."""
        xi = (x - self.position) / self.length
        shape = (0.5 * (1.0 + ca.cos(2.0 * math.pi * ca.fmin(ca.fmax(xi, -0.5), 0.5)))) ** 2
        return self.height_m * shape

    def feature_range(self) -> tuple[float, float]:
        """The base of the bump [m]."""
        return (self.position - self.length / 2, self.position + self.length / 2)


@dataclass(frozen=True, slots=True, kw_only=True)
class Sine(Road):
    """Sine waves ``amplitude*sin(2 pi (x cos(theta) + y sin(theta))/wavelength + phase)``.

    Attributes
    ----------
    amplitude : float
        [m], nonzero.
    wavelength : float
        [m], > 0.
    heading_deg : float
        Direction the waves run in [deg]: 0 along x, 90 along y (lateral waves).
    phase_deg : float
        Phase at the origin [deg].
    """

    amplitude: float = field(metadata={"unit": "m"})
    wavelength: float = field(metadata={"unit": "m"})
    heading_deg: float = field(default=0.0, metadata={"unit": "deg"})
    phase_deg: float = field(default=0.0, metadata={"unit": "deg"})

    def __post_init__(self) -> None:
        if require_finite("amplitude", self.amplitude) == 0:
            raise ParameterError("amplitude", self.amplitude, "must be nonzero")
        require_positive("wavelength", self.wavelength)
        require_finite("heading_deg", self.heading_deg)
        require_finite("phase_deg", self.phase_deg)

    def height(self, x, y):
        """Wave height [m] at (x, y) [m]."""
        th = math.radians(self.heading_deg)
        arg = 2.0 * math.pi * (x * math.cos(th) + y * math.sin(th)) / self.wavelength
        return self.amplitude * ca.sin(arg + math.radians(self.phase_deg))


@dataclass(frozen=True, slots=True)
class RoadSum(Road):
    """The sum of several roads' heights (``a + b``)."""

    parts: tuple[Road, ...]

    def __post_init__(self) -> None:
        if not self.parts or not all(isinstance(p, Road) for p in self.parts):
            raise ParameterError("parts", self.parts, "must be a non-empty tuple of roads")

    def height(self, x, y):
        """Sum of the parts' heights [m]."""
        return sum((p.height(x, y) for p in self.parts[1:]), self.parts[0].height(x, y))

    def base_height(self, x, y):
        """Sum of the parts' base heights [m]."""
        return sum((p.base_height(x, y) for p in self.parts[1:]), self.parts[0].base_height(x, y))

    def base_gradient(self) -> tuple[float, float]:
        """Sum of the parts' base gradients [-]."""
        grads = [p.base_gradient() for p in self.parts]
        return (sum(g[0] for g in grads), sum(g[1] for g in grads))

    @property
    def base_slope_deg(self) -> float:
        """Slope [deg] of the sum of the planes (exactly a single plane's slope)."""
        sloped = [p.base_slope_deg for p in self.parts if p.base_slope_deg != 0.0]
        if len(sloped) == 1:
            return sloped[0]
        return math.degrees(math.atan(self.base_gradient()[0]))

    def feature_range(self) -> tuple[float, float] | None:
        """Union of the parts' feature ranges [m]."""
        ranges = [r for r in (p.feature_range() for p in self.parts) if r is not None]
        if not ranges:
            return None
        return (min(r[0] for r in ranges), max(r[1] for r in ranges))
