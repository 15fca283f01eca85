"""Tire moments: aligning torque, rolling resistance, overturning moment; camber force.

docs/model/moments.md.  All functions take a
:class:`~tmeasy_sym.params.layout.TireValues` (numbers or CasADi
expressions) and work alike on floats, SX and MX.  A tire without the data
of a moment gets that moment as 0 (the fields are optional):

- **Contact length** L = 2*sqrt(r0*dz) from the static deflection dz at the
  load Fz, dz the root of FzS(dz) = a1*dz + a2*dz^2 = Fz (the vertical
  characteristic of :mod:`~tmeasy_sym.road.normal_force`, from cz1, cz2).
  This is Chrono 8's ``plen = 2*sqrt(r0*depth)``; it equals the chord
  2*sqrt(2*r0*dzB) of the unloaded circle cut at the belt deflection
  dzB = dz/2 (belt and flanks deflect alike).  Near dz = 0 the square root
  is replaced by a C1 quadratic (below dz = :data:`EPS_DEFLECTION`), so dL/dFz
  stays finite at Fz = 0.  Without vertical data L = 0.
- **Pneumatic trail** n = (n/L)(sy)*L with Rill's two-piece function
  (:func:`normalized_trail`) of the *physical* lateral slip sy = hy*syN, the
  normalized slip scaled back by hy.  Chrono 8's ``ChTMeasyTire`` passes its
  ``m_states.sy = -vy/vta`` (vta = rD*|Omega| + vnum, before the division by
  hsyn) to ``tmy_tireoff``, and Rill's book gives n/L over the lateral slip
  of the pure lateral characteristic: sy0 and syE are on the scale of syM
  and syS (HMMWV: syE = syS).  With Chrono's placement of vnum, hy*syN is
  Chrono's sy exactly; with the paper's it is -vy/(rD*|Omega| + vN/hy).
  |sy| is smoothed over ``eps_s`` (the trail has a slope at sy = 0+), so n
  is C1 everywhere.  sy0 and syE are scaled by mu/mu0 like sM, sS (Chrono's
  ``muscale``); nL0, sy0, syE are linear in the load between FzN and 2*FzN
  (Chrono's ``InterpL``).  Mz = -n*Fy with the dynamic slip force Fy.
- **Rolling resistance** My = -fR*Fz*rS*sgn(rD*Omega) with fR linear in the
  load, rS = r0 - dz (rD without vertical data) and the C2 sign
  :func:`~tmeasy_sym.laws.smooth.smooth_sign` of width :data:`EPS_ROLL`:
  a viscous torque near Omega = 0 that vanishes at stand-still, so it can
  neither drive nor hold the wheel.
- **Camber side force** (Chrono 8): Fy_gamma = f/3 * sy_gamma with the
  camber slip sy_gamma = -(L/2)*Omega*sin(gamma)/(rD*|Omega| + vN) and f the
  global derivative F/s of the combined characteristic.
- **Overturning moment** Mx = Fz*yQ, the moment about the track x axis at the
  geometric contact point P of the load applied at the static contact point
  Q (:mod:`~tmeasy_sym.road.contact_area`): yQ = (b/2)*t*cos(gamma), t the
  centroid of the deflected area (trapezoid -h/(3*dz), triangle
  -sgn(h)*(1 - 2/3*sqrt(dz/|h|)), h = (b/2)*sin(gamma)).  For a linear
  spring and both edges on the road this is Chrono's Mx = -cz*b^2*gamma/12.
  A model that already applies Fz at Q must not add Mx again.

The bore torque (and the camber bore slip) are not here under the paper's
convention (:mod:`~tmeasy_sym.model.bore`).

Under ``convention="chrono8"`` the applied forces and moments are Chrono 8's
(:mod:`~tmeasy_sym.model.chrono8`, docs/model/chrono.md): the camber is
limited to +-5 deg; its bore slip sB = -RB*Omega*sin(gamma)/vta joins the
generalized slip of the forces; no camber side force is applied
(``Fy_camber`` = 0); Mz = -n*Fy_dyn + Mb with the bore torque Mb = RB*f*sB
(its lagged value ``Mb_dyn`` where the caller carries it); Mx = -cz*b^2*gamma/12;
and the static deflection is that of Chrono's spring a1*dz + 2*a2*dz^2.
"""

