"""Bore torque with a torsional deflection state (docs/model/bore.md).

The contact patch turns relative to the road with the rate
``omega_n = psi_dot - Omega*sin(gamma)`` (steering plus camber).  TMeasy
(Rill's *Road Vehicle Dynamics*, 2011) turns it into the bore slip

    sB = -RB*omega_n/vTB,   vTB = rD*|Omega| + vN,   RB = (L + b)/6,

which joins the normalized slips in the generalized slip
s = sqrt(sxN^2 + syN^2 + sB^2); the steady bore torque is
MbS = RB*f(s)*sB with the global derivative f = F(s)/s of the combined
characteristic.  The patch twists by psie relative to the rim, against a
torsional spring and damper (c_psi, d_psi); the first-order approach of the
paper's eqs. 7-21 gives

    (vTB*d_psi + RB^2*f) * dpsie/dt = -RB^2*f*omega_n - vTB*c_psi*psie
    Mb = c_psi*psie + d_psi*dpsie/dt,

finite at stand-still, where vTB = vN.  Every function works alike on
CasADi SX, MX and floats.
"""

from __future__ import annotations

import math

import casadi as ca

from ..errors import ParameterError
from ..laws.smooth import smooth_abs, smooth_radius
from ..params.layout import TireStructure, TireValues, tire_layout
from ..params.parameters import TireParameters
from .combined import generalized_characteristic, load_ratio

BORE_INPUTS = ("psi_dot", "Omega", "gamma", "Fz", "psie", "rD", "L", "sxN", "syN", "p")
BORE_OUTPUTS = ("Mb", "dpsie", "sB", "RB", "Mb_steady", "s")

#: Share of the deflection taken by the belt where the patch length comes from cz1, cz2
#: (the default of :class:`~tmeasy_sym.road.contact.ContactOptions`).
BELT_SHARE = 0.5


def bore_radius(L, b):
    """Bore radius RB = 2/3 * (L/2 + b/2)/2 = (L + b)/6 [m] (Rill 2011; Chrono 8).

    Two thirds of the mean of the patch's half length and half width: the
    radius at which a uniform shear stress over a circular patch of that
    mean radius gives its torque (the integral of r over the disc, divided by
    its area, is 2/3 of the radius).

    Parameters
    ----------
    L : contact patch length [m]
    b : contact patch width [m]
    """
    return (L + b) / 6.0


def patch_width(tv: TireValues):
    """The patch width b [m]: ``patch_width`` where given, else the tire ``width``."""
    return tv["patch_width"] if "patch_width" in tv.values else tv["width"]


def has_bore(tv: TireValues) -> bool:
    """Whether the tire values give c_psi and d_psi (the non-raising form of
    :func:`require_bore`, for models that add the bore torque where it exists)."""
    return "c_psi" in tv.values and "d_psi" in tv.values


def require_bore(tire: TireParameters | TireStructure) -> None:
    """Raise :class:`ParameterError` unless the tire gives ``c_psi`` and ``d_psi``."""
    names = TireStructure.of(tire).names
    for name, unit in (("c_psi", "N m/rad"), ("d_psi", "N m s/rad")):
        if name not in names:
            hint = ""
            if isinstance(tire, TireParameters):
                try:
                    estimate = dict(zip(("c_psi", "d_psi"), torsion_estimate(tire), strict=True))
                    hint = f"; the patch estimate of docs/model/bore.md gives {estimate[name]:.4g}"
                except ParameterError:
                    pass
            raise ParameterError(
                name,
                None,
                f"the bore torque needs the torsional {unit} value {name} of tire"
                f" '{getattr(tire, 'name', '')}': set it (e.g. --set {name}=...){hint}",
            )


def bore_characteristic(tv: TireValues, sxN, syN, sB, q):
    """Generalized slip s of (sxN, syN, sB) and the global derivative f = F(s)/s [N].

    The characteristic in the direction of (sxN, syN) as for the forces
    (docs/model/slip.md); the bore slip adds to the length of the slip, not to
    its direction, as in Chrono 8 and TUM's ADTM.  At pure bore slip the
    direction weights are (1/2, 1/2) (:func:`~.smooth.direction_weights`).
    It is the forces' :func:`~.combined.generalized_characteristic` at that
    slip, so it follows the tire's convention (under "chrono8": the repaired
    dF0 and the parabolic transition) as the forces do.
    """
    s = smooth_radius(sxN * sxN + syN * syN + sB * sB, tv.structure.eps_s)
    return generalized_characteristic(tv, sxN, syN, q, s=s)


