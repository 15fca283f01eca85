"""Starting values of a fit, read off the data's pure-slip curves (docs/model/fit.md)."""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from .data import FitData


def characteristic_guess(s: np.ndarray, F: np.ndarray) -> tuple[float, float, float, float, float]:
    """(dF0, FM, sM, FS, sS) of one pure-slip curve, both sides folded onto s >= 0.

    dF0 from the smallest slips, FM and sM at the largest |F|, FS at the
    largest slip; then FS < FM, sM < sS and dF0 > 2 FM/sM are made to hold.
    """
    dF0_central = _central_slope(s, F)
    a, f = np.abs(s), np.abs(F)
    keep = a > 1e-9
    a, f = a[keep], f[keep]
    order = np.argsort(a)
    a, f = a[order], f[order]
    small = a <= max(a[min(2, a.size - 1)], 1e-3)
    dF0 = float(np.median(f[small] / a[small])) if dF0_central is None else dF0_central
    i = int(np.argmax(f))
    FM, sM = float(f[i]), float(a[i])
    sM = min(sM, 0.8 * a[-1])
    FS = float(min(f[-1], 0.98 * FM))
    sS = float(max(min(0.8 * a[-1], 4.0 * sM), 1.5 * sM))
    dF0 = max(dF0, 2.2 * FM / sM)
    return dF0, FM, sM, FS, sS


def _central_slope(s: np.ndarray, F: np.ndarray) -> float | None:
    """(F(s+) - F(s-))/(s+ - s-) at the smallest slips of either sign (free of an offset
    F(0) != 0 of the source), or None when the curve has one side only."""
    plus, minus = s > 1e-9, s < -1e-9
    if not (plus.any() and minus.any()):
        return None
    i = np.flatnonzero(plus)[np.argmin(s[plus])]
    j = np.flatnonzero(minus)[np.argmax(s[minus])]
    slope = (F[i] - F[j]) / (s[i] - s[j])
    return float(abs(slope)) if slope != 0 else None


def nearest_load(data: FitData, Fz: float) -> float:
    """The group load of ``data`` nearest to ``Fz`` [N]."""
    loads = np.array(data.loads)
    return float(loads[np.argmin(np.abs(loads - Fz))])


def axis_guess(data: FitData, axis: str, Fz: float) -> tuple[float, ...]:
    """(dF0, FM, sM, FS, sS) at the load ``Fz`` [N], from the nearest group, forces scaled."""
    at = nearest_load(data, Fz)
    kind, q, slip = ("pure_x", "Fx", data.sx) if axis == "x" else ("pure_y", "Fy", data.sy)
    rows = (data.load == at) & (data.kind == kind) & np.isfinite(data.values[q])
    if rows.sum() < 3:
        rows = (data.load == at) & np.isfinite(data.values[q]) & (np.abs(slip) > 0)
    if rows.sum() < 3:  # no data of this direction: start from the other one (isotropic)
        if axis == "x":
            raise ParameterError("Fx", None, "a fit needs rows with longitudinal slip and Fx")
        return axis_guess(data, "x", Fz)
    dF0, FM, sM, FS, sS = characteristic_guess(slip[rows], data.values[q][rows])
    k = Fz / at
    return dF0 * k, FM * k, sM, FS * k, sS


def trail_guess(
    data: FitData, Fz: float, length: float, sy_max: float
) -> tuple[float, float, float]:
    """(nL0, sy0, syE) at ``Fz`` [N] from n = -Mz/Fy of the pure lateral curve; ``length`` [m]
    the contact length there."""
    at = nearest_load(data, Fz)
    rows = (data.load == at) & (data.kind == "pure_y")
    rows &= np.isfinite(data.values["Mz"]) & np.isfinite(data.values["Fy"])
    sy, Fy, Mz = np.abs(data.sy[rows]), data.values["Fy"][rows], data.values["Mz"][rows]
    ok = (np.abs(Fy) > 1e-3 * np.max(np.abs(Fy))) & (sy > 1e-6)
    sy, n = sy[ok], -Mz[ok] / Fy[ok]
    order = np.argsort(sy)
    sy, n = sy[order], n[order]
    nL0 = max(float(n[0]) / length, 1e-3) if n.size else 0.1
    crossing = sy[n <= 0]
    sy0 = float(crossing[0]) if crossing.size else 0.5 * sy_max
    sy0 = max(sy0, 1e-3)
    syE = max(2.0 * sy0, 0.9 * sy_max) if sy0 < 0.45 * sy_max else 2.0 * sy0
    return nL0, sy0, syE