from __future__ import annotations

import casadi as ca

from ..laws.load import slip_like
from ..laws.smooth import smooth_abs, smooth_radius, smooth_sign
from ..params.layout import TireValues
from ..road.normal_force import quadratic_coefficient, tangent_stiffness, vertical_coefficients
from . import chrono8
from .combined import (
    capped_load,
    generalized_characteristic,
    load_ratio,
    normalizing_factors_of,
)
from .dynamics import tire_state_derivatives

#: Half width of the smooth sign of the rolling resistance, on rD*Omega [m/s].
EPS_ROLL = 0.1

#: Below this static deflection [m] the contact length's square root is a C1 quadratic.
EPS_DEFLECTION = 1e-5

#: Trail fields at FzN (twins at 2*FzN end in ``_2``).
TRAIL_NAMES = ("nL0", "sy0", "syE")


def has_vertical(tv: TireValues) -> bool:
    """True if the tire has the vertical stiffness cz1, cz2."""
    return "cz1" in tv.values


def has_trail(tv: TireValues) -> bool:
    """True if the tire has pneumatic trail data."""
    return "nL0" in tv.values


def _linear_in_load(tv: TireValues, name: str, Fz):
    """``name`` at the load Fz: linear between FzN and 2*FzN, constant without twin."""
    if name + "_2" not in tv.values:
        return tv[name]
    return slip_like(tv[name], tv[name + "_2"], capped_load(tv, Fz) / tv["FzN"])


def static_deflection(tv: TireValues, Fz):
    """Deflection dz [m] with FzS(dz) = max(Fz, 0): 2*Fz/(a1 + sqrt(a1^2 + 4*a2*Fz)).

    Beyond the largest load of a degressive tire (c2 < c1, far above 2*FzN)
    the discriminant is kept at >= 0.  Under chrono8 a2 is Chrono's 2*a2
    (:func:`~tmeasy_sym.road.normal_force.quadratic_coefficient`).
    """
    a1, _ = vertical_coefficients(tv)
    a2 = quadratic_coefficient(tv)
    F = ca.fmax(Fz, 0.0)
    return 2.0 * F / (a1 + ca.sqrt(ca.fmax(a1 * a1 + 4.0 * a2 * F, 0.0)))


def _sqrt_c1(u, ue):
    """sqrt(u) for u >= ue, below it sqrt(ue)*(3/2*t - 1/2*t^2), t = u/ue: C1, 0 at 0."""
    t = u / ue
    return ca.if_else(u >= ue, ca.sqrt(ca.fmax(u, ue)), ca.sqrt(ue) * t * (1.5 - 0.5 * t))


def contact_length(tv: TireValues, Fz):
    """Contact length L = 2*sqrt(r0*dz(Fz)) [m] (module docstring); 0 without vertical data."""
    if not has_vertical(tv):
        return 0.0
    r0 = tv["r0"]
    return 2.0 * _sqrt_c1(r0 * static_deflection(tv, Fz), r0 * EPS_DEFLECTION)


def trail_values(tv: TireValues, Fz):
    """(nL0, sy0, syE) at the load Fz on the road mu (sy0, syE scaled by mu/mu0)."""
    nL0, sy0, syE = (_linear_in_load(tv, n, Fz) for n in TRAIL_NAMES)
    k = tv["mu"] / tv["mu0"]
    return nL0, k * sy0, k * syE


def normalized_trail(sy, nL0, sy0, syE, eps: float = 0.0):
    """Rill's normalized pneumatic trail n/L [-] at the lateral slip ``sy``.

    With a = |sy| (smoothed over ``eps``), w = sy0/syE and u = a/sy0:

    - a <= sy0: nL0*((1 - w)*(1 - u) + w*(1 - (3 - 2u)*u^2));
    - sy0 < a < syE: -nL0*(1 - w)*(a - sy0)/sy0*((syE - a)/(syE - sy0))^2;
    - a >= syE: 0.

    Value and slope are continuous at sy0 (0, -nL0*(1 - w)/sy0) and at syE
    (0, 0); needs 0 < sy0 < syE (checked by the tire).
    """
    a = smooth_abs(sy, eps)
    w = sy0 / syE
    u = a / sy0
    low = nL0 * ((1.0 - w) * (1.0 - u) + w * (1.0 - (3.0 - 2.0 * u) * u * u))
    v = (syE - a) / (syE - sy0)
    high = -nL0 * (1.0 - w) * (a - sy0) / sy0 * v * v
    return ca.if_else(a <= sy0, low, ca.if_else(a < syE, high, 0.0))


