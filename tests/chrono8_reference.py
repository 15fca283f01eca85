"""An independent plain-float transcription of Project Chrono 8's TMeasy tire, for the tests.

Written from reading ``ChTMeasyTire`` (``src/chrono_vehicle/wheeled_vehicle/
tire/ChTMeasyTire.cpp`` and ``.h`` of projectchrono/chrono before the 2023
rewrite, i.e. release 8.0.0 of 2022-12-21; BSD-3 licence), in our own words
and not from the package: ``math`` on floats, the exact ``|x|`` and norms, and
a tire read only through its public fields (the characteristic pairs at FzN
and 2*FzN, cx, cy, dx, dy, mu0, mu and vN, which plays Chrono's ``m_vnum``;
for the moments also r0, width, cz1, cz2, Fz_cap, the trail and radius-weight
pairs).
Nothing here imports ``tmeasy_sym``.

Chrono's per-step order, as far as the forces are concerned:

1. kinematics: vta = R_eff*|omega| + vnum, vsx = vx - omega*R_eff, vsy = vy,
   sx = -vsx/vta, sy = -vsy/vta (the *physical* slips with the fictitious
   velocity added before any normalization);
2. characteristic at the load Fz = min(Fn, pn_max): dF0 by the quadratic
   law (not scaled by friction), FM, FS by the quadratic law and sM, sS by
   the linear law, the last four times muscale = mu/mu0;
3. hx, hy from these values (no repair yet), sxn = sx/hx, syn = sy/hy;
4. the combined characteristic in the direction of (sxn, syn), cos = sin =
   sqrt(2)/2 at the origin; with the camber bore slip sb the generalized slip
   is sg = hypot(|(sxn, syn)|, sb);
5. ``tmxy_combined``: dF0 raised to max(dF0, 2*FM/sM) of the *combined*
   values, two parabolas between sM and sS (a cubic where they do not meet
   before sS), F = FS beyond sS;
6. the deflections (relaxation on, Chrono's default) with vtxs = vta*hx,
   vtys = vta*hy and fos = F(sg)/sg::

       dxe/dt = (-vtxs*cx*xe - fos*vsx)/(vtxs*dx + fos)   (ye likewise)
       Fx = cx*xe + dx*dxe/dt,   Fy = cy*ye + dy*dye/dt.

7. the applied force (``Fx_res``): below |vsx| = 1 m/s a copy of Fx clamped
   to +-muscale*FxM(2*FzN), blended into Fx by ChSineStep(|vsx|; 1 -> 1,
   1.5 -> 0) (lateral likewise with FyM(2*FzN) and |vsy|); the camber side
   force fy_c is added only to the unrelaxed force, which is not applied;
8. the moments (``applied``): camber clamped to +-5 deg; Mz = -plen*levN*Fy_dyn
   + Mb_dyn, the bore torque Mb = rb*F(sg)*sb/sg followed by Mb_dyn with a
   first-order lag; Mx = -cz*b^2*gamma/12 with the tangent stiffness
   cz = 1000*(a1 + 2*a2*depth) of Chrono's spring Fn = cz*depth (a1, a2 in kN).

What this file does *not* follow, on purpose (docs/model/chrono.md):
Chrono's ``tmxy_combined`` returns fos = 0 at exactly sg = 0, where the
limit is dF0 (we use the limit); Chrono integrates the deflections and the
bore torque with its own semi-implicit Euler step (here: their continuous-time
rates, so the clamp acts on cx*xe + dx*dxe/dt); it clamps the road's mu to
[0.1, 1].  Those are time-stepping and safety details, not equations.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

SQRT1_2 = math.sqrt(2.0) / 2.0


# -- load and friction --------------------------------------------------------
def interp_linear(Fz: float, FzN: float, w1: float, w2: float) -> float:
    """Chrono's ``InterpL``: w1 + (w2 - w1)*(Fz/FzN - 1)."""
    return w1 + (w2 - w1) * (Fz / FzN - 1.0)


def interp_quadratic(Fz: float, FzN: float, w1: float, w2: float) -> float:
    """Chrono's ``InterpQ``: (Fz/FzN)*(2*w1 - w2/2 - (w1 - w2/2)*Fz/FzN)."""
    q = Fz / FzN
    return q * (2.0 * w1 - 0.5 * w2 - (w1 - 0.5 * w2) * q)


