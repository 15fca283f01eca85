"""The two-track vehicle's minimum-distance stop: the problem and its lower bound.

:class:`VehicleBrakingProblem` (speed, the road's two friction factors, the
lane, a curve) and :func:`lower_bound`, the point-mass stop at the static
peak forces.  The vehicle's parameters, scaled model and solver settings are
:mod:`ocp.core.two_track`'s (the lane change uses them too); the NLP is
:mod:`.nlp`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from tmeasy_sym.errors import ParameterError
from tmeasy_sym.model.vehicle_loads import LEFT
from tmeasy_sym.params.checks import require_finite

from ...core.limits import V0_MAX, V0_MIN

#: The paths of the stop: along X, or on a left arc (:attr:`VehicleBrakingProblem.path`).
PATHS = ("straight", "circle")


@dataclass(frozen=True, slots=True, kw_only=True)
class VehicleBrakingProblem:
    """A minimum-distance stop of the two-track vehicle.

    Attributes
    ----------
    v0 : float
        Speed at the brake onset [m/s], V0_MIN to V0_MAX.
    mu_left, mu_right : float
        Friction factors of the road's left (+y) and right side on the tire's
        ``mu`` [-], > 0.
    lane_width : float
        Width W [m] > 0 of the lane: the centre of gravity keeps |e| <= W/2,
        e its offset from the lane's centre line (Y on the straight, the
        distance from the arc in a curve).
    curve_radius : float or None
        Radius [m] of a left curve about (0, R) (the start on it, at steady
        cornering), None for the straight road along X.
    """

    v0: float = field(default=20.0, metadata={"unit": "m/s"})
    mu_left: float = field(default=1.0, metadata={"unit": "-"})
    mu_right: float = field(default=1.0, metadata={"unit": "-"})
    lane_width: float = field(default=3.5, metadata={"unit": "m"})
    curve_radius: float | None = field(default=None, metadata={"unit": "m"})

    def __post_init__(self) -> None:
        if not V0_MIN <= require_finite("v0", self.v0) <= V0_MAX:
            raise ParameterError("v0", self.v0, f"must be in [{V0_MIN:g}, {V0_MAX:g}] m/s")
        for name in ("mu_left", "mu_right", "lane_width"):
            if not require_finite(name, getattr(self, name)) > 0:
                raise ParameterError(name, getattr(self, name), "must be > 0")
        radius = self.curve_radius
        if radius is not None and not require_finite("curve_radius", radius) > 0:
            raise ParameterError("curve_radius", self.curve_radius, "must be > 0 or None")

    @property
    def path(self) -> str:
        """``"straight"`` or ``"circle"`` (fixes the NLP's structure)."""
        return "straight" if self.curve_radius is None else "circle"

    def mirrored(self) -> VehicleBrakingProblem:
        """The same stop with the road's sides swapped (a straight road only)."""
        return replace(self, mu_left=self.mu_right, mu_right=self.mu_left)


class OffLaneStartError(ParameterError):
    """The stop would start outside its lane: in a curve, the slip-controller run the stop
    starts from has left the lane by the brake onset (a curve too tight for the speed)."""


def lower_bound(problem: VehicleBrakingProblem, tire, vehicle) -> float:
    """v0^2/(2*a) [m] with a = sum_i k_i*FxM(Fz_i)/m at the static loads (docs/ocp.md)."""
    total = 0.0
    for i, Fz in enumerate(vehicle.static_loads()):
        k = problem.mu_left if LEFT[i] else problem.mu_right
        total += k * tire.characteristic_at("x", Fz)[1] * tire.mu / tire.mu0
    return problem.v0**2 / (2.0 * total / vehicle.m)
