"""The models an FMU can hold: states, inputs, outputs, parameters and Functions.

Each :class:`FmuModel` carries one CasADi Function
``tm_ode(x, u, p) -> (xdot, y)`` of the states x, the inputs u and the
parameter vector p (every tire and car value), from which the builder
derives the Jacobian of (xdot, y) with respect to (x, u) for
``fmi2GetDirectionalDerivative`` and the fixed-step scheme of
:mod:`tmeasy_sym.codegen.fixed_step` for co-simulation.

- ``quarter-car``: the rigid quarter car with the dry-friction brake;
  inputs TD, TBmax [N m] and the slope alpha [rad];
- ``tire``: the dynamic tire alone; inputs vx, vy [m/s], Omega [rad/s],
  Fz [N], rD [m]; states the deflections xe, ye [m];
- ``vertical-car``: the quarter car with vertical dynamics on a plane of
  the hill's slope (the road is structure, built in); inputs TD, TBmax.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import casadi as ca

from ..model.combined import model_parameter_names
from ..model.functions import (
    FULL_OUTPUTS,
    MOMENT_OUTPUTS,
    car_vector,
    quarter_car_function,
    tire_full_function,
    tire_moment_function,
    tire_vector,
)
from ..model.quarter_car import STATES, car_parameter_names
from ..model.vertical_car import VERTICAL_STATES, VerticalCarParameters
from ..params.parameters import QuarterCarParameters, TireParameters
from ..road.contact import ContactOptions
from ..road.surfaces import Plane
from ..sim.hill import hill_scenario
from ..sim.vertical_simulation import car_vector as vertical_car_vector
from ..sim.vertical_simulation import initial_state, vertical_car_function

#: Model names of ``tmeasy fmu --model``.
MODELS = ("quarter-car", "tire", "vertical-car")


@dataclass(frozen=True, slots=True, kw_only=True)
class Variable:
    """A scalar variable of the FMU: name, unit ("" for none), start value, description.

    ``above``: a value the variable must exceed (``strict``) or reach; a
    sampled FMU (:mod:`tmeasy_sym.fmu.sampled`) refuses to set an input or a
    parameter below it, or one that is not finite, with ``fmi2Error`` and a
    logged message naming the variable, the value and the rule.
    """

    name: str
    unit: str = ""
    start: float = 0.0
    description: str = ""
    above: float | None = None
    strict: bool = True


@dataclass(frozen=True, slots=True, kw_only=True)
class FmuModel:
    """What an FMU exposes and the Function that computes it.

    Attributes
    ----------
    identifier : str
        The FMI modelIdentifier (the binary's name).
    description : str
    states, inputs, outputs, parameters : tuple of Variable
    ode : casadi.Function
        ``(x, u, p) -> (xdot, y)`` in the order of the variables, SX.
    """

    identifier: str
    description: str
    states: tuple[Variable, ...]
    inputs: tuple[Variable, ...]
    outputs: tuple[Variable, ...]
    parameters: tuple[Variable, ...]
    ode: ca.Function


def _units(cls) -> dict[str, str]:
    return {f.name: f.metadata.get("unit") or "" for f in fields(cls)}


def _clean(unit: str) -> str:
    return "" if unit in ("-", None) else unit


def _parameters(names, values, units, prefix: str) -> tuple[Variable, ...]:
    return tuple(
        Variable(
            name=n, unit=_clean(units.get(n, "")), start=float(v), description=f"{prefix} {n}"
        )
        for n, v in zip(names, values, strict=True)
    )


def _function(x, u, p, xdot, y) -> ca.Function:
    return ca.Function("tm_ode", [x, u, p], [xdot, y], ["x", "u", "p"], ["xdot", "y"])


STATE_UNITS = {"x": "m", "v": "m/s", "Omega": "rad/s", "xe": "m", "ye": "m"}
STATE_UNITS |= {"zC": "m", "vzC": "m/s", "zW": "m", "vzW": "m/s", "psie": "rad"}


def _states(names, values) -> tuple[Variable, ...]:
    return tuple(
        Variable(name=n, unit=STATE_UNITS[n], start=float(v), description=f"state {n}")
        for n, v in zip(names, values, strict=True)
    )


def quarter_car_model(tire: TireParameters, car: QuarterCarParameters) -> FmuModel:
    """The rigid quarter car; starts as the hill maneuver does."""
    scenario = hill_scenario()
    F = quarter_car_function(tire, "SX")
    n_tire = len(model_parameter_names(tire))
    x, u = ca.SX.sym("x", 4), ca.SX.sym("u", 3)
    p = ca.SX.sym("p", n_tire + len(car_parameter_names()))
    ode, Fx, TB, sxN, Fz, rOmega = F(x, u[0], u[1], u[2], p[:n_tire], p[n_tire:])
    params = _parameters(
        model_parameter_names(tire), tire_vector(tire), _units(TireParameters), "tire"
    ) + _parameters(car_parameter_names(), car_vector(car), _units(QuarterCarParameters), "car")
    return FmuModel(
        identifier="tmeasy_quarter_car",
        description=f"TMeasy quarter car with dry-friction brake, tire {tire.name}",
        states=_states(STATES, scenario.initial_state()),
        inputs=(
            Variable(name="TD", unit="N m", description="drive torque"),
            Variable(name="TBmax", unit="N m", description="brake capacity"),
            Variable(name="alpha", unit="rad", start=scenario.alpha, description="road slope"),
        ),
        outputs=(
            Variable(name="Fx", unit="N", description="longitudinal tire force"),
            Variable(name="TB", unit="N m", description="brake torque"),
            Variable(name="sxN", description="normalized longitudinal slip"),
            Variable(name="Fz", unit="N", description="wheel load"),
            Variable(name="rOmega", unit="m/s", description="wheel circumferential speed"),
        ),
        parameters=params,
        ode=_function(x, u, p, ode, ca.vertcat(Fx, TB, sxN, Fz, rOmega)),
    )


#: Outputs of the tire FMU: name, unit, description (the bore torque where the set has it).
_TIRE_OUTPUTS = (
    ("Fx", "N", "longitudinal force"),
    ("Fy", "N", "lateral force (slip and camber)"),
    ("Mz", "N m", "aligning torque"),
    ("Mx", "N m", "overturning moment"),
    ("My", "N m", "rolling resistance torque"),
    ("sxN", "", "normalized longitudinal slip"),
    ("syN", "", "normalized lateral slip"),
    ("s", "", "combined slip"),
)


def tire_model(tire: TireParameters) -> FmuModel:
    """The dynamic tire: contact velocities, Omega, Fz, rD, camber (and the turn rate) in;
    forces, moments and slips out.

    The states are xe, ye and, where the set has ``c_psi`` and ``d_psi``, the
    torsional deflection psie of the bore torque (then the turn rate
    ``psi_dot`` is an input and ``Mb`` an output): :func:`tire_full_function`,
    else :func:`tire_moment_function`.
    """
    bore = tire.c_psi is not None and tire.d_psi is not None
    ns, nu = (3, 7) if bore else (2, 6)
    x, u = ca.SX.sym("x", ns), ca.SX.sym("u", nu)
    p = ca.SX.sym("p", len(model_parameter_names(tire)))
    vx, vy, Omega, Fz, rD, gamma = (u[i] for i in range(6))
    if bore:
        full = tire_full_function(tire, "SX")
        out = full(vx, vy, Omega, Fz, x[0], x[1], gamma, u[6], x[2], rD, p)
        names = FULL_OUTPUTS
    else:
        out = tire_moment_function(tire, "SX")(vx, vy, Omega, Fz, x[0], x[1], gamma, rD, p)
        names = MOMENT_OUTPUTS
    values = dict(zip(names, out, strict=True))
    rates = [values["dxe"], values["dye"]] + ([values["dpsie"]] if bore else [])
    outputs = [*_TIRE_OUTPUTS, *((("Mb", "N m", "bore torque"),) if bore else ())]
    inputs = [
        Variable(name="vx", unit="m/s", description="longitudinal contact velocity"),
        Variable(name="vy", unit="m/s", description="lateral contact velocity"),
        Variable(name="Omega", unit="rad/s", description="wheel angular velocity"),
        Variable(name="Fz", unit="N", start=tire.FzN, description="wheel load"),
        Variable(name="rD", unit="m", start=tire.r0, description="dynamic rolling radius"),
        Variable(name="gamma", unit="rad", description="camber angle"),
    ]
    if bore:
        inputs.append(
            Variable(name="psi_dot", unit="rad/s", description="turn rate of the rim (steering)")
        )
    return FmuModel(
        identifier="tmeasy_tire",
        description=f"TMeasy dynamic tire (first-order deflections), {tire.name}",
        states=_states(("xe", "ye", "psie")[:ns], (0.0,) * ns),
        inputs=tuple(inputs),
        outputs=tuple(Variable(name=n, unit=un, description=d) for n, un, d in outputs),
        parameters=_parameters(
            model_parameter_names(tire), tire_vector(tire), _units(TireParameters), "tire"
        ),
        ode=_function(
            x, u, p, ca.vertcat(*rates), ca.vertcat(*[values[n] for n, _, _ in outputs])
        ),
    )


def vertical_car_model(tire: TireParameters, car: VerticalCarParameters) -> FmuModel:
    """The vertical quarter car on the hill's plane, at rest in its static equilibrium."""
    scenario = hill_scenario()
    road = Plane(slope_deg=scenario.alpha_deg)
    F = vertical_car_function(road, tire, ContactOptions())
    x0 = initial_state(F, scenario, road, tire, car, rolling_start=False)
    n_tire = len(model_parameter_names(tire))
    x, u = ca.SX.sym("x", len(VERTICAL_STATES)), ca.SX.sym("u", 2)
    p = ca.SX.sym("p", n_tire + len(VerticalCarParameters.field_names()))
    out = F(x, u[0], u[1], scenario.alpha, p[:n_tire], p[n_tire:])
    ode, Fx, Fz, TB, sxN, _, _, rS, rD = out[:9]
    params = _parameters(
        model_parameter_names(tire), tire_vector(tire), _units(TireParameters), "tire"
    ) + _parameters(
        VerticalCarParameters.field_names(),
        vertical_car_vector(car),
        _units(VerticalCarParameters),
        "car",
    )
    slope = f"{scenario.alpha_deg:g} deg ({math.radians(scenario.alpha_deg):.6g} rad)"
    return FmuModel(
        identifier="tmeasy_vertical_car",
        description=f"TMeasy quarter car with vertical dynamics on a {slope} plane, {tire.name}",
        states=_states(VERTICAL_STATES, x0),
        inputs=(
            Variable(name="TD", unit="N m", description="drive torque"),
            Variable(name="TBmax", unit="N m", description="brake capacity"),
        ),
        outputs=(
            Variable(name="Fx", unit="N", description="longitudinal tire force"),
            Variable(name="Fz", unit="N", description="wheel load"),
            Variable(name="TB", unit="N m", description="brake torque"),
            Variable(name="sxN", description="normalized longitudinal slip"),
            Variable(name="rS", unit="m", description="static tire radius"),
            Variable(name="rD", unit="m", description="dynamic rolling radius"),
        ),
        parameters=params,
        ode=_function(x, u, p, ode, ca.vertcat(Fx, Fz, TB, sxN, rS, rD)),
    )
