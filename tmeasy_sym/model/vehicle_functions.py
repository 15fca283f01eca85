"""Named ``casadi.Function`` of the two-track vehicle.

``two_track``: ``(x, z, u, road, p_tire, p_vehicle) -> (ode, alg, Fz, Fx, Fy,
sxN, syN, TB, acc, Mz, Mb)``, built once per tire structure and form; every value
of the tire (:func:`~tmeasy_sym.model.functions.tire_vector`), the vehicle
(:func:`~tmeasy_sym.params.vehicles.vehicle_vector`) and the road
(:data:`~tmeasy_sym.model.vehicle.ROAD`) is an input.
"""

from __future__ import annotations

import casadi as ca

from ..cache import cached
from ..params.layout import (
    ParameterLayout,
    ParameterValues,
    TireStructure,
    TireValues,
    tire_layout,
)
from ..params.parameters import TireParameters
from ..params.vehicles import vehicle_layout
from .functions import _sym
from .vehicle import ALGEBRAIC, CONTROLS, ROAD_LAYOUT, state_size, two_track_equations

INPUTS = ("x", "z", "u", "road", "p_tire", "p_vehicle")
OUTPUTS = ("ode", "alg", "Fz", "Fx", "Fy", "sxN", "syN", "TB", "acc", "Mz", "Mb")


def two_track_layout(tire: TireParameters | TireStructure) -> ParameterLayout:
    """Layout of ``(road, p_tire, p_vehicle)`` one after the other: groups road, tire, vehicle.

    The parameter vector of a problem over the vehicle (an OCP, a study)
    that treats every road, tire and vehicle value alike.
    """
    return ParameterLayout.concat(ROAD_LAYOUT, tire_layout(tire), vehicle_layout())


def vehicle_symbols(tire: TireParameters | TireStructure, kind: str, load_transfer: str):
    """Symbols (x, z, road, p_tire, p_vehicle) and the tire and vehicle values on them."""
    S = _sym(kind)
    x = S.sym("x", state_size(load_transfer))
    z = S.sym("z", len(ALGEBRAIC) if load_transfer == "dae" else 0)
    road = S.sym("road", ROAD_LAYOUT.size)
    p_tire = S.sym("p_tire", tire_layout(tire).size)
    p_vehicle = S.sym("p_vehicle", vehicle_layout().size)
    tv = TireValues.from_vector(tire, p_tire)
    vp = ParameterValues.from_vector(vehicle_layout(), p_vehicle)
    return x, z, road, p_tire, p_vehicle, tv, vp


def two_track_function(
    tire: TireParameters | TireStructure,
    kind: str = "SX",
    load_transfer: str = "dae",
    brake: str = "capacity",
) -> ca.Function:
    """The two-track vehicle with open-loop inputs.

    ``x`` are the states (:data:`~tmeasy_sym.model.vehicle.STATES`, plus the two
    filter states with ``load_transfer="filtered"``), ``z`` the accelerations
    (ax, ay) [m/s^2] (empty when filtered), ``u`` the inputs
    (:data:`~tmeasy_sym.model.vehicle.CONTROLS`: delta [rad], TD_i, TBmax_i
    [N m]; with ``brake="torque"`` the last four are brake torques), ``road``
    (:data:`~tmeasy_sym.model.vehicle.ROAD`: the slope alpha and the bank
    angle beta [rad], the friction factors of the left and the right side [-]),
    ``p_tire`` and ``p_vehicle`` (the orders of :func:`tmeasy_sym.parameter_names`
    of the tire and of the vehicle).  Outputs: ``ode``, ``alg`` (zero on the
    solution), per wheel ``Fz``, ``Fx``, ``Fy`` [N] (wheel frame), ``sxN``,
    ``syN`` [-], ``TB`` [N m], and ``acc`` = (ax, ay) the forces give [m/s^2],
    per wheel the aligning torque ``Mz`` and the bore torque ``Mb`` [N m].
    """
    return _two_track(TireStructure.of(tire), kind, load_transfer, brake)


@cached()
def _two_track(structure: TireStructure, kind: str, load_transfer: str, brake: str):
    x, z, road, p_tire, p_vehicle, tv, vp = vehicle_symbols(structure, kind, load_transfer)
    u = _sym(kind).sym("u", len(CONTROLS))
    out = two_track_equations(
        tv, vp, x, z, u, ROAD_LAYOUT.unpack(road), load_transfer=load_transfer, brake=brake
    )
    name = "two_track" if brake == "capacity" else "two_track_tb"
    options = {"cse": True} if kind == "SX" else {}
    return ca.Function(
        name, [x, z, u, road, p_tire, p_vehicle], [out[n] for n in OUTPUTS], INPUTS, OUTPUTS,
        options,
    )  # fmt: skip