def bore_state_derivatives(
    tv: TireValues, psi_dot, Omega, gamma, Fz, psie, rD, L, sxN=0.0, syN=0.0
) -> dict:
    """Torsional deflection rate and bore torque (docs/model/bore.md).

    Parameters
    ----------
    tv : TireValues
        Tire values with ``c_psi``, ``d_psi`` (numbers or CasADi expressions).
    psi_dot : turn rate of the rim about the track normal en (steering) [rad/s]
    Omega : wheel spin [rad/s]
    gamma : camber angle [rad]
    Fz : wheel load [N]
    psie : torsional deflection of the patch relative to the rim [rad]
    rD : dynamic rolling radius [m]
    L : contact patch length [m]
    sxN, syN : the forces' modified normalized slips [-] (0 for a standing wheel)

    Returns
    -------
    dict with ``Mb`` [N m] (dynamic bore torque about en, of the road on the
    tire), ``dpsie`` [rad/s], ``sB``, ``s`` [-], ``RB`` [m], ``f`` [N],
    ``omega_n`` [rad/s], ``vTB`` [m/s] and ``Mb_steady`` [N m] (RB*f*sB, the
    torque the deflection settles to at constant slip).
    """
    tire = tv.structure
    q = load_ratio(tv, Fz)
    omega_n = psi_dot - Omega * ca.sin(gamma)
    vTB = smooth_abs(rD * Omega, tire.eps_v) + tv["vN"]
    RB = bore_radius(L, patch_width(tv))
    sB = -RB * omega_n / vTB
    s, f = bore_characteristic(tv, sxN, syN, sB, q)
    k = RB * RB * f  # torsional slip stiffness of the characteristic [N m]
    c_psi, d_psi = tv["c_psi"], tv["d_psi"]
    dpsie = (-k * omega_n - vTB * c_psi * psie) / (vTB * d_psi + k)
    return {
        "Mb": c_psi * psie + d_psi * dpsie,
        "dpsie": dpsie,
        "sB": sB,
        "s": s,
        "RB": RB,
        "f": f,
        "omega_n": omega_n,
        "vTB": vTB,
        "Mb_steady": RB * f * sB,
    }


def bore_function(tire: TireParameters | TireStructure, kind: str = "SX") -> ca.Function:
    """The bore torque as the named Function ``"tmeasy_bore"``.

    ``(psi_dot, Omega, gamma, Fz, psie, rD, L, sxN, syN, p) -> (Mb, dpsie, sB, RB,
    Mb_steady, s)`` with the units of :func:`bore_state_derivatives`; ``p`` is
    :func:`~tmeasy_sym.model.functions.tire_vector`.

    Raises
    ------
    ParameterError
        The tire has no ``c_psi`` or ``d_psi`` (:func:`require_bore`).
    """
    require_bore(tire)
    if kind not in ("SX", "MX"):
        raise ParameterError("kind", kind, "must be 'SX' or 'MX'")
    S = ca.SX if kind == "SX" else ca.MX
    args = [S.sym(n) for n in BORE_INPUTS[:-1]]
    p = S.sym("p", tire_layout(tire).size)
    out = bore_state_derivatives(TireValues.from_vector(tire, p), *args)
    return ca.Function(
        "tmeasy_bore", [*args, p], [out[n] for n in BORE_OUTPUTS], BORE_INPUTS, BORE_OUTPUTS
    )


def patch_length_at(tire: TireParameters, Fz: float) -> float:
    """Contact patch length [m] at the load ``Fz`` [N] where no contact geometry gives it.

    With ``patch_length`` (the length at FzN): ``patch_length*sqrt(Fz/FzN)``, the
    length 2*sqrt(r0*dz) of a linear vertical spring (dz proportional to Fz).
    Else from ``cz1``, ``cz2``: the deflection dz with FzS(dz) = Fz
    (docs/model/contact.md#normal-force) and L = 2*sqrt(r0*BELT_SHARE*dz), as
    the contact geometry computes it.

    Raises
    ------
    ParameterError
        ``Fz`` < 0, or the tire gives neither ``patch_length`` nor ``cz1``, ``cz2``.
    """
    if not (math.isfinite(Fz) and Fz >= 0):
        raise ParameterError("Fz", Fz, "must be a finite load >= 0 N")
    if tire.patch_length is not None:
        return tire.patch_length * math.sqrt(Fz / tire.FzN)
    if tire.cz1 is None:
        raise ParameterError(
            "patch_length",
            None,
            f"tire '{tire.name}' gives neither the patch length at FzN (patch_length, m)"
            " nor the vertical stiffness (cz1, cz2) it could come from; set one",
        )
    c1, c2 = tire.cz1, tire.cz2
    a1, a2 = math.sqrt(2 * c1 * c1 - c2 * c2), (c2 * c2 - c1 * c1) / (4 * tire.FzN)
    dz = 2.0 * Fz / (a1 + math.sqrt(a1 * a1 + 4.0 * a2 * Fz))  # root of a2 dz^2 + a1 dz = Fz
    return 2.0 * math.sqrt(tire.r0 * BELT_SHARE * dz)


def torsion_estimate(tire: TireParameters) -> tuple[float, float]:
    """(c_psi [N m/rad], d_psi [N m s/rad]) of a rectangular patch at FzN.

    The patch L x b with the tire's stiffness spread uniformly over its area,
    turned by a small angle about its centre: (cy*L^2 + cx*b^2)/12, and the
    same with dx, dy for the damping (docs/model/bore.md#torsion-estimate).
    The values the built-in sets carry are this estimate, marked as assumed.
    """
    L, b = patch_length_at(tire, tire.FzN), tire.patch_width or tire.width
    return (
        (tire.cy * L * L + tire.cx * b * b) / 12.0,
        (tire.dy * L * L + tire.dx * b * b) / 12.0,
    )
