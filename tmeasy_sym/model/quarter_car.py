"""The paper's quarter car on a slope (docs/model/quarter_car.md, paper section 4).

States ``x`` [m] (up the slope), ``v`` [m/s], ``Omega`` [rad/s], ``xe`` [m];
inputs the driving torque ``TD`` and the brake capacity ``TBmax`` [N m]; the
slope ``alpha`` [rad].  The wheel is rigid in the vertical: rD = rS = r and
Fz = m*g*cos(alpha).
"""

from __future__ import annotations

from dataclasses import replace

import casadi as ca

from ..errors import ParameterError
from ..params.layout import ParameterValues, TireValues, car_layout
from ..road.friction import FrictionProfile
from .dynamics import tire_state_derivatives
from .moments import rolling_resistance_torque
from .wheel import brake_torque, wheel_acceleration

STATES = ("x", "v", "Omega", "xe")
STATE_UNITS = ("m", "m/s", "rad/s", "m")
INPUTS = ("TD", "TBmax")


def car_parameter_names() -> tuple[str, ...]:
    """Names of the quarter car's model values, in vector order (:func:`car_layout`)."""
    return car_layout().names


def quarter_car_dynamics(
    tv: TireValues,
    cv: ParameterValues,
    state,
    TD,
    TB,
    alpha,
    friction: FrictionProfile | None = None,
    rolling_resistance: bool = False,
) -> dict:
    """Quarter car with a given brake torque ``TB`` [N m] (for optimal control).

    Parameters
    ----------
    tv, cv : tire and car values
    state : sequence (x, v, Omega, xe)
    TD, TB : driving and brake torque [N m]
    alpha : slope [rad], positive uphill in +x
    friction : FrictionProfile, optional
        Factor on the road friction along x: the tire meets mu*friction(x).
    rolling_resistance : bool
        Add the rolling resistance torque My
        (:func:`~tmeasy_sym.model.moments.rolling_resistance_torque`, lever
        and rD the wheel radius r) to the wheel's equation; the tire needs
        ``fR``.  Off by default: the paper's car has none.

    Returns
    -------
    dict with ``ode`` (vertcat of the four derivatives) and outputs ``Fx``,
    ``TB``, ``sxN``, ``Fz``, ``rOmega``.
    """
    x, v, Omega, xe = (state[i] for i in range(4))
    tire = _tire(_on_road(tv, friction, x), cv, v, Omega, xe, alpha)
    TD = TD + _rolling(tv, cv, tire, Omega) if rolling_resistance else TD
    return _assemble(cv, tire, v, Omega, TD, TB, alpha)


def quarter_car_rhs(
    tv: TireValues,
    cv: ParameterValues,
    state,
    TD,
    TBmax,
    alpha,
    friction: FrictionProfile | None = None,
    rolling_resistance: bool = False,
) -> dict:
    """Quarter car with the enhanced dry-friction brake of capacity ``TBmax``.

    Same arguments and outputs as :func:`quarter_car_dynamics`, with the brake
    capacity TBmax [N m] in place of the brake torque.  With
    ``rolling_resistance`` the brake holds the rolling resistance torque too
    (it enters with the driving torque).
    """
    x, v, Omega, xe = (state[i] for i in range(4))
    tire = _tire(_on_road(tv, friction, x), cv, v, Omega, xe, alpha)
    TD = TD + _rolling(tv, cv, tire, Omega) if rolling_resistance else TD
    TB = brake_torque(TD, TBmax, tire["Fx"], Omega, cv["r"], cv["dN"])
    return _assemble(cv, tire, v, Omega, TD, TB, alpha)


def _on_road(tv: TireValues, friction: FrictionProfile | None, x) -> TireValues:
    """The tire values with mu multiplied by the profile's factor at x."""
    if friction is None:
        return tv
    return replace(tv, values={**tv.values, "mu": tv["mu"] * friction(x)})


def _rolling(tv: TireValues, cv: ParameterValues, tire: dict, Omega):
    """My of the rigid wheel (lever and rD the radius r); the tire must have ``fR``."""
    if "fR" not in tv.values:
        raise ParameterError("fR", None, "the rolling resistance needs the coefficient fR")
    r = cv["r"]
    return rolling_resistance_torque(tv, tire["Fz"], Omega, r, r)


def _tire(tv, cv, v, Omega, xe, alpha):
    Fz = cv["m"] * cv["g"] * ca.cos(alpha)
    out = tire_state_derivatives(tv, v, 0.0, Omega, Fz, xe, 0.0, cv["r"])
    return {**out, "Fz": Fz}


def _assemble(cv, tire, v, Omega, TD, TB, alpha):
    m, g, r = cv["m"], cv["g"], cv["r"]
    Fx = tire["Fx"]
    ode = ca.vertcat(
        v,
        (Fx - m * g * ca.sin(alpha)) / m,
        wheel_acceleration(TD, TB, Fx, r, cv["Theta"]),
        tire["dxe"],
    )
    return {
        "ode": ode,
        "Fx": Fx,
        "TB": TB,
        "sxN": tire["sxN"],
        "Fz": tire["Fz"],
        "rOmega": r * Omega,
    }
