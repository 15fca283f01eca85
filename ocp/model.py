"""The quarter car driven by a brake torque, as the OCP uses it.

:func:`torque_function` is ``tmeasy_sym.model.functions.quarter_car_torque_function``
on the road in force (:func:`ocp.road.current`), cached per tire structure and road:
``(state[4], TD, TB, alpha, p_tire, p_car) -> (ode[4], Fx, TB_applied, sxN, Fz, rOmega)``.
"""

from __future__ import annotations

import casadi as ca

from tmeasy_sym.cache import cached
from tmeasy_sym.model.functions import quarter_car_torque_function
from tmeasy_sym.params.parameters import TireParameters
from tmeasy_sym.sim.simulation import structure_key

from .road import current


def torque_function(tire: TireParameters) -> ca.Function:
    """SX quarter car with the brake torque TB [N m] as input (cached by structure)."""
    return _torque_function(structure_key(tire), current())


@cached()
def _torque_function(structure, friction) -> ca.Function:
    if friction is None:
        return quarter_car_torque_function(structure, "SX")
    return quarter_car_torque_function(structure, "SX", friction)
