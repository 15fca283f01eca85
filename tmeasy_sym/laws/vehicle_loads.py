"""Geometry, gravity on the sloped road and the load transfer of the two-track vehicle.

docs/model/vehicle.md.  The road is a plane whose X axis rises at the
longitudinal slope ``alpha`` and whose Y axis rises at the side slope
``beta``; gravity in the road frame is

    gX = -g*sin(alpha),  gY = -g*cos(alpha)*sin(beta),  gN = g*cos(alpha)*cos(beta),

and in the vehicle's frame (yaw psi) gx = gX*cos(psi) + gY*sin(psi),
gy = -gX*sin(psi) + gY*cos(psi).  The chassis neither pitches nor rolls, so
the wheel loads balance the forces at the centre of gravity (height h)
quasi-statically: with the accelerations ax, ay of the centre of gravity in
the vehicle frame,

    front axle  Ff = m*(gN*b - h*(ax - gx))/l,   rear  Fr = m*(gN*a + h*(ax - gx))/l,
    left - right on an axle: 2*share*M/track,    M = -h*m*(ay - gy),

with the front axle's share ``roll_front`` of the roll moment M.  Works alike
on floats and CasADi expressions.
"""

from __future__ import annotations

import math

import casadi as ca

#: Wheel labels in vector order: front left, front right, rear left, rear right.
WHEELS = ("fl", "fr", "rl", "rr")
#: True for the wheels on the left side (+y).
LEFT = (True, False, True, False)


def wheel_positions(vp) -> tuple[tuple[object, object], ...]:
    """(x_i, y_i) of the four contact points relative to the centre of gravity [m]."""
    a, b = vp["a"], vp["b"]
    tf, tr = 0.5 * vp["track_front"], 0.5 * vp["track_rear"]
    return ((a, tf), (a, -tf), (-b, tr), (-b, -tr))


def _trig(x):
    if isinstance(x, (ca.SX, ca.MX, ca.DM)):
        return ca.sin(x), ca.cos(x)
    return math.sin(x), math.cos(x)


def gravity_in_body(g, alpha, beta, psi):
    """(gx, gy, gN) [m/s^2]: gravity along the vehicle's x, y and into the road."""
    sa, ca_ = _trig(alpha)
    sb, cb = _trig(beta)
    sp, cp = _trig(psi)
    gX, gY, gN = -g * sa, -g * ca_ * sb, g * ca_ * cb
    return gX * cp + gY * sp, -gX * sp + gY * cp, gN


def wheel_loads(vp, ax, ay, gx, gy, gN) -> tuple:
    """Quasi-static wheel loads (fl, fr, rl, rr) [N] (module docstring).

    Parameters
    ----------
    vp : mapping of the vehicle values (m, a, b, h, track_front, track_rear, roll_front)
    ax, ay : accelerations of the centre of gravity in the vehicle frame [m/s^2]
    gx, gy, gN : gravity components (:func:`gravity_in_body`) [m/s^2]
    """
    m, a, b, h = vp["m"], vp["a"], vp["b"], vp["h"]
    wheelbase = a + b
    front = m * (gN * b - h * (ax - gx)) / wheelbase
    rear = m * (gN * a + h * (ax - gx)) / wheelbase
    roll = -h * m * (ay - gy)
    dfront = vp["roll_front"] * roll / vp["track_front"]
    drear = (1.0 - vp["roll_front"]) * roll / vp["track_rear"]
    return (0.5 * front + dfront, 0.5 * front - dfront, 0.5 * rear + drear, 0.5 * rear - drear)


def static_wheel_loads(vehicle, alpha: float = 0.0, beta: float = 0.0) -> tuple[float, ...]:
    """Wheel loads [N] of the vehicle at rest, heading along the road's X axis."""
    values = {n: getattr(vehicle, n) for n in vehicle.model_names()}
    gx, gy, gN = gravity_in_body(vehicle.g, alpha, beta, 0.0)
    return tuple(float(F) for F in wheel_loads(values, 0.0, 0.0, gx, gy, gN))