def capped_load(Fz: float, Fz_cap: float | None = None) -> float:
    """The load the characteristic sees: min(Fz, pn_max), never negative."""
    Fz = max(Fz, 0.0)
    return Fz if Fz_cap is None else min(Fz, Fz_cap)


def axis_values(tire, axis: str, Fz: float) -> tuple[float, float, float, float, float]:
    """(dF0, FM, sM, FS, sS) of one axis at load Fz, muscale applied, no repair."""
    if axis == "y" and getattr(tire, "dFy0", None) is None:
        axis = "x"
    names = [n.replace("?", axis) for n in ("dF?0", "F?M", "s?M", "F?S", "s?S")]
    first = [float(getattr(tire, n)) for n in names]
    if getattr(tire, "dFx0_2", None) is None:  # no load dependence: the values as they are
        values = first
    else:
        second = [float(getattr(tire, n + "_2")) for n in names]
        laws = (interp_quadratic, interp_quadratic, interp_linear, interp_quadratic, interp_linear)
        values = [law(Fz, tire.FzN, a, b) for law, a, b in zip(laws, first, second, strict=True)]
    k = tire.mu / tire.mu0  # Chrono's muscale; dF0 "does not vary with road friction"
    dF0, FM, sM, FS, sS = values
    return dF0, k * FM, k * sM, k * FS, k * sS


def normalizing_factors(tire, Fz: float) -> tuple[float, float]:
    """hx, hy from the unrepaired values at load Fz; (1, 1) without lateral data."""
    if getattr(tire, "dFy0", None) is None:
        return 1.0, 1.0
    dFx0, FxM, sxM, _, _ = axis_values(tire, "x", Fz)
    dFy0, FyM, syM, _, _ = axis_values(tire, "y", Fz)
    rx, ry = FxM / dFx0, FyM / dFy0
    return sxM / (sxM + syM) + rx / (rx + ry), syM / (sxM + syM) + ry / (rx + ry)


# -- the combined characteristic ----------------------------------------------
def tmxy_combined(s: float, dF0, sM, FM, sS, FS) -> tuple[float, float]:
    """(F, F/s) of Chrono's combined characteristic at s >= 0, with its dF0 repair.

    At s = 0 the limit F/s = dF0 is returned (Chrono returns 0 there).
    """
    dF0 = max(2.0 * FM / sM, dF0)
    if s > sS:
        return FS, FS / s
    if s < sM:
        p = dF0 * sM / FM - 2.0
        sn = s / sM
        den = 1.0 + (sn + p) * sn
        return dF0 * sM * sn / den, dF0 / den
    a = (FM / sM) ** 2 / (dF0 * sM)
    s_star = sM + (FM - FS) / (a * (sS - sM))
    if s_star <= sS:
        if s <= s_star:
            F = FM - a * (s - sM) ** 2
        else:
            b = a * (s_star - sM) / (sS - s_star)
            F = FS + b * (sS - s) ** 2
    else:
        t = (s - sM) / (sS - sM)
        F = FM - (FM - FS) * t * t * (3.0 - 2.0 * t)
    return F, F / s


@dataclass(frozen=True, slots=True, kw_only=True)
class Combined:
    """The combined characteristic at one slip: slips, factors, F and F/s."""

    sxn: float
    syn: float
    sg: float
    hx: float
    hy: float
    F: float
    fos: float


def combined(tire, sx: float, sy: float, Fz: float, *, sb: float = 0.0, Fz_cap=None) -> Combined:
    """Steps 2-5 of the module docstring at the physical slips sx, sy and load Fz."""
    Fz = capped_load(Fz, Fz_cap)
    hx, hy = normalizing_factors(tire, Fz)
    sxn, syn = sx / hx, sy / hy
    sc = math.hypot(sxn, syn)
    c, s = (sxn / sc, syn / sc) if sc > 0 else (SQRT1_2, SQRT1_2)
    dFx0, FxM, sxM, FxS, sxS = axis_values(tire, "x", Fz)
    dFy0, FyM, syM, FyS, syS = axis_values(tire, "y", Fz)
    df0 = math.hypot(dFx0 * c * hx, dFy0 * s * hy)
    fm = math.hypot(FxM * c, FyM * s)
    sm = math.hypot(sxM * c / hx, syM * s / hy)
    fs = math.hypot(FxS * c, FyS * s)
    ss = math.hypot(sxS * c / hx, syS * s / hy)
    sg = math.hypot(sc, sb)
    F, fos = tmxy_combined(sg, df0, sm, fm, ss, fs)
    return Combined(sxn=sxn, syn=syn, sg=sg, hx=hx, hy=hy, F=F, fos=fos)