def pneumatic_trail(tv: TireValues, sy, Fz):
    """Trail n = (n/L)(sy)*L [m] at the physical lateral slip ``sy``; 0 without trail data."""
    if not has_trail(tv):
        return 0.0
    nL = normalized_trail(sy, *trail_values(tv, Fz), tv.structure.eps_s)
    return nL * contact_length(tv, Fz)


def rolling_lever(tv: TireValues, Fz, rD):
    """Lever arm of the rolling resistance [m]: rS = r0 - dz, or rD without vertical data."""
    if not has_vertical(tv):
        return rD
    return tv["r0"] - static_deflection(tv, Fz)


def rolling_resistance_torque(tv: TireValues, Fz, Omega, rD, lever, eps: float = EPS_ROLL):
    """My = -fR*max(Fz, 0)*lever*smooth_sign(rD*Omega, eps) [N m]; 0 without ``fR``."""
    if "fR" not in tv.values:
        return 0.0
    fR = _linear_in_load(tv, "fR", Fz)
    return -fR * ca.fmax(Fz, 0.0) * lever * smooth_sign(rD * Omega, eps)


def camber_side_force(tv: TireValues, f, L, Omega, gamma, rD):
    """Chrono 8's camber side force f/3*sy_gamma [N] (module docstring)."""
    vT = smooth_abs(rD * Omega, tv.structure.eps_v) + tv["vN"]
    return f / 3.0 * (-0.5 * L * Omega * ca.sin(gamma) / vT)


def contact_point_offset(tv: TireValues, Fz, gamma):
    """Lateral offset yQ [m] of the static contact point from P, along the track y axis.

    The centroid of the deflected area of a tread of width b at camber
    gamma (:mod:`~tmeasy_sym.road.contact_area`, exact positive part), for
    the equivalent deflection dz = :func:`static_deflection`.
    """
    half = 0.5 * tv["width"]
    D = static_deflection(tv, Fz)
    h = half * ca.sin(gamma)
    ah = ca.fmax(ca.fabs(h), 1e-300)
    trapezoid = -h / (3.0 * ca.fmax(D, 1e-12))
    ratio = ca.fmax(D / ah, 1e-30)
    triangle = -(h / ah) * (1.0 - 2.0 / 3.0 * ca.sqrt(ratio))
    t = ca.if_else(D >= ca.fabs(h), trapezoid, triangle)
    return half * t * ca.cos(gamma)


def overturning_moment(tv: TireValues, Fz, gamma):
    """Mx = max(Fz, 0)*yQ [N m] about the track x axis at P; 0 without vertical data."""
    if not has_vertical(tv):
        return 0.0
    return ca.fmax(Fz, 0.0) * contact_point_offset(tv, Fz, gamma)


def radius_weight(tv: TireValues, Fz):
    """lambda of rD = lambda*r0 + (1 - lambda)*rS at the load Fz [-].

    Constant ``rD_weight`` without ``rD_weight_2``; else linear in Fz between
    the two values (Chrono), and for a rising weight held at its value at
    q* = (1 + w2 - 2*w1)/(2*(w2 - w1)) beyond it, where rD would begin to
    grow with the load (:func:`~tmeasy_sym.params.moment_checks.weight_critical_ratio`).
    """
    w1 = tv["rD_weight"]
    if "rD_weight_2" not in tv.values:
        return w1
    w2 = tv["rD_weight_2"]
    q = ca.fmax(Fz, 0.0) / tv["FzN"]
    q_star = (1.0 + w2 - 2.0 * w1) / (2.0 * ca.fmax(w2 - w1, 1e-12))
    q_eff = ca.if_else(w2 > w1, ca.fmin(q, q_star), q)
    return w1 + (w2 - w1) * (q_eff - 1.0)


