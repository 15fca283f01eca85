"""Wheel spin and the enhanced dry-friction brake (docs/model/wheel.md).

The brake follows Rill's enhanced dry-friction model (paper ref. [7]): the
torque that holds the wheel at rest, TBst = -(TD - rS*Fx), damped by dN and
bounded by what the brake can give,

    TB = clip(TBst - dN*Omega, -TBmax, +TBmax).

A locked wheel stays locked while |TBst| <= TBmax (Omega decays with the time
constant Theta/dN); a rolling wheel gets TB = -TBmax*sign(Omega) once
|dN*Omega| is large.
"""

from __future__ import annotations

import casadi as ca


def brake_torque(TD, TBmax, Fx, Omega, rS, dN):
    """Enhanced dry-friction brake torque TB [N m].

    Parameters
    ----------
    TD : driving torque [N m]
    TBmax : torque the brake can give, >= 0 [N m]
    Fx : longitudinal tire force [N]
    Omega : wheel angular velocity [rad/s]
    rS : static tire radius, the lever arm of Fx [m]
    dN : damping constant of the brake model [N m s]
    """
    holding = -(TD - rS * Fx)
    return ca.fmin(ca.fmax(holding - dN * Omega, -TBmax), TBmax)


def wheel_acceleration(TD, TB, Fx, rS, Theta):
    """dOmega/dt = (TD + TB - rS*Fx)/Theta [rad/s^2]."""
    return (TD + TB - rS * Fx) / Theta
