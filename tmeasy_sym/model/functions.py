"""Named ``casadi.Function`` wrappers of the symbolic model.

Built once per tire structure (load dependence, lateral data, shape and the
smoothing widths are fixed); every numeric value of the tire and the car is
an input, so the same Function serves integration, Jacobians, optimization,
sensitivities and code generation.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..errors import ParameterError
from ..params.layout import ParameterValues, TireStructure, TireValues, car_layout, tire_layout
from ..params.parameters import QuarterCarParameters, TireParameters
from ..road.friction import FrictionProfile
from .bore import bore_state_derivatives, require_bore
from .combined import steady_state_forces
from .dynamics import tire_state_derivatives
from .moments import contact_length, steady_moments, tire_moments
from .quarter_car import quarter_car_dynamics, quarter_car_rhs

TIRE_INPUTS = ("vx", "vy", "Omega", "Fz", "xe", "ye", "rD", "p")
TIRE_OUTPUTS = ("Fx", "Fy", "dxe", "dye", "sxN", "syN", "s")
MOMENT_INPUTS = ("vx", "vy", "Omega", "Fz", "xe", "ye", "gamma", "rD", "p")
MOMENT_OUTPUTS = (
    *("Fx", "Fy", "Mz", "Mx", "My", "dxe", "dye"),
    *("sxN", "syN", "s", "n", "L", "Fy_camber"),
)
FULL_INPUTS = ("vx", "vy", "Omega", "Fz", "xe", "ye", "gamma", "psi_dot", "psie", "rD", "p")
FULL_OUTPUTS = (*MOMENT_OUTPUTS, "Mb", "dpsie", "sB", "RB")
CHRONO8_INPUTS = ("vx", "vy", "Omega", "Fz", "xe", "ye", "Mb_dyn", "gamma", "rD", "p")
CHRONO8_OUTPUTS = (*("Fx", "Fy", "Mz", "Mx", "My", "dxe", "dye", "dMb"), *("Mb", "sB", "s"))
STEADY_MOMENT_INPUTS = ("sxN", "syN", "Fz", "gamma", "speed", "direction", "p")
STEADY_MOMENT_OUTPUTS = ("Fx", "Fy", "Mz", "Mx", "My")
CAR_INPUTS = ("state", "TD", "TBmax", "alpha", "p_tire", "p_car")
CAR_OUTPUTS = ("ode", "Fx", "TB", "sxN", "Fz", "rOmega")


def _sym(kind: str):
    if kind not in ("SX", "MX"):
        raise ParameterError("kind", kind, "must be 'SX' or 'MX'")
    return ca.SX if kind == "SX" else ca.MX


def tire_vector(tire: TireParameters) -> np.ndarray:
    """The tire's model values as the vector input ``p`` of the Functions (:func:`tire_layout`)."""
    return tire_layout(tire).pack(tire=tire)


def car_vector(car: QuarterCarParameters) -> np.ndarray:
    """The car's values as the vector input ``p_car`` (:func:`car_layout`)."""
    return car_layout(type(car)).pack(car=car)


def tire_function(tire: TireParameters | TireStructure, kind: str = "SX") -> ca.Function:
    """The dynamic tire: ``(vx, vy, Omega, Fz, xe, ye, rD, p) -> (Fx, Fy, dxe, dye, sxN, syN, s)``.

    Units: velocities [m/s], Omega [rad/s], Fz [N], deflections [m], rD [m];
    forces [N], rates [m/s], slips [-].  ``p`` is :func:`tire_vector`.
    """
    S = _sym(kind)
    args = [S.sym(n) for n in TIRE_INPUTS[:-1]]
    p = S.sym("p", tire_layout(tire).size)
    out = tire_state_derivatives(TireValues.from_vector(tire, p), *args)
    return ca.Function(
        "tmeasy_tire", [*args, p], [out[n] for n in TIRE_OUTPUTS], TIRE_INPUTS, TIRE_OUTPUTS
    )


def tire_moment_function(tire: TireParameters | TireStructure, kind: str = "SX") -> ca.Function:
    """The dynamic tire with its moments, ``tmeasy_tire_moments`` (docs/model/moments.md).

    ``(vx, vy, Omega, Fz, xe, ye, gamma, rD, p) -> (Fx, Fy, Mz, Mx, My, dxe, dye,
    sxN, syN, s, n, L, Fy_camber)``: the inputs of :func:`tire_function` and
    the camber gamma [rad]; moments [N m], trail n and contact length L [m],
    ``Fy`` the slip force plus the camber side force ``Fy_camber`` [N]
    (under chrono8 Chrono's applied force, ``Fy_camber`` = 0, and ``Mz`` with
    the settled bore torque: :func:`chrono8_tire_function` has its lag).
    A moment whose data the tire lacks is 0.
    """
    S = _sym(kind)
    args = [S.sym(n) for n in MOMENT_INPUTS[:-1]]
    p = S.sym("p", tire_layout(tire).size)
    out = tire_moments(TireValues.from_vector(tire, p), *args)
    return ca.Function(
        "tmeasy_tire_moments",
        [*args, p],
        [out[n] for n in MOMENT_OUTPUTS],
        MOMENT_INPUTS,
        MOMENT_OUTPUTS,
    )


