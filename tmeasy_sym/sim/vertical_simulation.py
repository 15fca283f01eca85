"""IDAS integration of the vertical quarter car over a phased scenario and a road.

The phase engine of :mod:`tmeasy_sym.sim.simulation` (phase layout, output
grid, integrator cache and result type): one integrator per road, tire
structure, contact options and grid length, every number of the tire, the
car, the torques, the phase duration and the slope a parameter, each phase on
the normalized time tau in [0, 1].  The road is structure: its values are
built into the expression.

The car starts in its static equilibrium on the road at x0 (chassis and
wheel at rest vertically, found by Newton's method); with
``rolling_start=True`` the wheel spins freely, Omega0 = v0/rD.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from ..cache import cached
from ..errors import IntegratorError, ParameterError, SimulationError
from ..model.functions import tire_vector
from ..model.vertical_car import (
    VERTICAL_STATES,
    VerticalCarParameters,
    load_proportional,
    vertical_car_rhs,
)
from ..params.layout import ParameterValues, TireStructure, TireValues, car_layout, tire_layout
from ..params.parameters import TireParameters
from ..road.contact import ContactOptions
from ..road.normal_force import EPS_FZ, require_vertical
from ..road.surfaces import Plane, Road
from .phases import PhaseProblem
from .results import SimulationResult
from .scenario import IntegratorOptions, Scenario
from .simulation import integrate

FUNCTION_INPUTS = ("state", "TD", "TBmax", "alpha", "p_tire", "p_car")
FUNCTION_OUTPUTS = ("ode", "Fx", "Fz", "TB", "sxN", "dz", "dz_rate", "rS", "rD", "Q", "en", "Fs")


def car_vector(car: VerticalCarParameters) -> np.ndarray:
    """The car's values as the vector input ``p_car`` (:func:`car_layout` of the class)."""
    return car_layout(VerticalCarParameters).pack(car=car)


def vertical_car_function(
    road: Road, tire: TireParameters, contact: ContactOptions, eps_Fz: float = EPS_FZ
) -> ca.Function:
    """``(state, TD, TBmax, alpha, p_tire, p_car) -> FUNCTION_OUTPUTS`` (SX, cached).

    ``p_tire`` is :func:`~tmeasy_sym.model.functions.tire_vector` of ``tire`` (which
    must have cz1, cz2), ``p_car`` :func:`car_vector`.
    """
    return _car_function(road, TireStructure.of(tire), contact, eps_Fz)


@cached()
def _car_function(road, tire: TireStructure, contact, eps_Fz):
    S = ca.SX
    state = S.sym("state", len(VERTICAL_STATES))
    TD, TBmax, alpha = S.sym("TD"), S.sym("TBmax"), S.sym("alpha")
    car = car_layout(VerticalCarParameters)
    p_tire, p_car = S.sym("p_tire", tire_layout(tire).size), S.sym("p_car", car.size)
    tv, cv = TireValues.from_vector(tire, p_tire), ParameterValues.from_vector(car, p_car)
    out = vertical_car_rhs(road, tv, cv, state, TD, TBmax, alpha, contact, eps_Fz)
    return ca.Function(
        "vertical_quarter_car",
        [state, TD, TBmax, alpha, p_tire, p_car],
        [out[n] for n in FUNCTION_OUTPUTS],
        FUNCTION_INPUTS,
        FUNCTION_OUTPUTS,
    )


def static_equilibrium(F: ca.Function, x0: float, alpha: float, p_tire, p_car, guess) -> tuple:
    """Chassis and wheel heave (zC, zW) [m] at rest at x0 [m] (Newton's method)."""
    z = ca.SX.sym("z", 2)
    state = ca.vertcat(x0, 0.0, 0.0, 0.0, z[0], 0.0, z[1], 0.0)
    ode = F(state, 0.0, 0.0, alpha, p_tire, p_car)[0]
    root = ca.rootfinder(
        "equilibrium",
        "newton",
        {"x": z, "g": ca.vertcat(ode[5], ode[7])},
        {"abstol": 1e-10, "max_iter": 100},
    )
    try:
        zC, zW = (float(v) for v in np.array(root(guess, [])).ravel())
    except RuntimeError as err:
        raise SimulationError(
            f"no static equilibrium of the car at x0 = {x0:g} m: {err}"
        ) from None
    return zC, zW


def initial_state(F, scenario: Scenario, road: Road, tire, car, *, rolling_start: bool):
    """The 8 initial states: scenario values, static heave and (optionally) free rolling."""
    p_tire, p_car, alpha = tire_vector(tire), car_vector(car), scenario.alpha
    X0 = scenario.x0 * math.cos(alpha)
    lift = float(road.height(X0, 0.0)) - X0 * math.tan(alpha)
    static = car.m * car.g * math.cos(alpha) / tire.cz1
    zW = lift * math.cos(alpha) + tire.r0 - static
    zC = zW - car.chassis_mass * car.g * (1.0 - math.cos(alpha)) / car.spring_stiffness
    zC, zW = static_equilibrium(F, scenario.x0, alpha, p_tire, p_car, [zC, zW])
    x = np.array([scenario.x0, scenario.v0, scenario.Omega0, scenario.xe0, zC, 0.0, zW, 0.0])
    if rolling_start:
        rD = float(F(x, 0.0, 0.0, alpha, p_tire, p_car)[8])
        x[2] = scenario.v0 / rD
    return x


def _is_plane(road: Road) -> bool:
    return all(isinstance(p, Plane) for p in getattr(road, "parts", (road,)))


