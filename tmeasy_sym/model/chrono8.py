"""The parts of Project Chrono 8's ``ChTMeasyTire`` that only ``convention="chrono8"`` has.

docs/model/chrono.md.  Read from Chrono 8.0.0's ``ChTMeasyTire::Advance`` (relaxed
branch, its default) and written in our words; every function works alike on
floats, SX and MX:

- **Camber limit**: the camber of the moments and of the bore slip is clamped
  to +-5 deg (Chrono's ``m_gamma_limit``; the clamp has kinks at the limits).
- **Camber bore slip**: sB = -RB*Omega*sin(gamma)/vta with the bore radius
  RB = (L + b)/6 (b the tire width) and vta = rD*|Omega| + vN; it joins the
  normalized slips in the generalized slip sqrt(sxN^2 + syN^2 + sB^2), so a
  cambered tire has a smaller F/s and smaller Fx, Fy.
- **Bore torque**: Mb = RB*f*sB (f = F(s)/s), reached by Chrono's Mb_dyn
  with dMb_dyn/dt = (Mb - Mb_dyn)/tau, tau = clamp(0.66*2*pi*rD/vta, 1e-4, 0.25) s.
- **Overturning moment**: Mx = -cz*b^2*gamma/12 with the tangent stiffness
  cz = a1 + 2*a2*dz of the vertical spring at the deflection dz.
- **Low-speed clamp** of the applied force: a copy of the deflection force
  clamped to +-(mu/mu0)*FxM(2*FzN) (lateral: FyM(2*FzN)) is blended in with
  the weight w = sinestep(|vs|; 1 m/s -> 1, 1.5 m/s -> 0) of the slip
  velocity vs of the axis: F_applied = w*clamp(F) + (1 - w)*F.  Chrono's
  sine step y1 + (y2 - y1)*(u - sin(2*pi*u)/(2*pi)) is C2 already; the clamp
  is smoothed (:func:`smooth_clamp`) over +-eps_s*Fmax around each limit,
  where it differs from the exact clamp by at most 3/16*eps_s*Fmax
  (:data:`CLAMP_MAX_ERROR`; 0.24 N for hmmwv at the default eps_s = 1e-4) and
  nowhere else; eps_s = 0 gives the exact clamp.
"""

from __future__ import annotations

import math

import casadi as ca

from ..params.layout import TireValues

#: Chrono's camber limit m_gamma_limit [rad] (5 deg).
GAMMA_LIMIT = math.radians(5.0)

#: Slip velocity [m/s] below which the clamped force is applied alone ...
CLAMP_FULL_BELOW = 1.0
#: ... and above which the clamp is blended out (Chrono's ChSineStep bounds).
CLAMP_NONE_ABOVE = 1.5

#: max |smooth_clamp - clamp| per unit of the smoothing width d (at |F| = Fmax).
CLAMP_MAX_ERROR = 3.0 / 16.0

#: Chrono's relaxation length of the bore torque per rolling radius, 0.66*2*pi [-].
BORE_RELAXATION = 0.66 * 2.0 * math.pi
#: Chrono's bounds of the bore torque's time constant [s].
BORE_TAU_MIN, BORE_TAU_MAX = 1.0e-4, 0.25


def limited_camber(gamma):
    """The camber Chrono uses: gamma clamped to +-:data:`GAMMA_LIMIT` [rad]."""
    return ca.fmin(ca.fmax(gamma, -GAMMA_LIMIT), GAMMA_LIMIT)


def sine_step(x, x1, y1, x2, y2):
    """Chrono's ``ChSineStep``: y1 for x <= x1, y2 for x >= x2, C2 in between."""
    u = ca.fmin(ca.fmax((x - x1) / (x2 - x1), 0.0), 1.0)
    return y1 + (y2 - y1) * (u - ca.sin(2.0 * math.pi * u) / (2.0 * math.pi))


def smooth_ramp(x, d):
    """C2 max(x, 0): 0 below -d, x above d, 2d*(u^3 - u^4/2) between (u = (x + d)/(2d)).

    It exceeds max(x, 0) by at most 3d/16 (at x = 0); d > 0.
    """
    u = ca.fmin(ca.fmax((x + d) / (2.0 * d), 0.0), 1.0)
    return ca.if_else(x >= d, x, 2.0 * d * u**3 * (1.0 - 0.5 * u))


def smooth_clamp(F, F_max, relative_width: float):
    """clamp(F, -F_max, F_max), smoothed over +-relative_width*F_max at each limit.

    ``relative_width = 0`` gives the exact clamp (module docstring).
    """
    if relative_width == 0:
        return ca.fmin(ca.fmax(F, -F_max), F_max)
    d = relative_width * F_max
    return F - smooth_ramp(F - F_max, d) + smooth_ramp(-F - F_max, d)


def clamp_limits(tv: TireValues):
    """Chrono's Fx_struct_max, Fy_struct_max: (mu/mu0) times FxM, FyM at 2*FzN [N].

    Without the twin at 2*FzN the single value (the set has no load
    dependence); without lateral data the longitudinal one.
    """
    k = tv["mu"] / tv["mu0"]

    def at_2FzN(name):
        return tv[name + "_2"] if name + "_2" in tv.values else tv[name]

    FxM2 = at_2FzN("FxM")
    FyM2 = at_2FzN("FyM") if "FyM" in tv.values else FxM2
    return k * FxM2, k * FyM2


def low_speed_force(tv: TireValues, F, slip_velocity, F_max):
    """Chrono's applied force w*clamp(F) + (1 - w)*F at the axis' slip velocity [N]."""
    w = sine_step(ca.fabs(slip_velocity), CLAMP_FULL_BELOW, 1.0, CLAMP_NONE_ABOVE, 0.0)
    clamped = smooth_clamp(F, F_max, tv.structure.eps_s)
    return w * clamped + (1.0 - w) * F


def camber_bore_slip(L, width, Omega_over_vT, gamma):
    """sB = -RB*Omega*sin(gamma)/vta [-] and RB = (L + b)/6 [m] (gamma already limited)."""
    RB = (L + width) / 6.0
    return -RB * Omega_over_vT * ca.sin(gamma), RB


def bore_lag_gain(rD, vT):
    """1/tau of Chrono's bore torque lag [1/s], tau = clamp(0.66*2*pi*rD/vta, 1e-4, 0.25)."""
    tau = ca.fmin(ca.fmax(BORE_RELAXATION * rD / vT, BORE_TAU_MIN), BORE_TAU_MAX)
    return 1.0 / tau


def overturning_moment(tangent_stiffness, width, gamma):
    """Chrono's Mx = -cz*b^2*gamma/12 [N m] (gamma already limited, cz [N/m], b [m])."""
    return -tangent_stiffness * width * width / 12.0 * gamma