def tire_full_function(tire: TireParameters | TireStructure, kind: str = "SX") -> ca.Function:
    """The whole force and moment set with the bore torque, ``tmeasy_tire_full``.

    ``(vx, vy, Omega, Fz, xe, ye, gamma, psi_dot, psie, rD, p) -> (Fx, Fy, Mz,
    Mx, My, dxe, dye, sxN, syN, s, n, L, Fy_camber, Mb, dpsie, sB, RB)``: the
    inputs and outputs of :func:`tire_moment_function`, plus the rim's turn
    rate ``psi_dot`` [rad/s] about the track normal (steering), the torsional
    deflection ``psie`` [rad] and its rate, the bore torque ``Mb`` [N m], the
    bore slip ``sB`` and radius ``RB`` [m] (docs/model/bore.md).  The bore
    slip takes the forces' slips sxN, syN of the same state and the camber
    (omega_n = psi_dot - Omega*sin(gamma)); the patch length is the set's
    ``patch_length`` where it gives one, else the contact length L of the
    moments.  One Function, so its Jacobian couples all of them exactly.
    Under ``convention="chrono8"`` ``Mz`` already holds Chrono's settled
    camber bore torque (docs/model/chrono.md) and ``Mb`` is the torsional
    model's: with camber, add one of them, not both.

    Raises
    ------
    ParameterError
        The tire has no ``c_psi`` or ``d_psi``.
    """
    require_bore(tire)
    S = _sym(kind)
    args = [S.sym(n) for n in FULL_INPUTS[:-1]]
    vx, vy, Omega, Fz, xe, ye, gamma, psi_dot, psie, rD = args
    p = S.sym("p", tire_layout(tire).size)
    tv = TireValues.from_vector(tire, p)
    out = tire_moments(tv, vx, vy, Omega, Fz, xe, ye, gamma, rD)
    L = tv["patch_length"] if "patch_length" in tv.values else contact_length(tv, Fz)
    bore = bore_state_derivatives(
        tv, psi_dot, Omega, gamma, Fz, psie, rD, L, out["sxN"], out["syN"]
    )
    values = {**out, **{k: bore[k] for k in ("Mb", "dpsie", "sB", "RB")}}
    return ca.Function(
        "tmeasy_tire_full",
        [*args, p],
        [values[n] for n in FULL_OUTPUTS],
        FULL_INPUTS,
        FULL_OUTPUTS,
    )


def chrono8_tire_function(tire: TireParameters | TireStructure, kind: str = "SX") -> ca.Function:
    """Chrono 8's dynamic tire with its lagged bore torque, ``tmeasy_chrono8_tire``.

    ``(vx, vy, Omega, Fz, xe, ye, Mb_dyn, gamma, rD, p) -> (Fx, Fy, Mz, Mx, My,
    dxe, dye, dMb, Mb, sB, s)``: the inputs of :func:`tire_moment_function`
    and the state ``Mb_dyn`` [N m] of Chrono's first-order bore-torque lag,
    whose rate is ``dMb`` [N m/s]; ``Mb`` is the settled bore torque [N m],
    ``sB`` the camber bore slip (docs/model/chrono.md).

    Raises
    ------
    ParameterError
        The tire's convention is not ``"chrono8"``.
    """
    if not TireStructure.of(tire).chrono8:
        raise ParameterError("convention", TireStructure.of(tire).convention, "must be chrono8")
    S = _sym(kind)
    args = [S.sym(n) for n in CHRONO8_INPUTS[:-1]]
    vx, vy, Omega, Fz, xe, ye, Mb_dyn, gamma, rD = args
    p = S.sym("p", tire_layout(tire).size)
    tv = TireValues.from_vector(tire, p)
    out = tire_moments(tv, vx, vy, Omega, Fz, xe, ye, gamma, rD, Mb_dyn=Mb_dyn)
    return ca.Function(
        "tmeasy_chrono8_tire",
        [*args, p],
        [out[n] for n in CHRONO8_OUTPUTS],
        CHRONO8_INPUTS,
        CHRONO8_OUTPUTS,
    )