def dynamic_radius(tv: TireValues, rS, Fz):
    """rD = lambda(Fz)*r0 + (1 - lambda(Fz))*rS [m] (:func:`radius_weight`)."""
    lam = radius_weight(tv, Fz)
    return lam * tv["r0"] + (1.0 - lam) * rS


def tire_moments(tv: TireValues, vx, vy, Omega, Fz, xe, ye, gamma, rD, Mb_dyn=None) -> dict:
    """Forces, moments and deflection rates of the tire.

    Parameters are those of
    :func:`~tmeasy_sym.model.dynamics.tire_state_derivatives`, the camber
    ``gamma`` [rad] and, under chrono8 only, the lagged bore torque ``Mb_dyn``
    [N m] of Chrono (None: its settled value Mb, no lag).

    Returns
    -------
    dict with the keys of ``tire_state_derivatives`` (``Fy`` now the slip
    force plus the camber side force, ``Fy_slip`` the slip force alone) and
    ``Fy_camber`` [N], ``Mz``, ``Mx``, ``My`` [N m], ``n``, ``L`` [m]; under
    chrono8 also ``Mb`` (the settled bore torque), ``Mb_dyn`` [N m], ``dMb``
    [N m/s] (0 without ``Mb_dyn``), ``sB`` [-] and ``RB`` [m].
    """
    if tv.structure.chrono8:
        return _chrono8_tire_moments(tv, vx, vy, Omega, Fz, xe, ye, gamma, rD, Mb_dyn)
    out = tire_state_derivatives(tv, vx, vy, Omega, Fz, xe, ye, rD)
    _, hy = normalizing_factors_of(tv, load_ratio(tv, Fz))
    L = contact_length(tv, Fz)
    n = pneumatic_trail(tv, hy * out["syN"], Fz)
    Fy_camber = camber_side_force(tv, out["f"], L, Omega, gamma, rD)
    return {
        **out,
        "Fy": out["Fy"] + Fy_camber,
        "Fy_slip": out["Fy"],
        "Fy_camber": Fy_camber,
        "Mz": -n * out["Fy"],
        "Mx": overturning_moment(tv, Fz, gamma),
        "My": rolling_resistance_torque(tv, Fz, Omega, rD, rolling_lever(tv, Fz, rD)),
        "n": n,
        "L": L,
    }


def _chrono8_camber(tv: TireValues, Fz, gamma):
    """(L, limited camber, Mx) of Chrono 8 at the load Fz (0 moments without vertical data)."""
    L = contact_length(tv, Fz)
    g = chrono8.limited_camber(gamma)
    Mx = 0.0
    if has_vertical(tv):
        cz = tangent_stiffness(tv, static_deflection(tv, Fz))
        Mx = chrono8.overturning_moment(cz, tv["width"], g)
    return L, g, Mx


def _chrono8_tire_moments(tv: TireValues, vx, vy, Omega, Fz, xe, ye, gamma, rD, Mb_dyn):
    """:func:`tire_moments` under chrono8 (module docstring)."""
    L, g, Mx = _chrono8_camber(tv, Fz, gamma)
    vT = smooth_abs(rD * Omega, tv.structure.eps_v) + tv["vN"]
    sB, RB = chrono8.camber_bore_slip(L, tv["width"], Omega / vT, g)
    out = tire_state_derivatives(tv, vx, vy, Omega, Fz, xe, ye, rD, sB=sB)
    _, hy = normalizing_factors_of(tv, load_ratio(tv, Fz))
    n = pneumatic_trail(tv, hy * out["syN"], Fz)  # hy*syN = -vy/vta, Chrono's sy
    Mb = RB * out["f"] * sB  # RB*F(s)*sB/s
    dMb = 0.0
    if Mb_dyn is None:
        Mb_dyn = Mb
    else:
        dMb = (Mb - Mb_dyn) * chrono8.bore_lag_gain(rD, vT)
    return {
        **out,
        "Fy_slip": out["Fy"],
        "Fy_camber": 0.0 * out["Fy"],
        "Mz": -n * out["Fy_dyn"] + Mb_dyn,
        "Mx": Mx,
        "My": rolling_resistance_torque(tv, Fz, Omega, rD, rolling_lever(tv, Fz, rD)),
        "n": n,
        "L": L,
        "Mb": Mb,
        "Mb_dyn": Mb_dyn,
        "dMb": dMb,
        "sB": sB,
        "RB": RB,
    }


