"""Pacejka's Magic Formula (PAC2002 / MF 5.x), steady state, from a ``.tir`` file.

:func:`mf_forces` gives the longitudinal force ``Fx``, the lateral force ``Fy``
and the aligning moment ``Mz`` of a tire read by
:func:`~tmeasy_sym.params.io_tir.read_tir`, pure or combined slip, with the
load, camber and (where the file has them) inflation pressure terms, as
CasADi expressions (SX, MX) or floats of the slips, the load and the camber.
The equations are those of Pacejka, *Tire and Vehicle Dynamics* (the MF 5.2
set, "PAC2002"), in the variant of Project Chrono's ``ChPac02Tire``; the
documentation page ``docs/model/magic_formula.md`` writes them out and lists
what differs from Chrono.

Conventions (TYDEX-W / ISO, as the files are fitted):

- ``kappa = (Omega*R - vx) / |vx|`` (driving > 0), ``alpha = atan(vy / |vx|)``
  [rad] (the slip angle; positive when the contact point moves to the left),
  ``gamma`` [rad] the inclination, ``Fz > 0`` [N] the load.
- ``Fx`` [N] forward, ``Fy`` [N] to the left, ``Mz`` [N m] about the upward
  axis; with these files ``Fy`` opposes ``alpha`` (``PKY1 < 0``).

Kinks: ``sgn`` in the curvature factors is CasADi's exact ``sign``; it
multiplies ``B x - atan(B x)``, which is of third order at ``x = 0``, so
the forces are twice differentiable there.  ``|gamma|`` (``PKY3``,
``QBZ5``) and the caps ``E <= 1`` are exact ``fabs`` and ``fmin``: kinks
where the formula has them (at ``gamma = 0``, and where a fitted ``E``
reaches 1).  The equivalent slip angles of the combined aligning moment
enter only through even functions, so their ``sgn`` is dropped; their
square root is taken of ``max(q, 1e-30)`` so the derivative is finite at
zero slip (the value changes by at most 1e-15 rad there).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca

from ..errors import ParameterError
from ..params.io_tir import USED, TirFile

#: Small force [N] in the denominators of B = K / (C D + eps), as Chrono.
EPS_FORCE = 0.1
#: Floor under the square of the equivalent slip angle of the combined Mz.
EQUIVALENT_FLOOR = 1e-30

_SECTION_OF = {key: section for section, keys in USED.items() for key in keys}
_PRESSURE_TERMS = ("PPX1", "PPX2", "PPX3", "PPX4", "PPY1", "PPY2", "PPY3", "PPY4", "QPZ1", "QPZ2")


@dataclass(frozen=True, slots=True)
class MagicFormulaCoefficients:
    """The coefficients of one file: ``c["PCX1"]``; a missing scaling factor is 1,
    any other missing coefficient 0 (as MF-Tyre and Chrono read files)."""

    name: str
    values: dict[str, float]
    pressure_terms: bool
    nominal_pressure: float | None
    file_pressure: float | None

    def __getitem__(self, key: str) -> float:
        return self.values[key]


def coefficients(tir: TirFile) -> MagicFormulaCoefficients:
    """The coefficients :func:`mf_forces` reads from ``tir``, defaults filled in."""
    values: dict[str, float] = {}
    for key, section in _SECTION_OF.items():
        if section in ("UNITS", "MODEL"):
            continue
        default = 1.0 if section == "SCALING_COEFFICIENTS" else 0.0
        values[key] = float(tir.value(section, key, default))
    values["LIP"] = float(tir.value("SCALING_COEFFICIENTS", "LIP", 1.0))
    terms = any(tir.has(_SECTION_OF[k], k) for k in _PRESSURE_TERMS)
    nominal = next(
        (
            tir.value(s, k)
            for s, k in (("OPERATING_CONDITIONS", "NOMPRES"), ("TIRE_CONDITIONS", "IP_NOM"))
            if tir.has(s, k)
        ),
        None,
    )
    operating = next(
        (
            tir.value(s, k)
            for s, k in (("OPERATING_CONDITIONS", "INFLPRES"), ("TIRE_CONDITIONS", "IP"))
            if tir.has(s, k)
        ),
        None,
    )
    return MagicFormulaCoefficients(tir.name, values, terms, nominal, operating)


def _pressure_change(c: MagicFormulaCoefficients, pressure: Any) -> Any:
    """``dpi = (p - p0') / p0'`` with ``p0' = nominal * LIP``; 0 without pressure terms."""
    if pressure is None:
        pressure = c.file_pressure
        if pressure is None or not c.pressure_terms:
            return 0.0
    if not c.pressure_terms:
        raise ParameterError(
            "pressure", pressure, f"{c.name} has no pressure terms (PPX1..4, PPY1..4, QPZ1..2)"
        )
    if c.nominal_pressure is None or not c.nominal_pressure > 0:
        raise ParameterError(
            f"{c.name}: [TIRE_CONDITIONS] IP_NOM", c.nominal_pressure, "needed (> 0) for pressure"
        )
    nominal = c.nominal_pressure * c["LIP"]
    return (pressure - nominal) / nominal


def _magic(B: Any, C: Any, E: Any, x: Any) -> Any:
    """``C atan(B x - E (B x - atan(B x)))``: the argument of sin or cos."""
    Bx = B * x
    return C * ca.atan(Bx - E * (Bx - ca.atan(Bx)))


def _longitudinal(c, kappa, Fz, gamma, dfz, dpi):
    """Pure longitudinal slip: ``(Fx0, Kx, SVx)`` (Pacejka's 4.E9-4.E18)."""
    SHx = (c["PHX1"] + c["PHX2"] * dfz) * c["LHX"]
    SVx = Fz * (c["PVX1"] + c["PVX2"] * dfz) * c["LVX"] * c["LMUX"]
    kappa_x = kappa + SHx
    gamma_x = gamma * c["LGAX"]
    Cx = c["PCX1"] * c["LCX"]
    mu_x = ca.fabs(
        (c["PDX1"] + c["PDX2"] * dfz)
        * (1 + c["PPX3"] * dpi + c["PPX4"] * dpi**2)
        * (1 - c["PDX3"] * gamma_x**2)
        * c["LMUX"]
    )
    Dx = mu_x * Fz
    Ex_fit = (c["PEX1"] + c["PEX2"] * dfz + c["PEX3"] * dfz**2) * c["LEX"]
    Ex = ca.fmin(Ex_fit * (1 - c["PEX4"] * ca.sign(kappa_x)), 1.0)
    Kx = (
        Fz
        * (c["PKX1"] + c["PKX2"] * dfz)
        * ca.exp(c["PKX3"] * dfz)
        * (1 + c["PPX1"] * dpi + c["PPX2"] * dpi**2)
        * c["LKX"]
    )
    Bx = Kx / (Cx * Dx + EPS_FORCE)
    return Dx * ca.sin(_magic(Bx, Cx, Ex, kappa_x)) + SVx, Kx


def _lateral(c, alpha, Fz, gamma, dfz, dpi):
    """Pure lateral slip: ``(Fy0, Ky, SHy, SVy, mu_y, By, Cy)`` (Pacejka's 4.E19-4.E30)."""
    Fz0 = c["FNOMIN"] * c["LFZO"]
    gamma_y = gamma * c["LGAY"]
    Ky0 = (
        c["PKY1"]
        * Fz0
        * (1 + c["PPY1"] * dpi)
        * ca.sin(2 * ca.atan(Fz / (c["PKY2"] * Fz0 * (1 + c["PPY2"] * dpi))))
        * c["LKY"]
    )
    Ky = Ky0 * (1 - c["PKY3"] * ca.fabs(gamma_y))
    SHy = (c["PHY1"] + c["PHY2"] * dfz) * c["LHY"] + c["PHY3"] * gamma_y * c["LKYG"]
    SVy = (
        Fz
        * (
            (c["PVY1"] + c["PVY2"] * dfz) * c["LVY"]
            + (c["PVY3"] + c["PVY4"] * dfz) * gamma_y * c["LKYG"]
        )
        * c["LMUY"]
    )
    alpha_y = alpha + SHy
    Cy = c["PCY1"] * c["LCY"]
    mu_y = ca.fabs(
        (c["PDY1"] + c["PDY2"] * dfz)
        * (1 + c["PPY3"] * dpi + c["PPY4"] * dpi**2)
        * (1 - c["PDY3"] * gamma_y**2)
        * c["LMUY"]
    )
    Dy = mu_y * Fz
    camber_curvature = (c["PEY3"] + c["PEY4"] * gamma_y) * ca.sign(alpha_y)
    Ey = ca.fmin((c["PEY1"] + c["PEY2"] * dfz) * (1 - camber_curvature) * c["LEY"], 1.0)
    By = Ky / (Cy * Dy + EPS_FORCE)
    Fy0 = Dy * ca.sin(_magic(By, Cy, Ey, alpha_y)) + SVy
    return Fy0, Ky, SHy, SVy, mu_y, By, Cy


def _weight(B, C, E, x, shift):
    """A combined-slip weighting function ``G = cos(magic(x)) / cos(magic(shift))``."""
    return ca.cos(_magic(B, C, E, x)) / ca.cos(_magic(B, C, E, shift))


def _equivalent(angle, ratio_kappa):
    """``atan(sqrt(tan(angle)^2 + ratio_kappa^2))``: an equivalent slip angle, sign dropped."""
    return ca.atan(ca.sqrt(ca.fmax(ca.tan(angle) ** 2 + ratio_kappa**2, EQUIVALENT_FLOOR)))


def mf_forces(
    tir: TirFile,
    kappa: Any,
    alpha: Any,
    Fz: Any,
    gamma: Any = 0.0,
    pressure: Any = None,
    *,
    combined: bool = True,
) -> tuple[Any, Any, Any]:
    """Steady-state ``(Fx, Fy, Mz)`` of the Magic Formula (PAC2002 / MF 5.x).

    Parameters
    ----------
    tir : TirFile
        The tire, from :func:`~tmeasy_sym.params.io_tir.read_tir`.
    kappa : float or casadi.SX or casadi.MX
        Longitudinal slip ``(Omega R - vx) / |vx|`` [-].
    alpha : float or casadi.SX or casadi.MX
        Slip angle ``atan(vy / |vx|)`` [rad] (TYDEX-W / ISO).
    Fz : float or casadi.SX or casadi.MX
        Wheel load [N], > 0.
    gamma : float or casadi.SX or casadi.MX
        Inclination (camber) angle [rad].
    pressure : float or casadi.SX or casadi.MX, optional
        Inflation pressure [Pa]; only for a file with pressure terms.  None
        takes the file's operating pressure (``IP``, ``INFLPRES``), or the
        nominal one.
    combined : bool
        True (default): combined slip (Pacejka's weighting functions,
        ``USE_MODE = 4``); False: the pure-slip forces side by side
        (``USE_MODE = 3``).

    Returns
    -------
    tuple
        ``Fx`` [N], ``Fy`` [N], ``Mz`` [N m].

    Raises
    ------
    ParameterError
        ``pressure`` is given for a file without pressure terms, or a float
        ``Fz`` is not > 0.
    """
    if isinstance(Fz, int | float) and not Fz > 0:
        raise ParameterError("Fz", Fz, "the wheel load must be > 0 N")
    c = coefficients(tir)
    dpi = _pressure_change(c, pressure)
    Fz0 = c["FNOMIN"] * c["LFZO"]
    dfz = (Fz - Fz0) / Fz0
    R0 = c["UNLOADED_RADIUS"]
    Fx0, Kx = _longitudinal(c, kappa, Fz, gamma, dfz, dpi)
    Fy0, Ky, SHy, SVy, mu_y, By, Cy = _lateral(c, alpha, Fz, gamma, dfz, dpi)

    gamma_z = gamma * c["LGAZ"]
    SHt = c["QHZ1"] + c["QHZ2"] * dfz + (c["QHZ3"] + c["QHZ4"] * dfz) * gamma_z
    alpha_t = alpha + SHt
    alpha_r = alpha + SHy + SVy / Ky
    Ct = c["QCZ1"]
    Bt = ca.fabs(
        (c["QBZ1"] + c["QBZ2"] * dfz + c["QBZ3"] * dfz**2)
        * (1 + c["QBZ4"] * gamma_z + c["QBZ5"] * ca.fabs(gamma_z))
        * c["LKY"]
        / c["LMUY"]
    )
    Et_fit = c["QEZ1"] + c["QEZ2"] * dfz + c["QEZ3"] * dfz**2
    sign_t = (2 / math.pi) * ca.atan(Bt * Ct * alpha_t)
    Et = ca.fmin(Et_fit * (1 + (c["QEZ4"] + c["QEZ5"] * gamma_z) * sign_t), 1.0)
    Dt = (
        Fz
        * (c["QDZ1"] + c["QDZ2"] * dfz)
        * (1 - c["QPZ1"] * dpi)
        * (1 + c["QDZ3"] * gamma_z + c["QDZ4"] * gamma_z**2)
        * R0
        / Fz0
        * c["LTR"]
    )
    Br = c["QBZ9"] * c["LKY"] / c["LMUY"] + c["QBZ10"] * By * Cy
    Dr = (
        Fz
        * (
            (c["QDZ6"] + c["QDZ7"] * dfz) * c["LRES"]
            + (c["QDZ8"] + c["QDZ9"] * dfz) * (1 + c["QPZ2"] * dpi) * gamma_z
        )
        * R0
        * c["LMUY"]
    )

    def trail(angle):
        return Dt * ca.cos(_magic(Bt, Ct, Et, angle)) * ca.cos(alpha)

    def residual(angle):
        return Dr * ca.cos(ca.atan(Br * angle)) * ca.cos(alpha)

    if not combined:
        return Fx0, Fy0, -trail(alpha_t) * Fy0 + residual(alpha_r)

    SHxa = c["RHX1"]
    Bxa = abs(c["RBX1"] * c["LXAL"]) * ca.cos(ca.atan(c["RBX2"] * kappa))
    Exa = ca.fmin(c["REX1"] + c["REX2"] * dfz, 1.0)
    Fx = Fx0 * _weight(Bxa, c["RCX1"], Exa, alpha + SHxa, SHxa)

    SHyk = c["RHY1"] + c["RHY2"] * dfz
    Byk = c["RBY1"] * ca.cos(ca.atan(c["RBY2"] * (alpha - c["RBY3"]))) * c["LYKA"]
    Eyk = ca.fmin(c["REY1"] + c["REY2"] * dfz, 1.0)
    DVyk = (
        mu_y
        * Fz
        * (c["RVY1"] + c["RVY2"] * dfz + c["RVY3"] * gamma)
        * ca.cos(ca.atan(c["RVY4"] * alpha))
    )
    SVyk = DVyk * ca.sin(c["RVY5"] * ca.atan(c["RVY6"] * kappa)) * c["LVYKA"]
    Fy = Fy0 * _weight(Byk, c["RCY1"], Eyk, kappa + SHyk, SHyk) + SVyk

    ratio_kappa = Kx / Ky * kappa
    s = (c["SSZ1"] + c["SSZ2"] * Fy / Fz0 + (c["SSZ3"] + c["SSZ4"] * dfz) * gamma) * R0 * c["LS"]
    Mz = (
        -trail(_equivalent(alpha_t, ratio_kappa)) * (Fy - SVyk)
        + residual(_equivalent(alpha_r, ratio_kappa))
        + s * Fx
    )
    return Fx, Fy, Mz


def mf_function(
    tir: TirFile, *, combined: bool = True, pressure: float | None = None
) -> ca.Function:
    """``magic_formula(kappa, alpha, Fz, gamma) -> (Fx, Fy, Mz)``: :func:`mf_forces` as a
    named ``casadi.Function`` (SX; units as there)."""
    kappa, alpha, Fz, gamma = (ca.SX.sym(n) for n in ("kappa", "alpha", "Fz", "gamma"))
    Fx, Fy, Mz = mf_forces(tir, kappa, alpha, Fz, gamma, pressure, combined=combined)
    return ca.Function(
        "magic_formula",
        [kappa, alpha, Fz, gamma],
        [Fx, Fy, Mz],
        ["kappa", "alpha", "Fz", "gamma"],
        ["Fx", "Fy", "Mz"],
    )