def steady_moment_function(tire: TireParameters | TireStructure, kind: str = "SX") -> ca.Function:
    """Steady rolling forces and moments, ``tmeasy_steady_moments``.

    ``(sxN, syN, Fz, gamma, speed, direction, p) -> (Fx, Fy, Mz, Mx, My)`` of
    :func:`~tmeasy_sym.model.moments.steady_moments` at the rolling speed
    ``speed`` = rD*|Omega| [m/s] (used under chrono8 only) in ``direction``
    (+1 forward, -1 backward); forces [N], moments [N m].  Under the paper's
    convention ``Fy`` is the slip force without the camber side force.
    """
    S = _sym(kind)
    args = [S.sym(n) for n in STEADY_MOMENT_INPUTS[:-1]]
    sxN, syN, Fz, gamma, speed, direction = args
    p = S.sym("p", tire_layout(tire).size)
    out = steady_moments(TireValues.from_vector(tire, p), sxN, syN, Fz, gamma, direction, speed)
    return ca.Function(
        "tmeasy_steady_moments",
        [*args, p],
        [out[n] for n in STEADY_MOMENT_OUTPUTS],
        STEADY_MOMENT_INPUTS,
        STEADY_MOMENT_OUTPUTS,
    )


def steady_force_function(tire: TireParameters | TireStructure, kind: str = "SX") -> ca.Function:
    """Steady-state forces ``(sxN, syN, Fz, p) -> (Fx, Fy)`` [N] (eq. 6)."""
    S = _sym(kind)
    sxN, syN, Fz = S.sym("sxN"), S.sym("syN"), S.sym("Fz")
    p = S.sym("p", tire_layout(tire).size)
    Fx, Fy = steady_state_forces(TireValues.from_vector(tire, p), sxN, syN, Fz)
    return ca.Function(
        "tmeasy_steady", [sxN, syN, Fz, p], [Fx, Fy], ["sxN", "syN", "Fz", "p"], ["Fx", "Fy"]
    )


def quarter_car_function(
    tire: TireParameters | TireStructure,
    kind: str = "SX",
    friction: FrictionProfile | None = None,
    rolling_resistance: bool = False,
) -> ca.Function:
    """Quarter car with the dry-friction brake.

    ``(state, TD, TBmax, alpha, p_tire, p_car) -> (ode, Fx, TB, sxN, Fz, rOmega)``;
    ``state`` = (x [m], v [m/s], Omega [rad/s], xe [m]); torques [N m];
    alpha [rad]; ``p_tire`` is :func:`tire_vector`, ``p_car`` :func:`car_vector`.
    ``friction`` (a :class:`~tmeasy_sym.road.friction.FrictionProfile`)
    multiplies the road friction ``mu`` by its factor at the position x.
    ``rolling_resistance`` adds the tire's rolling resistance torque to the
    wheel (:func:`~tmeasy_sym.model.quarter_car.quarter_car_rhs`; off by
    default, the paper's car; the Function is then named ``quarter_car_my``).
    """
    name = "quarter_car_my" if rolling_resistance else "quarter_car"
    return _car_function(tire, kind, quarter_car_rhs, name, "TBmax", friction, rolling_resistance)


def quarter_car_torque_function(
    tire: TireParameters | TireStructure,
    kind: str = "SX",
    friction: FrictionProfile | None = None,
    rolling_resistance: bool = False,
) -> ca.Function:
    """Quarter car driven by a given brake torque (the optimal-control model).

    ``(state, TD, TB, alpha, p_tire, p_car) -> (ode, Fx, TB_applied, sxN, Fz, rOmega)``,
    units as in :func:`quarter_car_function` (``TB_applied`` echoes the input:
    CasADi refuses an output named like an input); ``friction`` and
    ``rolling_resistance`` as there.
    """
    name = "quarter_car_tb_my" if rolling_resistance else "quarter_car_tb"
    return _car_function(
        tire, kind, quarter_car_dynamics, name, "TB", friction, rolling_resistance
    )


def _car_function(tire, kind, model, name, brake_input, friction=None, rolling=False):
    S = _sym(kind)
    state = S.sym("state", 4)
    TD, brake, alpha = S.sym("TD"), S.sym(brake_input), S.sym("alpha")
    p_tire = S.sym("p_tire", tire_layout(tire).size)
    p_car = S.sym("p_car", car_layout().size)
    tv, cv = TireValues.from_vector(tire, p_tire), ParameterValues.from_vector(car_layout(), p_car)
    out = model(tv, cv, state, TD, brake, alpha, friction, rolling)
    names_in = ("state", "TD", brake_input, "alpha", "p_tire", "p_car")
    names_out = tuple(n + "_applied" if n == brake_input else n for n in CAR_OUTPUTS)
    return ca.Function(
        name,
        [state, TD, brake, alpha, p_tire, p_car],
        [out[n] for n in CAR_OUTPUTS],
        names_in,
        names_out,
    )
