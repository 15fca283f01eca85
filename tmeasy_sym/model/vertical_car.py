"""A quarter car with vertical dynamics on an uneven road.

Chassis (mass mC) and wheel (mass mW) move together along the car's
longitudinal axis t and separately, through the suspension spring cS and
damper dS, along its vertical axis n.  The car's frame is the road's base
plane: t = (cos(alpha), 0, sin(alpha)), n = (-sin(alpha), 0, cos(alpha)) in
global coordinates (x forward, z up), alpha the base slope.

States ``VERTICAL_STATES``:

- ``x`` [m], ``v`` [m/s]: travel along t and its rate (as the rigid car's);
- ``Omega`` [rad/s], ``xe`` [m]: wheel spin and longitudinal tire deflection;
- ``zC`` [m], ``vzC`` [m/s]: chassis heave along n;
- ``zW`` [m], ``vzW`` [m/s]: wheel centre along n, so that M = x*t + zW*n.

The spring carries mC*g when zC = zW (its design position); the wheel travel
(suspension compression) is zW - zC.  The contact (:mod:`tmeasy_sym.road.contact`)
gives the track frame, the deflection and its rate, rS and rD (with the
weight interpolated in the load, :func:`~tmeasy_sym.model.moments.radius_weight`,
where the tire gives ``rD_weight_2``); the wheel load follows
:func:`~tmeasy_sym.road.normal_force.normal_force`; the force
F = Fx*ex + Fz*en of the road acts on the wheel, and the wheel spins with the
enhanced dry-friction brake of :mod:`tmeasy_sym.model.wheel`:

    (mC + mW) dv/dt = F.t - (mC + mW) g sin(alpha)
    mC dvzC/dt      = Fs - mC g cos(alpha),        Fs = cS (zW - zC) + mC g + dS (vzW - vzC)
    mW dvzW/dt      = F.n - Fs - mW g cos(alpha)
    Theta dOmega/dt = TD + TB - rS Fx

The car is planar (no lateral motion): Fy and the lateral deflection are
left out.  On a plane at rest Fz = (mC + mW) g cos(alpha), the rigid car's.
"""

from __future__ import annotations

import dataclasses

import casadi as ca

from ..params.layout import ParameterValues, TireValues
from ..params.parameters import TireParameters
from ..params.vertical import VerticalCarParameters
from ..road.contact import ContactOptions, contact_state
from ..road.normal_force import EPS_FZ, normal_force
from ..road.surfaces import Road
from .dynamics import tire_state_derivatives
from .moments import dynamic_radius
from .wheel import brake_torque, wheel_acceleration

__all__ = [
    "VERTICAL_STATES",
    "VERTICAL_STATE_UNITS",
    "VerticalCarParameters",
    "car_frame",
    "load_proportional",
    "suspension_force",
    "vertical_car_rhs",
]

VERTICAL_STATES = ("x", "v", "Omega", "xe", "zC", "vzC", "zW", "vzW")
VERTICAL_STATE_UNITS = ("m", "m/s", "rad/s", "m", "m", "m/s", "m", "m/s")


def load_proportional(tire: TireParameters) -> TireParameters:
    """The tire with forces proportional to the load if it has no load dependence.

    A tire given at one load only (the paper's) keeps its characteristic at
    every load; a wheel in the air would then still transmit force.  Here it
    is read as force-like values proportional to Fz and slip-like values
    constant (the twins at 2*FzN are 2*Y1 and X1), which is the same tire
    at Fz = FzN and transmits nothing at Fz = 0.  A load-dependent tire is
    returned unchanged.
    """
    if tire.load_dependent:
        return tire
    twins: dict[str, float] = {}
    for axis in ("x", "y") if tire.has_axis("y") else ("x",):
        names = TireParameters.characteristic_names(axis)
        for i, name in enumerate(names):
            factor = 1.0 if i in (2, 4) else 2.0
            twins[name + "_2"] = factor * getattr(tire, name)
    return dataclasses.replace(tire, **twins)


def car_frame(alpha):
    """Unit vectors t (longitudinal) and n (vertical) of the car on slope alpha [rad]."""
    c, s = ca.cos(alpha), ca.sin(alpha)
    return ca.vertcat(c, 0.0, s), ca.vertcat(-s, 0.0, c)


def _wheel_contact(road, tv, state, alpha, options):
    x, v, zW, vzW = state[0], state[1], state[6], state[7]
    t, n = car_frame(alpha)
    M, vM = x * t + zW * n, v * t + vzW * n
    eyR, omega = ca.DM([0.0, 1.0, 0.0]), ca.DM.zeros(3)
    return contact_state(road, tv, M, eyR, vM, omega, options), t, n


def suspension_force(cv: ParameterValues, zC, vzC, zW, vzW):
    """Force Fs [N] of the suspension on the chassis (up), mC*g at zC = zW."""
    spring = cv["spring_stiffness"] * (zW - zC) + cv["chassis_mass"] * cv["g"]
    return spring + cv["damper"] * (vzW - vzC)


def vertical_car_rhs(
    road: Road,
    tv: TireValues,
    cv: ParameterValues,
    state,
    TD,
    TBmax,
    alpha,
    options: ContactOptions | None = None,
    eps_Fz: float = EPS_FZ,
) -> dict:
    """Right-hand side and outputs of the vertical quarter car.

    Parameters
    ----------
    road : Road
    tv, cv : tire values (with cz1, cz2) and car values
    state : sequence of the 8 ``VERTICAL_STATES``
    TD, TBmax : driving torque and brake capacity [N m]
    alpha : slope of the car's frame [rad] (the road's base slope)
    options : contact options; eps_Fz : smoothing of Fz >= 0 [N]

    Returns
    -------
    dict: ``ode`` (8 derivatives); ``Fx``, ``Fz``, ``Fs`` [N], ``TB`` [N m],
    ``sxN`` [-], ``dz``, ``rS``, ``rD`` [m], ``dz_rate`` [m/s], ``Q`` [m], ``en``.
    """
    Omega, xe, zC, vzC, zW, vzW = (state[i] for i in range(2, 8))
    c, t, n = _wheel_contact(road, tv, state, alpha, options or ContactOptions())
    Fz = normal_force(tv, c["dz"], c["dz_rate"], eps_Fz)
    rD = dynamic_radius(tv, c["rS"], Fz) if "rD_weight_2" in tv.values else c["rD"]
    tire = tire_state_derivatives(tv, c["vx"], 0.0, Omega, Fz, xe, 0.0, rD)
    Fx = tire["Fx"]
    F = Fx * c["ex"] + Fz * c["en"]
    TB = brake_torque(TD, TBmax, Fx, Omega, c["rS"], cv["dN"])
    mC, mW, g = cv["chassis_mass"], cv["wheel_mass"], cv["g"]
    Fs = suspension_force(cv, zC, vzC, zW, vzW)
    gn = g * ca.cos(alpha)
    ode = ca.vertcat(
        state[1],
        ca.dot(F, t) / (mC + mW) - g * ca.sin(alpha),
        wheel_acceleration(TD, TB, Fx, c["rS"], cv["Theta"]),
        tire["dxe"],
        vzC,
        Fs / mC - gn,
        vzW,
        (ca.dot(F, n) - Fs) / mW - gn,
    )
    return {
        "ode": ode,
        "Fx": Fx,
        "Fz": Fz,
        "TB": TB,
        "sxN": tire["sxN"],
        "Fs": Fs,
        "rD": rD,
        **{k: c[k] for k in ("dz", "dz_rate", "rS", "Q", "en", "vx")},
    }