def steady_moments(
    tv: TireValues, sxN, syN, Fz, gamma, direction: float = 1.0, speed=None
) -> dict:
    """Moments and camber force of a tire rolling steadily at the normalized slips.

    Steady rolling with rD*|Omega| >> vN and >> :data:`EPS_ROLL`, in the
    ``direction`` +1 (forward) or -1 (backward): the deflections carry the
    steady-state forces, the camber slip is -(L/2)*direction*sin(gamma)/rD
    and My = -fR*Fz*rS*direction.  rD is the weighted radius at Fz
    (:func:`dynamic_radius`; r0 without vertical data).  Under chrono8 the
    rolling speed ``speed`` = rD*|Omega| [m/s] may be given: then
    vta = speed + vN (not just rD*|Omega|) and the slip velocities
    -sx*vta, -sy*vta of Chrono's low-speed clamp enter (None: fast rolling,
    no clamp); the paper's convention ignores it.

    Returns
    -------
    dict with ``Fx``, ``Fy`` (slip force; under chrono8 the applied force),
    ``Fy_camber`` [N], ``Mz``, ``Mx``, ``My`` [N m], ``n``, ``L``, ``rD`` [m].
    """
    q = load_ratio(tv, Fz)
    _, hy = normalizing_factors_of(tv, q)
    L = contact_length(tv, Fz)
    rS = tv["r0"] - static_deflection(tv, Fz) if has_vertical(tv) else tv["r0"]
    rD = dynamic_radius(tv, rS, Fz)
    n = pneumatic_trail(tv, hy * syN, Fz)
    My = 0.0
    if "fR" in tv.values:
        My = -_linear_in_load(tv, "fR", Fz) * ca.fmax(Fz, 0.0) * rS * direction
    common = {"My": My, "n": n, "L": L, "rD": rD}
    if tv.structure.chrono8:
        return {**common, **_chrono8_steady(tv, sxN, syN, Fz, gamma, direction, speed, rD, n)}
    _, f = generalized_characteristic(tv, sxN, syN, q)
    Fy = f * syN
    return {
        **common,
        "Fx": f * sxN,
        "Fy": Fy,
        "Fy_camber": f / 3.0 * (-0.5 * L * direction * ca.sin(gamma) / rD),
        "Mz": -n * Fy,
        "Mx": overturning_moment(tv, Fz, gamma),
    }


def _chrono8_steady(tv: TireValues, sxN, syN, Fz, gamma, direction, speed, rD, n) -> dict:
    """Fx, Fy, Fy_camber, Mz, Mx of :func:`steady_moments` under chrono8."""
    L, g, Mx = _chrono8_camber(tv, Fz, gamma)
    ratio = 1.0 if speed is None else speed / (speed + tv["vN"])  # rD*|Omega|/vta
    sB, RB = chrono8.camber_bore_slip(L, tv["width"], direction * ratio / rD, g)
    q = load_ratio(tv, Fz)
    s = smooth_radius(sxN * sxN + syN * syN + sB * sB, tv.structure.eps_s)
    _, f = generalized_characteristic(tv, sxN, syN, q, s=s)
    Fx, Fy = f * sxN, f * syN
    Mz = -n * Fy + RB * f * sB
    if speed is not None:
        hx, hy = normalizing_factors_of(tv, q)
        vT = speed + tv["vN"]
        Fx_max, Fy_max = chrono8.clamp_limits(tv)
        Fx = chrono8.low_speed_force(tv, Fx, -sxN * hx * vT, Fx_max)
        Fy = chrono8.low_speed_force(tv, Fy, -syN * hy * vT, Fy_max)
    return {"Fx": Fx, "Fy": Fy, "Fy_camber": 0.0 * Fy, "Mz": Mz, "Mx": Mx}