def steady_forces(tire, sx: float, sy: float, Fz: float, **kw) -> tuple[float, float]:
    """The steady state of Chrono's relaxed forces: Fx = fos*sxn, Fy = fos*syn [N].

    With dxe/dt = 0, cx*xe = -fos*vsx/vtxs = fos*sx/hx (step 6).
    """
    c = combined(tire, sx, sy, Fz, **kw)
    return c.fos * c.sxn, c.fos * c.syn


def unrelaxed_forces(tire, sx: float, sy: float, Fz: float, **kw) -> tuple[float, float]:
    """Chrono's force without relaxation: F*sx/sg, F*sy/sg (the slips *not* normalized).

    Chrono computes it in every step and applies it only with relaxation off;
    it is hx (hy) times :func:`steady_forces`.
    """
    c = combined(tire, sx, sy, Fz, **kw)
    if c.sg == 0.0:
        return 0.0, 0.0
    return c.F * sx / c.sg, c.F * sy / c.sg


# -- the deflection dynamics --------------------------------------------------
@dataclass(frozen=True, slots=True, kw_only=True)
class Rates:
    """Chrono's tire at one state: slips, transport velocities, rates and forces."""

    sx: float
    sy: float
    vtxs: float
    vtys: float
    fos: float
    dxe: float
    dye: float
    Fx: float
    Fy: float


def tire_rates(tire, vx, vy, Omega, Fz, xe, ye, rD, *, sb: float = 0.0, **kw) -> Rates:
    """Steps 1, 6 and 7 of the module docstring (rD is Chrono's R_eff) [SI units].

    ``Fx``, ``Fy`` are the applied forces (step 7: the low-speed clamp
    included); ``sb`` is the camber bore slip of the generalized slip.
    """
    vta = rD * abs(Omega) + tire.vN
    vsx, vsy = vx - Omega * rD, vy
    sx, sy = -vsx / vta, -vsy / vta
    c = combined(tire, sx, sy, Fz, sb=sb, **kw)
    vtxs, vtys = vta * c.hx, vta * c.hy
    cy = tire.cy if tire.cy is not None else tire.cx
    dy = tire.dy if tire.dy is not None else tire.dx
    dxe = (-vtxs * tire.cx * xe - c.fos * vsx) / (vtxs * tire.dx + c.fos)
    dye = (-vtys * cy * ye - c.fos * vsy) / (vtys * dy + c.fos)
    Fx_dyn, Fy_dyn = tire.cx * xe + tire.dx * dxe, cy * ye + dy * dye
    Fx_max, Fy_max = struct_limits(tire)
    return Rates(
        sx=sx,
        sy=sy,
        vtxs=vtxs,
        vtys=vtys,
        fos=c.fos,
        dxe=dxe,
        dye=dye,
        Fx=low_speed_force(Fx_dyn, vsx, Fx_max),
        Fy=low_speed_force(Fy_dyn, vsy, Fy_max),
    )


def struct_limits(tire) -> tuple[float, float]:
    """Chrono's Fx_struct_max, Fy_struct_max: muscale times FxM, FyM of the data at 2*FzN [N]."""
    k = tire.mu / tire.mu0
    FxM2 = tire.FxM_2 if tire.FxM_2 is not None else tire.FxM
    if getattr(tire, "FyM", None) is None:
        return k * FxM2, k * FxM2
    FyM2 = tire.FyM_2 if tire.FyM_2 is not None else tire.FyM
    return k * FxM2, k * FyM2


def low_speed_force(F_dyn: float, vs: float, F_max: float) -> float:
    """Chrono's applied force w*clamp(F_dyn, +-F_max) + (1 - w)*F_dyn [N].

    w = ChSineStep(|vs|; 1 -> 1, 1.5 -> 0) of the slip velocity vs [m/s].
    """
    w = sine_step(abs(vs), 1.0, 1.0, 1.5, 0.0)
    return w * min(max(F_dyn, -F_max), F_max) + (1.0 - w) * F_dyn


