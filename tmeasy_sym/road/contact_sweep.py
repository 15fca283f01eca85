"""A wheel pushed along a road: the contact geometry against the raw road.

The wheel centre moves along x at a constant distance ``height`` from the
road's base plane (default r0 - dzN, the nominal deflection on the base
plane), upright or with a given camber, heading +x.  Where the road leaves
its base plane the deflection changes; the four-point contact smooths the
road's features over the point spacing, which the raw road (the height
straight below the centre) does not.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from ..errors import ParameterError
from ..params.checks import require_count, require_finite, require_range
from ..params.layout import TireValues
from ..params.parameters import TireParameters
from .contact import ContactOptions, contact_function, point_spacing
from .normal_force import nominal_deflection
from .surfaces import Road


def _frame(road: Road, camber_deg: float):
    nb = road.base_normal()
    ex = np.cross([0.0, 1.0, 0.0], nb)
    ex /= np.linalg.norm(ex)
    ey = np.cross(nb, ex)
    g = math.radians(camber_deg)
    return nb, math.cos(g) * ey + math.sin(g) * nb


def _raw_road(road: Road, x: np.ndarray):
    s = ca.SX.sym("x")
    h = road.height(s, 0.0)
    F = ca.Function("raw", [s], [h, ca.jacobian(h, s)]).map(x.size)
    z, slope = (np.array(v).ravel() for v in F(x))
    return z, slope


def contact_sweep(
    road: Road,
    tire: TireParameters,
    *,
    start: float,
    end: float,
    points: int = 601,
    height: float | None = None,
    camber_deg: float = 0.0,
    options: ContactOptions | None = None,
) -> dict:
    """Contact of a wheel pushed along ``road`` from x = start to end [m].

    Parameters
    ----------
    road, tire : the road and the tire (cz1, cz2 needed unless ``options.dx``
        and ``height`` are given)
    start, end : range of the wheel centre's x [m], start < end, |.| <= 1e6
    points : number of positions, in [2, 1e6]
    height : distance of the wheel centre from the base plane [m], |.| <= 100
        (default r0 - dzN)
    camber_deg : camber of the wheel against the base plane [deg], |.| < 45

    Returns
    -------
    dict of arrays with units in the keys (``"x [m]"``, ``"road z [m]"``,
    ``"Q x [m]"``, ``"Q z [m]"``, ``"track normal angle [deg]"``,
    ``"road angle [deg]"``, ``"dz [m]"``, ``"raw dz [m]"``, ...) and
    ``"dx [m]"``, ``"dy [m]"``, ``"height [m]"`` as floats.
    """
    _check_sweep(start, end, points, camber_deg, height)
    options = options or ContactOptions()
    tv = TireValues.numeric(tire)
    dx, dy = (float(v) for v in point_spacing(tv, options))
    if height is None:
        height = tire.r0 - float(nominal_deflection(tv))
    nb, eyR = _frame(road, camber_deg)
    x = np.linspace(start, end, points)
    base = np.array([float(road.base_height(xi, 0.0)) for xi in x])
    M = np.vstack([x, np.zeros_like(x), base + height / nb[2]])
    F = contact_function(road, options).map(points)
    out = F(M, eyR, np.zeros(3), np.zeros(3), tire.r0, tire.width, dx, dy, tire.rD_weight)
    c = {k: np.array(v) for k, v in zip(F.name_out(), out, strict=True)}
    z, slope = _raw_road(road, x)
    en, Q, P = c["en"], c["Q"], c["P"]
    return {
        "x [m]": x,
        "centre z [m]": M[2],
        "road z [m]": z,
        "road angle [deg]": np.degrees(np.arctan(slope)),
        "P x [m]": P[0],
        "P z [m]": P[2],
        "Q x [m]": Q[0],
        "Q z [m]": Q[2],
        "track plane z [m]": c["Qm"][2],
        "track normal angle [deg]": np.degrees(np.arctan2(-en[0], en[2])),
        "camber [deg]": np.degrees(c["camber"].ravel()),
        "dz [m]": c["dz"].ravel(),
        "raw dz [m]": tire.r0 - (M[2] - z) * nb[2],
        "contact length [m]": c["length"].ravel(),
        "dx [m]": dx,
        "dy [m]": dy,
        "height [m]": float(height),
    }


#: Largest |x| of a sweep [m], most positions, largest |height| [m].
MAX_X, MAX_POINTS, MAX_HEIGHT = 1e6, 1_000_000, 100.0


def _check_sweep(start, end, points, camber_deg, height) -> None:
    require_range("start", start, -MAX_X, MAX_X, "m")
    require_range("end", end, -MAX_X, MAX_X, "m")
    if not end > start:
        raise ParameterError("end", end, f"must be > start = {start:g} m")
    require_count("points", points, 2, MAX_POINTS)
    if not abs(require_finite("camber_deg", camber_deg)) < 45:
        raise ParameterError("camber_deg", camber_deg, "must satisfy |camber_deg| < 45")
    if height is not None:
        require_range("height", height, -MAX_HEIGHT, MAX_HEIGHT, "m")


def tilt_range(sweep: dict, *, threshold_deg: float = 0.01) -> tuple[float, float] | None:
    """x range [m] of the centre where the track normal leaves the base normal.

    The base normal's angle is the one at the start of the sweep.
    """
    angle = sweep["track normal angle [deg]"]
    tilted = np.abs(angle - angle[0]) > threshold_deg
    if not tilted.any():
        return None
    x = sweep["x [m]"][tilted]
    return float(x[0]), float(x[-1])
