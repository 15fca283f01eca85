"""The quarter car driven by a brake torque, as the OCP uses it.

:func:`torque_function` is ``tmeasy_sym.functions.quarter_car_torque_function``
cached per tire structure.  In tmeasy_sym 0.1.0 that Function cannot be built
(its input and its output are both named ``TB``: CasADi refuses duplicate IO
names); until that is fixed there, the same Function is wrapped here from the
public model pieces (``quarter_car_dynamics``, ``TireValues``, ``CarValues``)
with the output renamed ``TB_out``.  Positions and meaning are the same:
``(state[4], TD, TB, alpha, p_tire, p_car) -> (ode[4], Fx, TB, sxN, Fz, rOmega)``.
"""

from __future__ import annotations

import casadi as ca

from tmeasy_sym.combined import TireValues, model_parameter_names
from tmeasy_sym.functions import CAR_OUTPUTS, quarter_car_torque_function
from tmeasy_sym.parameters import TireParameters
from tmeasy_sym.simulation import structure_key
from tmeasy_sym.vehicle import CarValues, car_parameter_names, quarter_car_dynamics

_CACHE: dict[tuple, ca.Function] = {}


def torque_function(tire: TireParameters) -> ca.Function:
    """SX quarter car with the brake torque TB [N m] as input (cached by structure)."""
    key = structure_key(tire)
    if key not in _CACHE:
        try:
            _CACHE[key] = quarter_car_torque_function(tire, "SX")
        except RuntimeError as err:
            if "Duplicate IO name" not in str(err):
                raise
            _CACHE[key] = _wrapped(tire)
    return _CACHE[key]


def _wrapped(tire: TireParameters) -> ca.Function:
    state, TD, TB, alpha = (
        ca.SX.sym(n, k) for n, k in (("state", 4), ("TD", 1), ("TB", 1), ("alpha", 1))
    )
    p_tire = ca.SX.sym("p_tire", len(model_parameter_names(tire)))
    p_car = ca.SX.sym("p_car", len(car_parameter_names()))
    tv, cv = TireValues.from_vector(tire, p_tire), CarValues.from_vector(p_car)
    out = quarter_car_dynamics(tv, cv, state, TD, TB, alpha)
    names_out = tuple(n if n != "TB" else "TB_out" for n in CAR_OUTPUTS)
    return ca.Function(
        "quarter_car_tb",
        [state, TD, TB, alpha, p_tire, p_car],
        [out[n] for n in CAR_OUTPUTS],
        ("state", "TD", "TB", "alpha", "p_tire", "p_car"),
        names_out,
    )