def _check_slope(scenario: Scenario, road: Road) -> None:
    if not math.isclose(scenario.alpha_deg, road.base_slope_deg, abs_tol=1e-9):
        raise ParameterError(
            "alpha_deg",
            scenario.alpha_deg,
            f"the car's frame must lie in the road's base plane: must equal its slope"
            f" {road.base_slope_deg:g} deg",
        )


def simulate_vertical(
    scenario: Scenario,
    road: Road,
    *,
    tire: TireParameters,
    car: VerticalCarParameters,
    contact: ContactOptions | None = None,
    options: IntegratorOptions | None = None,
    rolling_start: bool = False,
    eps_Fz: float = EPS_FZ,
    max_step: float | str | None = "auto",
    throw: bool = True,
) -> SimulationResult:
    """Integrate the vertical quarter car over ``scenario`` on ``road`` with IDAS.

    Parameters
    ----------
    scenario : Scenario
        Torque program and initial x0, v0, Omega0, xe0; its ``alpha_deg``
        must be the road's base slope (the car's frame).
    road : Road
    tire : TireParameters
        With cz1, cz2; a tire without load dependence is made load
        proportional (:func:`~tmeasy_sym.model.vertical_car.load_proportional`).
    car : VerticalCarParameters
    contact : ContactOptions, optional
    options : IntegratorOptions, optional
    rolling_start : bool
        Start with the wheel rolling freely (Omega0 = v0/rD), ignoring
        ``scenario.Omega0``.
    eps_Fz : float
        Smoothing of Fz >= 0 [N].
    max_step : float, None or "auto"
        Largest IDAS step [s].  The error control cannot see a bump it
        steps over, so on a road with features a step limit is needed:
        "auto" is None on a plane and 1 ms otherwise (at 15 m/s the wheel
        moves 15 mm per step, a quarter of the point spacing).
    throw : bool
        Raise :class:`SimulationError` on failure (default), else return a
        result with ``success=False`` and the solver's message.

    Returns
    -------
    SimulationResult with the 8 states and named outputs (``"Fz [N]"``, ...).
    """
    require_vertical(TireValues.numeric(tire))
    _check_slope(scenario, road)
    max_step = _max_step(road, max_step)
    tire = load_proportional(tire)
    contact, options = contact or ContactOptions(), options or IntegratorOptions()
    F = vertical_car_function(road, tire, contact, eps_Fz)
    p_tire, p_car = tire_vector(tire), car_vector(car)
    x0 = initial_state(F, scenario, road, tire, car, rolling_start=rolling_start)
    problem = PhaseProblem(
        F=F,
        scenario=scenario,
        x0=x0,
        p_tire=p_tire,
        p_car=p_car,
        options=options,
        max_step=max_step,
    )
    run = integrate(problem, auto="idas")
    if not run.success and throw:
        raise IntegratorError(run.message)
    return SimulationResult(
        t=run.t,
        states={name: run.X[i] for i, name in enumerate(VERTICAL_STATES)},
        outputs=vertical_outputs(F, scenario.alpha, run.X, run.U, p_tire, p_car),
        stats={
            "phases": run.stats,
            "wall_time_s": run.wall_time_s,
            "build_wall_time_s": run.build_wall_time_s,
            "road": repr(road),
        },
        success=run.success,
        message=run.message,
        scenario=scenario,
        tire_name=tire.name,
        road=road,
    )


def _max_step(road: Road, max_step):
    if max_step == "auto":
        return None if _is_plane(road) else 1e-3
    if max_step is not None and not (isinstance(max_step, (int, float)) and max_step > 0):
        raise ParameterError("max_step", max_step, "must be > 0 s, None or 'auto'")
    return max_step


def vertical_outputs(F: ca.Function, alpha, X: np.ndarray, U: np.ndarray, p_tire, p_car) -> dict:
    """Named outputs with units along a trajectory ``X`` (8 x N) with inputs ``U`` (2 x N)."""
    values = F.map(X.shape[1])(X, U[0], U[1], alpha, p_tire, p_car)
    out = {name: np.array(v) for name, v in zip(FUNCTION_OUTPUTS, values, strict=True)}
    ode, Q, en = out["ode"], out["Q"], out["en"]
    return {
        "x [m]": X[0],
        "v [m/s]": X[1],
        "Omega [rad/s]": X[2],
        "xe [m]": X[3],
        "zC [m]": X[4],
        "vzC [m/s]": X[5],
        "zW [m]": X[6],
        "vzW [m/s]": X[7],
        "wheel travel [m]": X[6] - X[4],
        "r*Omega [m/s]": out["rD"].ravel() * X[2],
        "Fx [N]": out["Fx"].ravel(),
        "Fz [N]": out["Fz"].ravel(),
        "Fs [N]": out["Fs"].ravel(),
        "TB [N m]": out["TB"].ravel(),
        "TD [N m]": U[0],
        "TBmax [N m]": U[1],
        "sxN [-]": out["sxN"].ravel(),
        "dz [m]": out["dz"].ravel(),
        "d(dz)/dt [m/s]": out["dz_rate"].ravel(),
        "rS [m]": out["rS"].ravel(),
        "rD [m]": out["rD"].ravel(),
        "Qx [m]": Q[0],
        "Qz [m]": Q[2],
        "track normal angle [deg]": np.degrees(np.arctan2(-en[0], en[2])),
        "dxe/dt [m/s]": ode[3],
        "chassis acceleration [m/s^2]": ode[5],
    }
