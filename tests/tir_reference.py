"""An independent float transcription of the PAC2002 / MF 5.x steady-state equations.

Written for the tests, apart from ``tmeasy_sym.model.magic_formula``: its own
reading of the numbers of a ``.tir`` file (a flat ``KEY -> float`` map) and
the equations in one straight pass with the ``math`` module, in the order the
documentation (``docs/model/magic_formula.md``) writes them.  The combined
aligning moment keeps the ``sgn`` of the equivalent slip angles (the model
drops it, since only even functions of them enter).
"""

from __future__ import annotations

import math
import re
from pathlib import Path

_LINE = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*=\s*([-+0-9.eEdD]+)\s*(?:[$!].*)?$")


def numbers(text: str) -> dict[str, float]:
    """Every ``KEY = number`` line of a .tir text, keys in upper case."""
    found: dict[str, float] = {}
    for line in text.splitlines():
        match = _LINE.match(line)
        if match:
            found[match.group(1).upper()] = float(match.group(2))
    return found


def load(path: Path) -> dict[str, float]:
    return numbers(path.read_text(encoding="utf-8"))


def _sgn(x: float) -> float:
    return float(x > 0) - float(x < 0)


def forces(
    p: dict[str, float],
    kappa: float,
    alpha: float,
    Fz: float,
    gamma: float,
    *,
    combined: bool = True,
    dpi: float = 0.0,
) -> tuple[float, float, float]:
    """``(Fx, Fy, Mz)`` at one point; ``dpi`` the relative pressure change."""

    def g(key: str) -> float:  # a coefficient: 0 when absent
        return p.get(key, 0.0)

    def lam(key: str) -> float:  # a scaling factor: 1 when absent
        return p.get(key, 1.0)

    Fz0 = p["FNOMIN"] * lam("LFZO")
    dfz = (Fz - Fz0) / Fz0
    R0 = p["UNLOADED_RADIUS"]
    eps = 0.1

    # --- pure longitudinal slip
    gx = gamma * lam("LGAX")
    shx = (g("PHX1") + g("PHX2") * dfz) * lam("LHX")
    kx = kappa + shx
    cx = g("PCX1") * lam("LCX")
    mux = abs(
        (g("PDX1") + g("PDX2") * dfz)
        * (1 + g("PPX3") * dpi + g("PPX4") * dpi * dpi)
        * (1 - g("PDX3") * gx * gx)
        * lam("LMUX")
    )
    dx = mux * Fz
    ex = (g("PEX1") + g("PEX2") * dfz + g("PEX3") * dfz * dfz) * (1 - g("PEX4") * _sgn(kx))
    ex = min(ex * lam("LEX"), 1.0)
    Kxk = (
        Fz
        * (g("PKX1") + g("PKX2") * dfz)
        * math.exp(g("PKX3") * dfz)
        * (1 + g("PPX1") * dpi + g("PPX2") * dpi * dpi)
        * lam("LKX")
    )
    bx = Kxk / (cx * dx + eps)
    svx = Fz * (g("PVX1") + g("PVX2") * dfz) * lam("LVX") * lam("LMUX")
    Fx0 = dx * math.sin(cx * math.atan(bx * kx - ex * (bx * kx - math.atan(bx * kx)))) + svx

    # --- pure lateral slip
    gy = gamma * lam("LGAY")
    Kya = (
        g("PKY1")
        * Fz0
        * (1 + g("PPY1") * dpi)
        * math.sin(2 * math.atan(Fz / (g("PKY2") * Fz0 * (1 + g("PPY2") * dpi))))
        * (1 - g("PKY3") * abs(gy))
        * lam("LKY")
    )
    shy = (g("PHY1") + g("PHY2") * dfz) * lam("LHY") + g("PHY3") * gy * lam("LKYG")
    svy = Fz * (
        (g("PVY1") + g("PVY2") * dfz) * lam("LVY")
        + (g("PVY3") + g("PVY4") * dfz) * gy * lam("LKYG")
    )
    svy *= lam("LMUY")
    ay = alpha + shy
    cy = g("PCY1") * lam("LCY")
    muy = abs(
        (g("PDY1") + g("PDY2") * dfz)
        * (1 + g("PPY3") * dpi + g("PPY4") * dpi * dpi)
        * (1 - g("PDY3") * gy * gy)
        * lam("LMUY")
    )
    dy = muy * Fz
    ey = (g("PEY1") + g("PEY2") * dfz) * (1 - (g("PEY3") + g("PEY4") * gy) * _sgn(ay))
    ey = min(ey * lam("LEY"), 1.0)
    by = Kya / (cy * dy + eps)
    Fy0 = dy * math.sin(cy * math.atan(by * ay - ey * (by * ay - math.atan(by * ay)))) + svy

    # --- aligning moment, pure slip
    gz = gamma * lam("LGAZ")
    sht = g("QHZ1") + g("QHZ2") * dfz + (g("QHZ3") + g("QHZ4") * dfz) * gz
    at = alpha + sht
    ar = alpha + shy + svy / Kya
    ct = g("QCZ1")
    bt = (g("QBZ1") + g("QBZ2") * dfz + g("QBZ3") * dfz * dfz) * (
        1 + g("QBZ4") * gz + g("QBZ5") * abs(gz)
    )
    bt = abs(bt * lam("LKY") / lam("LMUY"))
    et = (g("QEZ1") + g("QEZ2") * dfz + g("QEZ3") * dfz * dfz) * (
        1 + (g("QEZ4") + g("QEZ5") * gz) * (2 / math.pi) * math.atan(bt * ct * at)
    )
    et = min(et, 1.0)
    dt = Fz * (g("QDZ1") + g("QDZ2") * dfz) * (1 - g("QPZ1") * dpi)
    dt *= (1 + g("QDZ3") * gz + g("QDZ4") * gz * gz) * R0 / Fz0 * lam("LTR")
    br = g("QBZ9") * lam("LKY") / lam("LMUY") + g("QBZ10") * by * cy
    dr = Fz * R0 * lam("LMUY")
    dr *= (g("QDZ6") + g("QDZ7") * dfz) * lam("LRES") + (g("QDZ8") + g("QDZ9") * dfz) * (
        1 + g("QPZ2") * dpi
    ) * gz

    def t_of(a: float) -> float:
        inner = bt * a - et * (bt * a - math.atan(bt * a))
        return dt * math.cos(ct * math.atan(inner)) * math.cos(alpha)

    def mzr_of(a: float) -> float:
        return dr * math.cos(math.atan(br * a)) * math.cos(alpha)

    if not combined:
        return Fx0, Fy0, -t_of(at) * Fy0 + mzr_of(ar)

    # --- combined slip
    shxa = g("RHX1")
    bxa = g("RBX1") * math.cos(math.atan(g("RBX2") * kappa)) * lam("LXAL")
    bxa = abs(bxa)
    cxa = g("RCX1")
    exa = min(g("REX1") + g("REX2") * dfz, 1.0)
    a_s = alpha + shxa
    num = math.cos(cxa * math.atan(bxa * a_s - exa * (bxa * a_s - math.atan(bxa * a_s))))
    den = math.cos(cxa * math.atan(bxa * shxa - exa * (bxa * shxa - math.atan(bxa * shxa))))
    Fx = Fx0 * num / den

    shyk = g("RHY1") + g("RHY2") * dfz
    byk = g("RBY1") * math.cos(math.atan(g("RBY2") * (alpha - g("RBY3")))) * lam("LYKA")
    cyk = g("RCY1")
    eyk = min(g("REY1") + g("REY2") * dfz, 1.0)
    k_s = kappa + shyk
    num = math.cos(cyk * math.atan(byk * k_s - eyk * (byk * k_s - math.atan(byk * k_s))))
    den = math.cos(cyk * math.atan(byk * shyk - eyk * (byk * shyk - math.atan(byk * shyk))))
    dvyk = muy * Fz * (g("RVY1") + g("RVY2") * dfz + g("RVY3") * gamma)
    dvyk *= math.cos(math.atan(g("RVY4") * alpha))
    svyk = dvyk * math.sin(g("RVY5") * math.atan(g("RVY6") * kappa)) * lam("LVYKA")
    Fy = Fy0 * num / den + svyk

    r = (Kxk / Kya) ** 2 * kappa**2
    at_eq = math.atan(math.sqrt(math.tan(at) ** 2 + r)) * _sgn(at)
    ar_eq = math.atan(math.sqrt(math.tan(ar) ** 2 + r)) * _sgn(ar)
    s = (g("SSZ1") + g("SSZ2") * Fy / Fz0 + (g("SSZ3") + g("SSZ4") * dfz) * gamma) * R0
    s *= lam("LS")
    Mz = -t_of(at_eq) * (Fy - svyk) + mzr_of(ar_eq) + s * Fx
    return Fx, Fy, Mz
