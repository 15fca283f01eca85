"""The quarter car driven by a brake torque, as the OCP uses it.

:func:`torque_function` is ``tmeasy_sym.functions.quarter_car_torque_function``
cached per tire structure:
``(state[4], TD, TB, alpha, p_tire, p_car) -> (ode[4], Fx, TB_applied, sxN, Fz, rOmega)``.
"""

from __future__ import annotations

import casadi as ca

from tmeasy_sym.functions import quarter_car_torque_function
from tmeasy_sym.parameters import TireParameters
from tmeasy_sym.simulation import structure_key

_CACHE: dict[tuple, ca.Function] = {}


def torque_function(tire: TireParameters) -> ca.Function:
    """SX quarter car with the brake torque TB [N m] as input (cached by structure)."""
    key = structure_key(tire)
    if key not in _CACHE:
        _CACHE[key] = quarter_car_torque_function(tire, "SX")
    return _CACHE[key]
