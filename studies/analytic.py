"""Closed-form predictions the sweeps are compared with.

For the paper's kind of tire (no load dependence, no lateral data, so
hx = 1) held by a locked wheel (Omega -> 0, so vTx = vN):

- Creep balance.  Steady creep has dv/dt = dxe/dt = 0, so the tire carries
  the downhill force W = m*g*sin(alpha) = Fx = f(s)*s with s = |v|/vN.  On
  the first segment of the characteristic, with sigma = s/sM and
  k = dF0*sM/FM, F(s) = dF0*s/(1 + sigma*(sigma + k - 2)) = W is the quadratic

      W*sigma^2 + (W*(k - 2) - dF0*sM)*sigma + W = 0,

  whose smaller root gives the creep slip s* and the creep velocity vN*s*.
  s* does not depend on vN or cx: the creep velocity is proportional to vN.
- Stand-still time constant (paper eq. 25): Tx = dx/cx + dF0/(vN*cx).
- Hold oscillation.  Linearized about the creep state, the tire is a
  Kelvin-Voigt element (cx, dx) in series with the slip damper of the patch:
  vN*Fx = -F'(s*)*v - f(s*)*dxe/dt (tangent F' for the car's velocity, secant
  f = F/s for the deflection rate).  With a = F'(s*)/vN and b = f(s*)/vN the
  car's mode solves m*(dx + b)*lambda^2 + (m*cx + a*dx)*lambda + a*cx = 0;
  its decay rate is 1/(2*Tx*) + a*dx/(2*m*(dx + b)), where
  Tx* = (dx + b)/cx is Tx with f(s*) in place of dF0.  (The wheel's mode,
  -dN/Theta, decouples.)  A sticking patch (b, a -> infinity with dx = 0)
  gives sqrt(cx/m)/(2*pi), the paper's 3.4 Hz.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.parameters import QuarterCarParameters, TireParameters


@dataclass(frozen=True, slots=True, kw_only=True)
class HoldPrediction:
    """Closed-form creep and hold oscillation of the held car.

    Attributes
    ----------
    creep_slip : float
        s* [-].
    creep_velocity_mm_s : float
        vN*s*, downhill [mm/s].
    standstill_time_constant_s : float
        Tx = dx/cx + dF0/(vN*cx) [s] (eq. 25).
    frequency_hz : float
        Damped frequency of the hold oscillation [Hz].
    decay_rate_1_s : float
        -Re(lambda) [1/s].
    damping_ratio : float
        -Re(lambda)/|lambda| [-].
    sticking_frequency_hz : float
        sqrt(cx/m)/(2*pi) [Hz].
    """

    creep_slip: float
    creep_velocity_mm_s: float
    standstill_time_constant_s: float
    frequency_hz: float
    decay_rate_1_s: float
    damping_ratio: float
    sticking_frequency_hz: float


def creep_slip(dF0: float, FM: float, sM: float, W: float) -> float:
    """Slip s* [-] where the first segment of F(s) carries the force W [N].

    Raises
    ------
    ParameterError
        W is not in (0, FM): no creep on the first segment.
    """
    if not 0 < W < FM:
        raise ParameterError("downhill force", W, f"must lie in (0, FM = {FM:g}) N for creep")
    k = dF0 * sM / FM
    b = W * (k - 2.0) - dF0 * sM
    # The smaller root as c/q (no cancellation for small W): sigma*sigma' = 1.
    sigma = 2.0 * W / (-b + math.sqrt(b * b - 4.0 * W * W))
    return sigma * sM


def _segment1(s: float, dF0: float, FM: float, sM: float) -> tuple[float, float]:
    """Secant f = F/s and tangent F' of the first segment at s [N]."""
    sigma = s / sM
    D = 1.0 + sigma * (sigma + dF0 * sM / FM - 2.0)
    return dF0 / D, dF0 * (1.0 - sigma * sigma) / (D * D)


def hold_prediction(
    tire: TireParameters, car: QuarterCarParameters, *, alpha_deg: float
) -> HoldPrediction:
    """The closed forms of the module docstring for ``tire`` and ``car`` on the slope.

    Raises
    ------
    ParameterError
        The tire is load dependent or has lateral data (hx = 1 is assumed).
    """
    if tire.load_dependent or tire.has_axis("y"):
        raise ParameterError(
            "tire", tire.name, "closed forms assume no load dependence and no lateral data"
        )
    W = car.m * car.g * math.sin(math.radians(alpha_deg))
    s = creep_slip(tire.dFx0, tire.FxM, tire.sxM, W)
    f, slope = _segment1(s, tire.dFx0, tire.FxM, tire.sxM)
    a, b = slope / tire.vN, f / tire.vN
    c2, c1, c0 = car.m * (tire.dx + b), car.m * tire.cx + a * tire.dx, a * tire.cx
    decay = c1 / (2.0 * c2)
    omega2 = c0 / c2 - decay**2
    omega = math.sqrt(omega2) if omega2 > 0 else 0.0
    return HoldPrediction(
        creep_slip=s,
        creep_velocity_mm_s=tire.vN * s * 1e3,
        standstill_time_constant_s=tire.dx / tire.cx + tire.dFx0 / (tire.vN * tire.cx),
        frequency_hz=omega / (2 * math.pi),
        decay_rate_1_s=decay,
        damping_ratio=decay / math.sqrt(c0 / c2),
        sticking_frequency_hz=math.sqrt(tire.cx / car.m) / (2 * math.pi),
    )