def quarter_car_ode(tire, car, state, TD, TB, alpha) -> list[float]:
    """d/dt (x, v, Omega, xe) of the paper's quarter car on Chrono's tire (rD = rS = r)."""
    _, v, Omega, xe = state
    Fz = car.m * car.g * math.cos(alpha)
    rates = tire_rates(tire, v, 0.0, Omega, Fz, xe, 0.0, car.r)
    return [
        v,
        (rates.Fx - car.m * car.g * math.sin(alpha)) / car.m,
        (TD + TB - car.r * rates.Fx) / car.Theta,
        rates.dxe,
    ]


# -- trail, radius, moments (Chrono 8's formulas, for the moment work) ---------
def sine_step(x: float, x1: float, y1: float, x2: float, y2: float) -> float:
    """Chrono's ``ChSineStep``: y1 below x1, y2 above x2, a sine-corrected ramp between."""
    if x <= x1:
        return y1
    if x >= x2:
        return y2
    u = (x - x1) / (x2 - x1)
    return y1 + (y2 - y1) * (u - math.sin(2.0 * math.pi * u) / (2.0 * math.pi))


def normalized_trail(sy: float, nL0: float, sy0: float, syE: float) -> float:
    """Chrono's ``tmy_tireoff``: n/L at the *physical* lateral slip sy.

    sy0 and syE are those of the data times muscale (nL0 is not scaled);
    syE is raised to sy0 where smaller.
    """
    a = abs(sy)
    syE = max(syE, sy0)
    if a >= syE:
        return 0.0
    w = sy0 / syE
    if a <= sy0:
        u = a / sy0
        return (1.0 - w) * nL0 * (1.0 - u) + w * nL0 * (1.0 - (3.0 - 2.0 * u) * u * u)
    u = (syE - a) / (syE - sy0)
    return -nL0 * (1.0 - w) * (a - sy0) / sy0 * u * u


def trail_parameters(Fz: float, FzN: float, nL0, sy0, syE, muscale: float = 1.0):
    """(nL0, sy0, syE) at the capped load Fz from their pairs at (FzN, 2*FzN).

    All three are linear in the load (``InterpL``); the two slips are
    multiplied by muscale = mu/mu0, the normalized trail nL0 is not.
    """
    return (
        interp_linear(Fz, FzN, *nL0),
        muscale * interp_linear(Fz, FzN, *sy0),
        muscale * interp_linear(Fz, FzN, *syE),
    )


def aligning_torque(Fy: float, sy: float, depth: float, r0: float, trail) -> float:
    """Mz of the trail: -L*(n/L)*Fy with the patch length L = 2*sqrt(r0*depth) [N m].

    Chrono takes the *physical* lateral slip sy = -vy/vta and, with
    relaxation on, the dynamic lateral force Fy_dyn.
    """
    return -2.0 * math.sqrt(r0 * depth) * normalized_trail(sy, *trail) * Fy


def radius_weight(Fn: float, FzN: float, w1: float, w2: float) -> float:
    """Chrono's load-dependent weight lambda of R_eff = lambda*r0 + (1 - lambda)*(r0 - depth).

    Linear in the (uncapped) normal force Fn up to Fcrit = FzN*(w2 - 2*w1 + 1)/(2*(w2 - w1)),
    constant above it (where lambda*... stops the rolling radius from growing).
    """
    if w2 == w1:
        return w1
    Fcrit = FzN * (w2 - 2.0 * w1 + 1.0) / (2.0 * (w2 - w1))
    return interp_linear(min(Fn, Fcrit), FzN, w1, w2)


def rolling_radius(Fn: float, depth: float, r0: float, FzN: float, w1: float, w2: float) -> float:
    """Chrono's R_eff at normal force Fn and deflection depth [m]."""
    lam = radius_weight(Fn, FzN, w1, w2)
    return lam * r0 + (1.0 - lam) * (r0 - depth)


def rolling_resistance(
    Fn: float, Omega: float, vta: float, depth: float, r0: float, coefficient: float
) -> float:
    """Chrono's My = -sinestep(vta; 0.125 -> 0, 0.5 -> 1)*c_rr*Fn*(r0 - depth)*sign(Omega).

    Fn is the (uncapped) normal force; c_rr = ``interp_linear`` of the
    "Rolling Resistance Coefficients" pair at the capped load.
    """
    sign = (Omega > 0) - (Omega < 0)
    return -sine_step(vta, 0.125, 0.0, 0.5, 1.0) * coefficient * Fn * (r0 - depth) * sign


