"""The two-track vehicle's parameters (docs/model/vehicle.md): the dataclass and its vector.

:class:`TwoTrackParameters` is a planar vehicle on four wheels: mass, yaw
inertia, the centre of gravity's distances to the axles and its height, the
track widths, the wheels' spin inertia and radii, and the brake.  The
built-in vehicles and the loader are :mod:`tmeasy_sym.params.vehicles`; the
TOML form is :mod:`tmeasy_sym.params.io_vehicle`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

from ..errors import ParameterError
from ..laws.vehicle_loads import static_wheel_loads
from .layout import ParameterLayout
from .parameters import QuarterCarParameters, _check_fields

#: Text fields of TwoTrackParameters (labels, not model values).
TEXT_FIELDS = ("name", "source", "tire")


def _num(unit: str, meaning: str, sign: str = "positive", **kw) -> object:
    return field(metadata={"unit": unit, "meaning": meaning, "sign": sign}, **kw)


@dataclass(frozen=True, slots=True, kw_only=True)
class TwoTrackParameters:
    """A planar two-track vehicle with four wheels (docs/model/vehicle.md).

    Wheels are numbered front left, front right, rear left, rear right; the
    front wheels steer.  The wheels are rigid in the vertical (the radii are
    constants) and the chassis does not pitch or roll: the wheel loads follow
    from the accelerations through the centre-of-gravity height ``h``
    (quasi-static load transfer), the lateral part split between the axles
    by ``roll_front``.
    """

    name: str = field(default="unnamed vehicle", metadata={"meaning": "label"})
    source: str = field(default="", metadata={"meaning": "where the values come from"})
    tire: str = field(default="paper", metadata={"meaning": "built-in tire set it runs on"})
    m: float = _num("kg", "total mass, wheels included")
    Iz: float = _num("kg m^2", "yaw moment of inertia about the centre of gravity")
    a: float = _num("m", "centre of gravity to the front axle")
    b: float = _num("m", "centre of gravity to the rear axle")
    track_front: float = _num("m", "track width of the front axle")
    track_rear: float = _num("m", "track width of the rear axle")
    h: float = _num("m", "centre-of-gravity height above the road", "nonnegative")
    roll_front: float = _num(
        "-", "front axle's share of the lateral load transfer", "fraction", default=0.5
    )
    Theta: float = _num("kg m^2", "spin inertia of one wheel")
    rD: float = _num("m", "dynamic rolling radius (contact velocity rD*Omega)")
    rS: float = _num("m", "static loaded radius (lever arm of Fx)")
    TBmax: float = _num("N m", "largest brake torque of one wheel", "nonnegative")
    dN: float = _num("N m s", "damping constant of the enhanced dry-friction brake", default=500.0)
    delta_max: float = _num("rad", "largest steering angle of the front wheels", default=0.5)
    tau_load: float = _num(
        "s", "time constant of the filtered load transfer (option)", default=0.01
    )
    g: float = _num("m/s^2", "gravity", default=9.81)

    def __post_init__(self) -> None:
        for name in TEXT_FIELDS:
            if not isinstance(getattr(self, name), str):
                raise ParameterError(name, getattr(self, name), "must be a string")
        _check_fields(self)
        if self.delta_max >= 1.5:
            raise ParameterError("delta_max", self.delta_max, "must be < 1.5 rad")

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names of all fields, in declaration order."""
        return tuple(f.name for f in fields(cls))

    @classmethod
    def model_names(cls) -> tuple[str, ...]:
        """The numeric fields: the entries of ``p_vehicle`` in vector order."""
        return tuple(n for n in cls.field_names() if n not in TEXT_FIELDS)

    @property
    def wheelbase(self) -> float:
        """a + b [m]."""
        return self.a + self.b

    def static_loads(self, alpha: float = 0.0, beta: float = 0.0) -> tuple[float, ...]:
        """Wheel loads at rest on the road plane [N]: (fl, fr, rl, rr).

        ``alpha`` is the longitudinal and ``beta`` the side slope [rad] of
        the road under the vehicle's heading (the gravity components of
        :func:`tmeasy_sym.laws.vehicle_loads.gravity_in_body`).
        """
        return static_wheel_loads(self, alpha, beta)


def vehicle_layout() -> ParameterLayout:
    """Layout of ``p_vehicle``: the numeric fields of TwoTrackParameters, group ``"vehicle"``."""
    return ParameterLayout.group("vehicle", TwoTrackParameters.model_names())


def vehicle_vector(vehicle: TwoTrackParameters):
    """The vehicle's values as the vector ``p_vehicle`` (:func:`vehicle_layout`)."""
    return vehicle_layout().pack(vehicle=vehicle)


def four_quarter_cars(
    car: QuarterCarParameters,
    *,
    half_wheelbase: float = 1.3,
    track: float = 1.5,
    name: str = "paper",
    tire: str = "paper",
) -> TwoTrackParameters:
    """Four quarter cars as one vehicle: equal loads, no load transfer.

    Mass 4*m, a = b = ``half_wheelbase`` [m] and h = 0, so every wheel
    carries m*g*cos(alpha) on a slope, as the quarter car does; the wheels
    have the quarter car's Theta, r (as rD and rS) and dN.  The yaw inertia
    (that of the four masses at the wheels, 4*m*(a^2 + (track/2)^2)), the
    track [m] and the wheelbase are assumed: they do not act in a straight
    symmetric run.
    """
    return TwoTrackParameters(
        name=name,
        source="four quarter cars of Rill & Hirschberg 2009 (geometry assumed)",
        tire=tire,
        m=4 * car.m,
        Iz=4 * car.m * (half_wheelbase**2 + (track / 2) ** 2),
        a=half_wheelbase,
        b=half_wheelbase,
        track_front=track,
        track_rear=track,
        h=0.0,
        Theta=car.Theta,
        rD=car.r,
        rS=car.r,
        TBmax=2000.0,
        dN=car.dN,
        g=car.g,
    )
