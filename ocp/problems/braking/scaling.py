"""Scaled states and the scaled right-hand side of the braking OCP.

NLP states z = (x/x_ref, v/v0, sigma/sxM, xe/xe_ref[, TB/TBmax]) with

- x_ref = v0^2/(2*a_ref), the point-mass stopping distance [m],
- v0 [m/s], sxM(Fz)/hx [-] (sigma is the slip variable of :mod:`ocp.core.slip`;
  the force peak is at sigma = -sxM/hx), xe_ref = FxM(Fz)/cx [m], TBmax [N m],
- time in units of t_ref = v0/a_ref [s], a_ref the deceleration of the
  binding limit (as in :func:`.problem.stop_bound`): the smaller of the
  grip's FxM/m + g*sin(alpha) and the brake's
  (TBmax/r + m*g*sin(alpha))/(m + Theta/r^2) (a weak brake stops slower
  than the tire allows; its stop must still fit the tf bound, 20*t_ref),
- the control u = TB/TBmax, or u = (dTB/dt)/rate with a rate limit.

The scales are CasADi expressions of the NLP parameters P = (v0, alpha,
TBmax, rate, p_tire, p_car), so they follow any new values without a rebuild.
"""

from __future__ import annotations

import casadi as ca

from tmeasy_sym.model.combined import load_ratio, normalizing_factors_of
from tmeasy_sym.params.layout import (
    ParameterLayout,
    ParameterValues,
    TireValues,
    car_layout,
    model_layout,
)
from tmeasy_sym.params.parameters import TireParameters

from ...core.slip import slip_rate, wheel_speed
from ...core.tire import peak_force, peak_slip
from .model import torque_function
from .problem import PROBLEM_PARAMETERS

#: Scale names in state order.
STATE_SCALES = ("x", "v", "sigma", "xe", "TB")


def nlp_parameter_layout(tire: TireParameters) -> ParameterLayout:
    """Layout of P: groups ``"problem"`` (PROBLEM_PARAMETERS), ``"tire"``, ``"car"``."""
    problem = ParameterLayout.group("problem", PROBLEM_PARAMETERS)
    return ParameterLayout.concat(problem, model_layout(tire))


def split_parameters(tire: TireParameters, P):
    """(p_tire, p_car) parts of the NLP parameter vector."""
    layout = nlp_parameter_layout(tire)
    return layout.part(P, "tire"), layout.part(P, "car")


def parameter_count(tire: TireParameters) -> int:
    """Length of the NLP parameter vector."""
    return nlp_parameter_layout(tire).size


def values(tire: TireParameters, P) -> tuple[TireValues, ParameterValues]:
    """Tire and car values (expressions) taken from P."""
    pt, pc = split_parameters(tire, P)
    return TireValues.from_vector(tire, pt), ParameterValues.from_vector(car_layout(), pc)


def scales(tire: TireParameters, P) -> dict:
    """Scales of states, control and time, plus ``r``, ``vN`` and ``hx``, from P."""
    problem = nlp_parameter_layout(tire).unpack(P)
    v0, alpha, TBmax, rate = (problem[n] for n in PROBLEM_PARAMETERS)
    tv, cv = values(tire, P)
    Fz = cv["m"] * cv["g"] * ca.cos(alpha)
    FxM = peak_force(tire, tv, Fz)
    a_grip = FxM / cv["m"] + cv["g"] * ca.sin(alpha)
    m_eff = cv["m"] + cv["Theta"] / cv["r"] ** 2
    a_brake = (TBmax / cv["r"] + cv["m"] * cv["g"] * ca.sin(alpha)) / m_eff
    a_ref = ca.fmin(a_grip, a_brake)
    hx = normalizing_factors_of(tv, load_ratio(tv, Fz))[0]
    return {
        "x": v0**2 / (2 * a_ref),
        "v": v0,
        "sigma": peak_slip(tire, tv, Fz) / hx,
        "xe": FxM / tv["cx"],
        "TB": TBmax,
        "rate": rate,
        "time": v0 / a_ref,
        "r": cv["r"],
        "vN": tv["vN"],
        "hx": hx,
    }


def state_scale(sc: dict, states: int):
    """Column of the state scales (x, v, sigma, xe[, TB])."""
    return ca.vertcat(*[sc[n] for n in STATE_SCALES[:states]])


def physical_state(z, sc: dict):
    """(x, v, Omega, xe) [m, m/s, rad/s, m] of scaled states z (columns)."""
    x, v = z[0, :] * sc["x"], z[1, :] * sc["v"]
    sigma, xe = z[2, :] * sc["sigma"], z[3, :] * sc["xe"]
    return ca.vertcat(x, v, wheel_speed(v, sigma, sc["r"], sc["vN"], sc["hx"]), xe)


def scaled_rhs(tire: TireParameters, rate_limited: bool, friction=None) -> ca.Function:
    """``(z, u, P) -> dz/dt_s``: the model's right-hand side in scaled units.

    On the road ``friction`` (a friction profile, None: uniform ``mu``).

    The derivatives are per unit of the time scale t_ref, in units of the
    state scales; sigma's rate follows from the chain rule (:mod:`ocp.core.slip`).
    """
    F = torque_function(tire, friction)
    ns = 5 if rate_limited else 4
    z, u = ca.SX.sym("z", ns), ca.SX.sym("u")
    P = ca.SX.sym("P", parameter_count(tire))
    sc = scales(tire, P)
    X = physical_state(z, sc)
    pt, pc = split_parameters(tire, P)
    TB = z[4] * sc["TB"] if rate_limited else u * sc["TB"]
    ode = F(X, 0.0, TB, nlp_parameter_layout(tire).unpack(P)["alpha"], pt, pc)[0]
    dsigma = slip_rate(X[1], X[2], ode[1], ode[2], sc["r"], sc["vN"], sc["hx"])
    rates = [ode[0], ode[1], dsigma, ode[3]] + ([u * sc["rate"]] if rate_limited else [])
    dz = sc["time"] * ca.vertcat(*rates) / state_scale(sc, ns)
    return ca.Function("scaled_rhs", [z, u, P], [dz], ["z", "u", "P"], ["dz"])


def scales_function(tire: TireParameters) -> ca.Function:
    """``P -> scales`` as a Function (outputs named as :func:`scales`)."""
    P = ca.SX.sym("P", parameter_count(tire))
    sc = scales(tire, P)
    return ca.Function("scales", [P], list(sc.values()), ["P"], list(sc))
