"""First-order tire deflection dynamics (docs/model/dynamics.md, paper eqs. 7-21).

The contact patch is deflected by xe, ye relative to the rim; its dynamics

    (vTx*dx + f) * dxe/dt = -f*(vx - rD*Omega) - vTx*cx*xe      (eq. 20)
    (vTy*dy + f) * dye/dt = -f*vy - vTy*cy*ye                   (eq. 21)

with the modified transport velocities vTx = rD*|Omega|*hx + vN,
vTy = rD*|Omega|*hy + vN (eq. 19) stay finite at stand-still, where the
deflections decay with Tx = dx/cx + dF0/(vN*cx) (eq. 25).

Under ``convention="chrono8"`` (Project Chrono 8's ``ChTMeasyTire``) the
fictitious velocity is added before the normalization, vTx = (rD*|Omega| +
vN)*hx and vTy = (rD*|Omega| + vN)*hy, so its stand-still time constant is
Tx = dx/cx + dF0/(hx*vN*cx) (docs/model/chrono.md).  There the applied
forces ``Fx``, ``Fy`` are Chrono's low-speed blend of the deflection forces
with their clamped copies (:func:`~tmeasy_sym.model.chrono8.low_speed_force`),
and a camber bore slip ``sB`` may join the generalized slip.
"""

from __future__ import annotations

from ..laws.smooth import smooth_abs, smooth_radius
from ..params.layout import TireValues
from .chrono8 import clamp_limits, low_speed_force
from .combined import generalized_characteristic, load_ratio, normalizing_factors_of


def tire_state_derivatives(tv: TireValues, vx, vy, Omega, Fz, xe, ye, rD, sB=None) -> dict:
    """Deflection rates, dynamic forces and slips of the tire.

    Parameters
    ----------
    tv : TireValues
        Tire values (numbers or CasADi expressions).
    vx, vy : contact point velocity, longitudinal and lateral [m/s]
    Omega : wheel angular velocity [rad/s]
    Fz : wheel load [N]
    xe, ye : tire deflections [m]
    rD : dynamic rolling radius [m]
    sB : bore slip [-] in the generalized slip sqrt(sxN^2 + syN^2 + sB^2)
        (chrono8's camber bore slip); None: the slip of (sxN, syN) alone

    Returns
    -------
    dict with ``dxe``, ``dye`` [m/s], ``Fx``, ``Fy`` [N] (eqs. 15, 16; under
    chrono8 after Chrono's low-speed clamp), ``Fx_dyn``, ``Fy_dyn`` [N] (the
    deflection forces cx*xe + dx*dxe/dt, equal to ``Fx``, ``Fy`` under the
    paper's convention), ``sxN``, ``syN``, ``s`` [-] and ``f`` [N], the global
    derivative used.
    """
    tire = tv.structure
    q = load_ratio(tv, Fz)
    hx, hy = normalizing_factors_of(tv, q)
    transport = smooth_abs(rD * Omega, tire.eps_v)
    if tire.chrono8:  # Chrono 8: vta = rD*|Omega| + vnum, then sxN = sx/hx (vnum = vN)
        vTx, vTy = (transport + tv["vN"]) * hx, (transport + tv["vN"]) * hy
    else:
        vTx, vTy = transport * hx + tv["vN"], transport * hy + tv["vN"]
    slip_velocity = vx - rD * Omega
    sxN = -slip_velocity / vTx
    syN = -vy / vTy
    s = None if sB is None else smooth_radius(sxN * sxN + syN * syN + sB * sB, tire.eps_s)
    s, f = generalized_characteristic(tv, sxN, syN, q, s=s)
    cx, cy, dx, dy = tv["cx"], tv["cy"], tv["dx"], tv["dy"]
    dxe = (-f * slip_velocity - vTx * cx * xe) / (vTx * dx + f)
    dye = (-f * vy - vTy * cy * ye) / (vTy * dy + f)
    Fx_dyn, Fy_dyn = cx * xe + dx * dxe, cy * ye + dy * dye
    Fx, Fy = Fx_dyn, Fy_dyn
    if tire.chrono8:  # Chrono's Fx_res, Fy_res: the clamped copy below |vs| = 1.5 m/s
        Fx_max, Fy_max = clamp_limits(tv)
        Fx = low_speed_force(tv, Fx_dyn, slip_velocity, Fx_max)
        Fy = low_speed_force(tv, Fy_dyn, vy, Fy_max)
    return {
        "dxe": dxe,
        "dye": dye,
        "Fx": Fx,
        "Fy": Fy,
        "Fx_dyn": Fx_dyn,
        "Fy_dyn": Fy_dyn,
        "sxN": sxN,
        "syN": syN,
        "s": s,
        "f": f,
    }


def standstill_time_constants(tv: TireValues, dF0):
    """Tx, Ty at stand-still (eq. 25) [s] for the initial slope dF0 [N]."""
    return (
        tv["dx"] / tv["cx"] + dF0 / (tv["vN"] * tv["cx"]),
        tv["dy"] / tv["cy"] + dF0 / (tv["vN"] * tv["cy"]),
    )
