"""The quarter car driven by a brake torque, as the OCP uses it.

:func:`torque_function` is ``tmeasy_sym.model.functions.quarter_car_torque_function``
on a road friction profile passed explicitly (None: the uniform ``mu``), cached per
tire structure and profile:
``(state[4], TD, TB, alpha, p_tire, p_car) -> (ode[4], Fx, TB_applied, sxN, Fz, rOmega)``.

Signs: TB is the brake torque in [-TBmax, 0] (negative opposes a forward
spin), TD the drive torque (zero in the braking OCP); Fx and sxN are
positive when the tire drives the car forward.
"""

from __future__ import annotations

import casadi as ca

from tmeasy_sym.cache import cached
from tmeasy_sym.model.functions import quarter_car_torque_function
from tmeasy_sym.params.parameters import TireParameters
from tmeasy_sym.sim.simulation import structure_key


def torque_function(tire: TireParameters, friction=None) -> ca.Function:
    """SX quarter car with the brake torque TB [N m] as input, on the road ``friction``.

    ``friction``: a ``tmeasy_sym.road.friction.FrictionProfile`` (a factor on
    ``mu`` along x), or None for the uniform ``mu``.  Cached by structure and road.
    """
    return _torque_function(structure_key(tire), friction)


@cached()
def _torque_function(structure, friction) -> ca.Function:
    if friction is None:
        return quarter_car_torque_function(structure, "SX")
    return quarter_car_torque_function(structure, "SX", friction)
