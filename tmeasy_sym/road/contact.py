"""Contact geometry on uneven roads (docs/model/contact.md, paper section 2.1).

Inputs: wheel centre M, wheel rotation axis eyR (normalized here), unloaded
radius r0, tire width b, a :class:`~tmeasy_sym.road.surfaces.Road`.  The construction:

1. First guess of the road normal en0: the normal of the road's base plane
   (:meth:`~tmeasy_sym.road.surfaces.Road.base_normal`: the sum of its planes;
   vertical for a road without planes).  It is exact on planes.  TMeasy's
   "road normal at the point below M" would be the local normal, which on
   the 1 mm ramp of a step is nearly horizontal and throws P0 (step 2) a
   radius away, past the step; on a true step (Rill's case) the local normal
   is the base normal everywhere but at the edge, so this is the same
   construction made robust.  Any guess that depends on the step (also a
   four-point guess about the point below M, or a second pass of step 3)
   moves the points past the edge and loses the smoothing.
2. ex0 = (eyR x en0)/|...|, the radial direction er0 = ex0 x eyR (from the
   contact towards M; often written ezB) and P0 = M - r0*er0, its height put
   on the road.
3. Four road points Q1,2 = P0 +- dx*ex0 (front, rear), Q3,4 = P0 +- dy*ey0
   (left, right), each put on the road height.  The track normal is
   en = (Q1 - Q2) x (Q3 - Q4)/|...| (it points up by the order of the
   points) and the track plane passes through their mean Qm.  A step or ramp
   shorter than 2*dx is smoothed over about 2*dx, as by a real tire.
4. ex = (eyR x en)/|...|, ey = en x ex, er = ex x eyR, sin(gamma) = eyR . en.
   The geometric contact point P is where the radial line M - t*er meets the
   track plane: t = H/cos(gamma) with H = en . (M - Qm).
5. The tread centre penetrates the plane by d0 = r0*cos(gamma) - H (that is
   r0 - |M - P| projected on en); the equivalent deflection dz and the
   centroid of the deflected area come from
   :func:`~tmeasy_sym.road.contact_area.deflection_moments` (trapezoid or
   triangle, smoothly).  The static contact point Q is the foot on the track
   plane (along en) of the tread point at the centroid.
6. Contact length L = 2*sqrt(r0*dzB), with the belt part dzB =
   ``belt_share``*dz of the deflection (TMeasy splits dz into belt and flank
   parts; belt_share = 1/2 assumes they deflect alike).  Static radius
   rS = r0 - dz, dynamic rolling radius rD = lambda*r0 + (1 - lambda)*rS.

Point spacing (:func:`point_spacing`): dx is half the contact length at the
nominal load, sqrt(r0*belt_share*dzN) with FzS(dzN) = FzN (5.8 cm for the
paper tire with the assumed vertical data), dy = 0.3*b (Rill's book and
Project Chrono use dy = 0.3*b; Chrono takes dx = 0.1*r0).

Velocities: ``omega`` is the angular velocity of the wheel carrier (the
wheel without its spin about eyR).  vx, vy are the velocity of the
carrier-fixed point at Q, vM + omega x (Q - M), on ex and ey: the spin enters
the slip through rD*Omega (docs/model/conventions.md#slips).  d(dz)/dt is the exact time
derivative of dz along vM and d(eyR)/dt = omega x eyR (forward AD).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from ..cache import DEFAULT_SIZE, cached
from ..errors import ParameterError
from ..params.layout import TireValues
from .contact_area import centroid_fraction, deflection_moments
from .normal_force import nominal_deflection
from .surfaces import Road

CONTACT_INPUTS = ("M", "eyR", "vM", "omega", "r0", "width", "dx", "dy", "rD_weight")
CONTACT_OUTPUTS = (
    *("en", "ex", "ey", "camber", "P", "Q", "Qm", "d0", "dz", "dz_rate"),
    *("length", "rS", "rD", "vx", "vy", "vn"),
)


@dataclass(frozen=True, slots=True, kw_only=True)
class ContactOptions:
    """Options of the contact geometry (structure, not values).

    Attributes
    ----------
    dx : float or None
        Longitudinal point spacing [m]; None: half the contact length at FzN.
    dy_fraction : float
        dy = dy_fraction * width [-], in (0, 0.5].
    belt_share : float
        Part of the deflection taken by the belt [-], in (0, 1].
    eps_dz : float
        Smoothing width of the positive penetration [m], > 0.
    """

    dx: float | None = None
    dy_fraction: float = 0.3
    belt_share: float = 0.5
    eps_dz: float = 1e-4

    def __post_init__(self) -> None:
        if self.dx is not None and not (isinstance(self.dx, (int, float)) and self.dx > 0):
            raise ParameterError("dx", self.dx, "must be > 0 m or None")
        if not 0 < self.dy_fraction <= 0.5:
            raise ParameterError("dy_fraction", self.dy_fraction, "must lie in (0, 0.5]")
        if not 0 < self.belt_share <= 1:
            raise ParameterError("belt_share", self.belt_share, "must lie in (0, 1]")
        if not self.eps_dz > 0:
            raise ParameterError("eps_dz", self.eps_dz, "must be > 0")


def point_spacing(tv: TireValues, options: ContactOptions):
    """(dx, dy) [m] of the four road points (see the module docstring).

    Raises
    ------
    ParameterError
        dx is not given and the tire has no vertical stiffness.
    """
    dy = options.dy_fraction * tv["width"]
    if options.dx is not None:
        return options.dx, dy
    return ca.sqrt(tv["r0"] * options.belt_share * nominal_deflection(tv)), dy


def _unit(v):
    return v / ca.norm_2(v)


def _on_road(road: Road, p):
    return ca.vertcat(p[0], p[1], road.height(p[0], p[1]))


def four_point_plane(road: Road, P, ex, ey, dx, dy):
    """Track normal and mean point of the four road points about P (step 3).

    Returns
    -------
    en : unit normal (3,), up for a right-handed (ex, ey, up) frame
    Qm : mean of Q1..Q4 [m]
    """
    Q1, Q2 = _on_road(road, P + dx * ex), _on_road(road, P - dx * ex)
    Q3, Q4 = _on_road(road, P + dy * ey), _on_road(road, P - dy * ey)
    return _unit(ca.cross(Q1 - Q2, Q3 - Q4)), 0.25 * (Q1 + Q2 + Q3 + Q4)


def _frame(eyR, en):
    ex = _unit(ca.cross(eyR, en))
    return ex, ca.cross(en, ex), ca.cross(ex, eyR)


def first_guess(road: Road, M, eyR, r0):
    """First guess P0 of the contact point on the road and its frame (steps 1, 2)."""
    ex0, ey0, er0 = _frame(eyR, ca.DM(road.base_normal()))
    return _on_road(road, M - r0 * er0), ex0, ey0


def contact_geometry(road: Road, M, eyR, r0, width, dx, dy, options: ContactOptions) -> dict:
    """Track plane, contact points and deflection (steps 1-5) as expressions.

    Parameters
    ----------
    road : Road
    M : wheel centre (3,) [m]
    eyR : wheel rotation axis (3,) [-], normalized here
    r0, width : unloaded radius and tire width [m]
    dx, dy : point spacing [m] (:func:`point_spacing`)
    options : ContactOptions

    Returns
    -------
    dict with ``en``, ``ex``, ``ey``, ``er`` (unit vectors), ``camber`` [rad],
    ``P``, ``Q``, ``Qm`` (points [m]), ``d0`` (centre penetration [m]) and
    ``dz`` (equivalent deflection [m]).
    """
    eyR = _unit(eyR)
    P0, ex0, ey0 = first_guess(road, M, eyR, r0)
    en, Qm = four_point_plane(road, P0, ex0, ey0, dx, dy)
    ex, ey, er = _frame(eyR, en)
    sin_g, cos_g = ca.dot(eyR, en), ca.dot(en, er)
    H = ca.dot(en, M - Qm)
    P = M - (H / cos_g) * er
    d0 = r0 * cos_g - H
    D, E = deflection_moments(d0, 0.5 * width * sin_g, options.eps_dz)
    T = M - r0 * er + (0.5 * width * centroid_fraction(D, E)) * eyR
    Q = T - ca.dot(en, T - Qm) * en
    return {
        "en": en,
        "ex": ex,
        "ey": ey,
        "er": er,
        "camber": ca.asin(sin_g),
        "P": P,
        "Q": Q,
        "Qm": Qm,
        "d0": d0,
        "dz": D,
    }


def _length(r0, dz, belt_share):
    belt = r0 * belt_share * dz
    # sqrt(fmax(.)) keeps the inactive branch finite; L = 0 without contact.
    return ca.if_else(belt > 0, 2.0 * ca.sqrt(ca.fmax(belt, 1e-300)), 0.0)


@cached(maxsize=4 * DEFAULT_SIZE)
def contact_function(road: Road, options: ContactOptions = ContactOptions()) -> ca.Function:
    """The contact as a named ``casadi.Function`` (cached per road and options).

    Inputs ``CONTACT_INPUTS``: M, eyR, vM [m/s], omega [rad/s] (carrier), r0,
    width, dx, dy [m], rD_weight [-].  Outputs ``CONTACT_OUTPUTS``: the
    geometry of :func:`contact_geometry` plus ``dz_rate`` [m/s], ``length``,
    ``rS``, ``rD`` [m] and the contact point velocity ``vx``, ``vy``, ``vn``
    (on ex, ey, en) [m/s].
    """
    S = ca.SX
    M, eyR, vM, omega = (S.sym(n, 3) for n in CONTACT_INPUTS[:4])
    r0, width, dx, dy, lam = (S.sym(n) for n in CONTACT_INPUTS[4:])
    g = contact_geometry(road, M, eyR, r0, width, dx, dy, options)
    dz = g["dz"]
    rate = ca.jtimes(dz, ca.vertcat(M, eyR), ca.vertcat(vM, ca.cross(omega, eyR)))
    vQ = vM + ca.cross(omega, g["Q"] - M)
    rS = r0 - dz
    out = {
        **g,
        "dz_rate": rate,
        "length": _length(r0, dz, options.belt_share),
        "rS": rS,
        "rD": lam * r0 + (1.0 - lam) * rS,
        "vx": ca.dot(vQ, g["ex"]),
        "vy": ca.dot(vQ, g["ey"]),
        "vn": ca.dot(vQ, g["en"]),
    }
    args = [M, eyR, vM, omega, r0, width, dx, dy, lam]
    return ca.Function(
        "tmeasy_contact", args, [out[n] for n in CONTACT_OUTPUTS], CONTACT_INPUTS, CONTACT_OUTPUTS
    )


def contact_state(
    road: Road, tv: TireValues, M, eyR, vM, omega, options: ContactOptions = ContactOptions()
) -> dict:
    """The contact of a tire at pose (M, eyR) moving with (vM, omega), as a dict.

    Works on CasADi SX, MX or numbers (through :func:`contact_function`);
    r0, width and rD_weight come from ``tv``, the spacing from
    :func:`point_spacing`.  Keys: ``CONTACT_OUTPUTS``.
    """
    dx, dy = point_spacing(tv, options)
    F = contact_function(road, options)
    values = F(M, eyR, vM, omega, tv["r0"], tv["width"], dx, dy, tv["rD_weight"])
    return dict(zip(CONTACT_OUTPUTS, values, strict=True))
