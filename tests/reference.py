"""An independent plain-float reference of the TMeasy model for the tests.

Written from the equations of the model contract (TMeasy sections 2-7 of the
project's spec; Hirschberg, Rill, Weinfurter 2007; Rill, Hirschberg 2009),
not from the package: it uses ``math`` on floats, the exact ``|x|`` and norm
(so compare with the package only where its regularizations are exact:
``|rD*Omega| >= eps_v`` and ``s >= eps_s``), and reads a tire only through its
public fields.  Nothing here imports ``tmeasy_sym``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


def characteristic(s: float, dF0, FM, sM, FS, sS, shape: str = "cubic") -> float:
    """F(s) for s >= 0 (section 2, segments 1-3)."""
    if s <= sM:
        sigma = s / sM
        return dF0 * s / (1.0 + sigma * (sigma + dF0 * sM / FM - 2.0))
    if s > sS:
        return FS
    if shape == "parabolic":
        a = FM**2 / (dF0 * sM**3)
        s_star = sM + (FM - FS) / (a * (sS - sM))
        if s_star < sS:
            if s <= s_star:
                return FM - a * (s - sM) ** 2
            b = a * (s_star - sM) / (sS - s_star)
            return FS + b * (sS - s) ** 2
    tau = (s - sM) / (sS - sM)
    return FM - (FM - FS) * tau**2 * (3.0 - 2.0 * tau)


def global_derivative(s: float, dF0, FM, sM, FS, sS, shape: str = "cubic") -> float:
    """f(s) = F(s)/s, with f(0) = dF0 (eq. 24)."""
    if s == 0.0:
        return dF0
    return characteristic(s, dF0, FM, sM, FS, sS, shape) / s


def force_like(Y1: float, Y2: float, q: float) -> float:
    """Y(q) = q*(2*Y1 - Y2/2 - (Y1 - Y2/2)*q) (section 3)."""
    return q * (2.0 * Y1 - Y2 / 2.0 - (Y1 - Y2 / 2.0) * q)


def slip_like(X1: float, X2: float, q: float) -> float:
    """X(q) = X1 + (X2 - X1)*(q - 1) (section 3)."""
    return X1 + (X2 - X1) * (q - 1.0)


def pure_characteristic(tire, axis: str, Fz: float) -> tuple[float, ...]:
    """(dF0, FM, sM, FS, sS) of one axis at load Fz, no repair (section 3)."""
    if axis == "y" and getattr(tire, "dFy0", None) is None:
        axis = "x"
    names = [n.replace("?", axis) for n in ("dF?0", "F?M", "s?M", "F?S", "s?S")]
    if getattr(tire, "dFx0_2", None) is None:
        return tuple(float(getattr(tire, n)) for n in names)
    q = max(Fz, 0.0) / tire.FzN
    out = []
    for i, n in enumerate(names):
        law = slip_like if i in (2, 4) else force_like
        out.append(law(getattr(tire, n), getattr(tire, n + "_2"), q))
    return tuple(out)


def normalizing_factors(char_x, char_y) -> tuple[float, float]:
    """hx, hy (section 4)."""
    dFx0, FxM, sxM = char_x[:3]
    dFy0, FyM, syM = char_y[:3]
    rx, ry = FxM / dFx0, FyM / dFy0
    return sxM / (sxM + syM) + rx / (rx + ry), syM / (sxM + syM) + ry / (rx + ry)


def hx_hy(tire, Fz: float) -> tuple[float, float]:
    """Normalizing factors of a tire at load Fz; (1, 1) without lateral data."""
    if getattr(tire, "dFy0", None) is None:
        return 1.0, 1.0
    return normalizing_factors(
        pure_characteristic(tire, "x", Fz), pure_characteristic(tire, "y", Fz)
    )


def combined_f(tire, sxN: float, syN: float, Fz: float) -> tuple[float, float]:
    """Generalized slip s and global derivative f of the combined characteristic."""
    s = math.hypot(sxN, syN)
    cx_ = pure_characteristic(tire, "x", Fz)
    if getattr(tire, "dFy0", None) is None:
        return s, global_derivative(s, *cx_, shape=tire.shape)
    cy_ = pure_characteristic(tire, "y", Fz)
    hx, hy = normalizing_factors(cx_, cy_)
    # at s = 0 the direction is undefined; the model takes cos^2 = sin^2 = 1/2
    c2, s2 = (0.5, 0.5) if s == 0.0 else ((sxN / s) ** 2, (syN / s) ** 2)

    def comb(a, b):
        return math.sqrt(a * a * c2 + b * b * s2)

    char = (
        comb(cx_[0] * hx, cy_[0] * hy),
        comb(cx_[1], cy_[1]),
        comb(cx_[2] / hx, cy_[2] / hy),
        comb(cx_[3], cy_[3]),
        comb(cx_[4] / hx, cy_[4] / hy),
    )
    return s, global_derivative(s, *char, shape=tire.shape)


def steady_forces(tire, sxN: float, syN: float, Fz: float) -> tuple[float, float]:
    """Fx = f*sxN, Fy = f*syN (eq. 6)."""
    _, f = combined_f(tire, sxN, syN, Fz)
    return f * sxN, f * syN


@dataclass(frozen=True, slots=True, kw_only=True)
class TireRates:
    """Outputs of the first-order tire at one state (section 5)."""

    vTx: float
    vTy: float
    sxN: float
    syN: float
    s: float
    f: float
    dxe: float
    dye: float
    Fx: float
    Fy: float


def tire_rates(tire, vx, vy, Omega, Fz, xe, ye, rD) -> TireRates:
    """Eqs. 19-21 and 15-16 with the exact |rD*Omega|."""
    hx, hy = hx_hy(tire, Fz)
    vTx = rD * abs(Omega) * hx + tire.vN
    vTy = rD * abs(Omega) * hy + tire.vN
    sxN, syN = -(vx - rD * Omega) / vTx, -vy / vTy
    s, f = combined_f(tire, sxN, syN, Fz)
    dxe = (-f * (vx - rD * Omega) - vTx * tire.cx * xe) / (vTx * tire.dx + f)
    cy = tire.cy if tire.cy is not None else tire.cx
    dy = tire.dy if tire.dy is not None else tire.dx
    dye = (-f * vy - vTy * cy * ye) / (vTy * dy + f)
    return TireRates(
        vTx=vTx,
        vTy=vTy,
        sxN=sxN,
        syN=syN,
        s=s,
        f=f,
        dxe=dxe,
        dye=dye,
        Fx=tire.cx * xe + tire.dx * dxe,
        Fy=cy * ye + dy * dye,
    )


def brake_torque(TD, TBmax, Fx, Omega, rS, dN) -> float:
    """TB = clip(TBst - dN*Omega, -TBmax, TBmax), TBst = -(TD - rS*Fx) (section 7)."""
    return min(max(-(TD - rS * Fx) - dN * Omega, -TBmax), TBmax)


def quarter_car_ode(tire, car, state, TD, TB, alpha) -> list[float]:
    """d/dt (x, v, Omega, xe) of the quarter car with brake torque TB (section 7)."""
    _, v, Omega, xe = state
    Fz = car.m * car.g * math.cos(alpha)
    rates = tire_rates(tire, v, 0.0, Omega, Fz, xe, 0.0, car.r)
    return [
        v,
        (rates.Fx - car.m * car.g * math.sin(alpha)) / car.m,
        (TD + TB - car.r * rates.Fx) / car.Theta,
        rates.dxe,
    ]