def camber_terms(
    Omega: float, gamma: float, vta: float, depth: float, r0: float, width: float
) -> tuple[float, float, float]:
    """(rb, sb, sy_c): bore radius [m], camber bore slip and camber slip [-] of Chrono.

    rb = (2/3)*(L/2 + b/2)/2, sb = -rb*Omega*sin(gamma)/vta and
    sy_c = -(L/2)*Omega*sin(gamma)/vta with L = 2*sqrt(r0*depth); the camber
    side force is fos/3*sy_c and the bore torque rb*F*sb/sg.
    """
    L = 2.0 * math.sqrt(r0 * depth)
    rb = 2.0 / 3.0 * 0.5 * (0.5 * L + 0.5 * width)
    sb = -rb * Omega * math.sin(gamma) / vta
    return rb, sb, -0.5 * L * Omega * math.sin(gamma) / vta


def bore_torque(F: float, sb: float, sg: float, rb: float) -> float:
    """Chrono's steady bore torque rb*F*sb/sg (0 at sg = 0), F = F(sg) of ``combined`` [N m].

    Mz = -L*(n/L)*Fy_dyn + Mb_dyn, where Mb_dyn follows it with the lag of
    :func:`bore_lag_gain`: dMb_dyn/dt = (Mb - Mb_dyn)*gain.
    """
    return rb * F * sb / sg if sg > 0.0 else 0.0


def bore_lag_gain(vta: float, rD: float) -> float:
    """1/tau of Chrono's first-order lag of the bore torque, tau = clamp(0.66*2*pi*rD/vta)."""
    tau = min(max(0.66 * 2.0 * math.pi * rD / vta, 1.0e-4), 0.25)
    return 1.0 / tau


# -- camber, vertical spring, the applied moments (Chrono 8's Advance) ---------
GAMMA_LIMIT = math.radians(5.0)  # Chrono's m_gamma_limit = 5 [deg]


def spring_coefficients(tire) -> tuple[float, float]:
    """Chrono's m_a1 [kN/m], m_a2 [kN/m^2] from the tangent stiffness pair (cz1, cz2) [N/m].

    a1 = sqrt(2*cz1^2 - cz2^2), a2 = (cz2^2 - cz1^2)/(4*pn), all in kN.
    """
    c1, c2, pn = tire.cz1 / 1000.0, tire.cz2 / 1000.0, tire.FzN / 1000.0
    return math.sqrt(2.0 * c1 * c1 - c2 * c2), (c2 * c2 - c1 * c1) / (4.0 * pn)


def vertical_stiffness(tire, depth: float) -> float:
    """Chrono's ``UpdateVerticalStiffness``: cz = 1000*(a1 + 2*a2*depth) [N/m]."""
    a1, a2 = spring_coefficients(tire)
    return 1000.0 * (a1 + 2.0 * a2 * depth)


def spring_force(tire, depth: float) -> float:
    """Chrono's ``GetNormalStiffnessForce``: cz(depth)*depth [N] (no damping)."""
    return vertical_stiffness(tire, depth) * depth


def depth_at(tire, Fn: float) -> float:
    """The depth with spring_force = Fn, by bisection (so as not to share a closed form) [m].

    Remembered per (cz1, cz2, FzN, Fn), the values it depends on: a grid of states at
    a few loads asks for the same depths (the 200 bisection steps were half the time
    of the camber grid's reference).
    """
    return _depth(tire.cz1, tire.cz2, tire.FzN, Fn)


@functools.lru_cache(maxsize=4096)
def _depth(cz1: float, cz2: float, FzN: float, Fn: float) -> float:
    tire = _Spring(cz1=cz1, cz2=cz2, FzN=FzN)
    lo, hi = 0.0, 1.0
    while spring_force(tire, hi) < Fn:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if spring_force(tire, mid) < Fn:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-17 * hi:
            break
    # one Newton step from the bracket for the last bits
    d = 0.5 * (lo + hi)
    a1, a2 = spring_coefficients(tire)
    return d - (spring_force(tire, d) - Fn) / (1000.0 * (a1 + 4.0 * a2 * d))


@dataclass(frozen=True, slots=True, kw_only=True)
class _Spring:
    """The values of a tire the vertical spring uses."""

    cz1: float
    cz2: float
    FzN: float


