"""The standing start as a core problem: data, the point-mass bound, the core description.

The quarter car (tmeasy_sym's ``quarter_car_torque_function``: states x [m],
v [m/s], Omega [rad/s], xe [m]; TB = 0) starts from rest on a slope of
``slope_deg`` degrees (positive uphill, x up the slope) with the drive
torque TD [N m] (driving positive), |TD| <= ``TDmax``, optionally
|dTD/dt| <= ``rate`` from TD(0) = 0.  Either the distance in ``time`` s is
maximized, or the time to ``distance`` m is minimized.

Start (at rest, the brake just released)
----------------------------------------
x = v = Omega = 0 and xe = m*g*sin(alpha)/cx: the patch holds the car on
the slope as the brake did a moment before (0 on a flat road).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca

from tmeasy_sym.errors import ParameterError
from tmeasy_sym.model.combined import normalizing_factors_of
from tmeasy_sym.model.functions import car_vector, quarter_car_torque_function, tire_vector
from tmeasy_sym.params.checks import require_finite, require_positive, require_range
from tmeasy_sym.params.layout import ParameterValues, TireValues, car_layout, tire_layout

from ...core import model_function
from ...core.tire import peak


class ImpossibleLaunchError(ParameterError):
    """The car cannot move up the slope (the point-mass bound has no positive acceleration)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class LaunchProblem:
    """A standing start.

    Attributes
    ----------
    time : float or None
        Maximize the distance in this time [s] ...
    distance : float or None
        ... or minimize the time to this distance [m] (exactly one of them).
    TDmax : float
        Largest |TD| [N m] (TD the drive torque, driving positive).
    rate : float or None
        Largest |dTD/dt| [N m/s]; TD(0) = 0 then.
    slope_deg : float
        Slope [deg], positive uphill, within (-45, 45).
    """

    time: float | None = None
    distance: float | None = None
    TDmax: float = 1500.0
    rate: float | None = None
    slope_deg: float = 0.0

    def __post_init__(self) -> None:
        if (self.time is None) == (self.distance is None):
            raise ParameterError(
                "time/distance", (self.time, self.distance), "give exactly one of them"
            )
        if self.time is not None:
            require_range("time", self.time, 0.05, 600.0, unit="s")
        if self.distance is not None:
            require_range("distance", self.distance, 0.05, 10_000.0, unit="m")
        require_positive("TDmax", self.TDmax)
        if self.rate is not None:
            require_positive("rate", self.rate)
        require_finite("slope_deg", self.slope_deg)
        if not -45.0 < self.slope_deg < 45.0:
            raise ParameterError("slope_deg", self.slope_deg, "must lie in (-45, 45) deg")

    @property
    def alpha(self) -> float:
        return math.radians(self.slope_deg)

    @property
    def maximize_distance(self) -> bool:
        return self.time is not None


def tire_quantities(tire, p_tire, Fz) -> dict:
    """FxM [N], sxM [-], hx [-] at the load Fz [N] (numbers or expressions), mu/mu0 applied."""
    tv = TireValues.from_vector(tire, p_tire)
    q, FxM, sxM = peak(tv, Fz)
    return {"FxM": FxM, "sxM": sxM, "hx": normalizing_factors_of(tv, q)[0]}


@dataclass(frozen=True, slots=True, kw_only=True)
class LaunchBound:
    """The point-mass bound: the largest constant acceleration the car can have.

    a_grip = FxM(Fz)/m - g*sin(alpha) (FxM with mu/mu0, at Fz = m*g*cos(alpha));
    a_torque = (TDmax/r - m*g*sin(alpha))/(m + Theta/r^2) (a rolling wheel);
    a = min of both; distance = a*T^2/2, time = sqrt(2*D/a).
    """

    acceleration: float
    a_grip: float
    a_torque: float
    limit: str
    distance_m: float | None
    time_s: float | None


def launch_bound(problem: LaunchProblem, tire, car) -> LaunchBound:
    """The point-mass bound of ``problem`` (:class:`LaunchBound`).

    Raises
    ------
    ImpossibleLaunchError
        The bound's acceleration is not positive (the slope is too steep for
        the grip or the torque).
    """
    alpha, m, g, r = problem.alpha, car.m, car.g, car.r
    q = tire_quantities(tire, tire_vector(tire), m * g * math.cos(alpha))
    a_grip = float(q["FxM"]) / m - g * math.sin(alpha)
    a_torque = (problem.TDmax / r - m * g * math.sin(alpha)) / (m + car.Theta / r**2)
    a = min(a_grip, a_torque)
    if a <= 0:
        rule = (
            f"the car cannot start up this slope (grip gives {a_grip:.3g} m/s^2,"
            f" the torque {a_torque:.3g} m/s^2)"
        )
        raise ImpossibleLaunchError("slope_deg", problem.slope_deg, rule)
    limit = "grip" if a_grip <= a_torque else "torque"
    if problem.maximize_distance:
        return LaunchBound(
            acceleration=a,
            a_grip=a_grip,
            a_torque=a_torque,
            limit=limit,
            distance_m=0.5 * a * problem.time**2,
            time_s=None,
        )
    return LaunchBound(
        acceleration=a,
        a_grip=a_grip,
        a_torque=a_torque,
        limit=limit,
        distance_m=None,
        time_s=math.sqrt(2 * problem.distance / a),
    )


def parameter_names(tire) -> tuple[str, ...]:
    """Names of the NLP parameters: alpha, the tire's entries, the car's."""
    return ("alpha", *tire_layout(tire).names, *car_layout().names)


def parameter_values(problem: LaunchProblem, tire, car) -> tuple[float, ...]:
    """The NLP parameter vector of ``problem``, ``tire`` and ``car``."""
    return (problem.alpha, *map(float, tire_vector(tire)), *map(float, car_vector(car)))


def load_functions(tire) -> dict[str, ca.Function]:
    """``p -> sxM``, ``p -> hx`` and ``p -> FxM`` at the car's load m*g*cos(alpha) as Functions.

    sxM [-] is the slip of the peak force FxM [N] (both with mu/mu0), so
    that the peak of the modified slip sxN (driving positive) is sxM/hx.
    """
    names = parameter_names(tire)
    p = ca.SX.sym("p", len(names))
    nt = tire_layout(tire).size
    cv = ParameterValues.from_vector(car_layout(), p[1 + nt :])
    q = tire_quantities(tire, p[1 : 1 + nt], cv["m"] * cv["g"] * ca.cos(p[0]))
    return {k: ca.Function(k, [p], [q[k]]) for k in ("sxM", "hx", "FxM")}


def launch_model(tire) -> tuple[ca.Function, tuple[str, ...]]:
    """The quarter car as ``(x, u, p) -> (xdot, Fx, sxN)``, u = TD, p = :func:`parameter_names`.

    x = (x [m] up the slope, v [m/s], Omega [rad/s], xe [m]); TD [N m] the
    drive torque, driving positive; the brake torque TB is 0 (TB < 0 would
    brake a wheel turning forward); Fx [N] the road's force on the tire,
    driving positive; sxN [-] the modified longitudinal slip (eq. 4),
    positive when driving; alpha [rad] positive uphill.
    """
    model, names = model_function(
        quarter_car_torque_function(tire),
        state="state",
        derivative="ode",
        controls=("TD",),
        parameters={
            "alpha": ("alpha",),
            "p_tire": tire_layout(tire).names,
            "p_car": car_layout().names,
        },
        fixed={"TB": 0.0},
        outputs=("Fx", "sxN"),
    )
    return model, names