@dataclass(frozen=True, slots=True, kw_only=True)
class Applied:
    """What Chrono 8 applies at one state: forces [N], moments [N m] and the lag's rate."""

    Fx: float
    Fy: float
    Mz: float
    Mx: float
    dxe: float
    dye: float
    dMb: float
    Mb: float
    sb: float
    Fx_dyn: float
    Fy_dyn: float


def applied(tire, vx, vy, Omega, Fn, xe, ye, Mb_dyn, gamma, rD, *, depth=None) -> Applied:
    """Chrono 8's relaxed Advance at one state (steps 1-8 of the module docstring).

    ``Fn`` is the normal force (the characteristic sees min(Fn, pn_max)),
    ``depth`` the penetration (default: Chrono's spring at Fn), rD its R_eff,
    ``Mb_dyn`` the lagged bore torque, gamma the camber [rad] before the limit.
    """
    if depth is None:
        depth = depth_at(tire, Fn)
    g = min(max(gamma, -GAMMA_LIMIT), GAMMA_LIMIT)
    vta = rD * abs(Omega) + tire.vN
    vsx, vsy = vx - Omega * rD, vy
    sx, sy = -vsx / vta, -vsy / vta
    Fz = capped_load(Fn, tire.Fz_cap)
    plen = 2.0 * math.sqrt(tire.r0 * depth)
    rb = 2.0 / 3.0 * 0.5 * (0.5 * plen + 0.5 * tire.width)
    sb = -rb * Omega * math.sin(g) / vta
    c = combined(tire, sx, sy, Fz, sb=sb)
    F = c.fos * c.sg  # F(sg)
    rates = tire_rates(tire, vx, vy, Omega, Fz, xe, ye, rD, sb=sb)
    cy = tire.cy if tire.cy is not None else tire.cx
    dy = tire.dy if tire.dy is not None else tire.dx
    Fy_dyn = cy * ye + dy * rates.dye
    Fx_dyn = tire.cx * xe + tire.dx * rates.dxe
    trail = trail_parameters(
        Fz, tire.FzN, (tire.nL0, tire.nL0_2), (tire.sy0, tire.sy0_2), (tire.syE, tire.syE_2),
        muscale=tire.mu / tire.mu0,
    )  # fmt: skip
    Mb = bore_torque(F, sb, c.sg, rb)
    Mz = -plen * normalized_trail(sy, *trail) * Fy_dyn + Mb_dyn
    Mx = -(tire.width**2) * vertical_stiffness(tire, depth) / 12.0 * g
    return Applied(
        Fx=rates.Fx,
        Fy=rates.Fy,
        Mz=Mz,
        Mx=Mx,
        dxe=rates.dxe,
        dye=rates.dye,
        dMb=(Mb - Mb_dyn) * bore_lag_gain(vta, rD),
        Mb=Mb,
        sb=sb,
        Fx_dyn=Fx_dyn,
        Fy_dyn=Fy_dyn,
    )


def steady_applied(tire, sx, sy, Fn, gamma, speed, direction=1.0) -> Applied:
    """Chrono 8's applied forces and moments once the deflections and Mb_dyn have settled.

    Rolling at rD*|Omega| = ``speed`` [m/s] in ``direction`` (+1 forward)
    with the physical slips sx, sy: vsx = -sx*vta, vsy = -sy*vta.  The settled
    xe, ye solve dxe/dt = dye/dt = 0 (step 6) and Mb_dyn = Mb.
    """
    depth = depth_at(tire, Fn)
    rD = rolling_radius(Fn, depth, tire.r0, tire.FzN, tire.rD_weight, tire.rD_weight_2)
    Omega = direction * speed / rD
    vta = speed + tire.vN
    vsx, vsy = -sx * vta, -sy * vta
    vx = vsx + Omega * rD
    first = applied(tire, vx, vsy, Omega, Fn, 0.0, 0.0, 0.0, gamma, rD, depth=depth)
    # with xe = 0 the rate is -fos*vsx/(vtxs*dx + fos); the settled xe = -fos*vsx/(vtxs*cx)
    Fz = capped_load(Fn, tire.Fz_cap)
    c = combined(tire, sx, sy, Fz, sb=first.sb)
    hx, hy = c.hx, c.hy
    cy = tire.cy if tire.cy is not None else tire.cx
    xe = -c.fos * vsx / (vta * hx * tire.cx)
    ye = -c.fos * vsy / (vta * hy * cy)
    return applied(tire, vx, vsy, Omega, Fn, xe, ye, first.Mb, gamma, rD, depth=depth)
