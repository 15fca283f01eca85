"""Starting values of a fit, read off the data's pure-slip curves (docs/model/fit.md)."""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from .data import FitData

#: Smallest |Fy| (fraction of its peak) at which the trail guess reads n = -Mz/Fy.
TRAIL_FY = 0.05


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
    the contact length there.

    n is averaged over the two sides of each slip (the file's offsets, Fy and Mz at zero
    slip, cancel to first order) and read where |Fy| is at least :data:`TRAIL_FY` of its
    peak (below it n = -Mz/Fy is offset over almost nothing): nL0 extrapolated to zero
    slip from the two smallest slips, sy0 where n first crosses zero, and syE from the
    most negative n, which Rill's trail reaches a third of the way from sy0 to syE.
    """
    at = nearest_load(data, Fz)
    rows = (data.load == at) & (data.kind == "pure_y")
    rows &= np.isfinite(data.values["Mz"]) & np.isfinite(data.values["Fy"])
    sy, Fy, Mz = data.sy[rows], data.values["Fy"][rows], data.values["Mz"][rows]
    ok = np.abs(Fy) >= TRAIL_FY * np.max(np.abs(Fy))
    a, n_avg = [], []
    for v in np.unique(np.abs(sy[sy != 0])):
        side = np.isclose(np.abs(sy), v, rtol=1e-9, atol=0)
        if ok[side].all():  # both sides (where the curve has both) clear of the offsets
            a.append(v)
            n_avg.append(float(np.mean(-Mz[side] / Fy[side])))
    a, n_avg = np.array(a), np.array(n_avg)
    if a.size < 2 or not n_avg[0] > 0:
        return 0.1, 0.5 * sy_max, 0.9 * sy_max
    nL0 = n_avg[0] - (n_avg[1] - n_avg[0]) / (a[1] - a[0]) * a[0]
    nL0 = max(float(nL0 if nL0 > n_avg[0] else n_avg[0]) / length, 1e-3)
    below = np.flatnonzero(n_avg <= 0)
    if below.size:
        i = below[0]  # linear between the last positive and the first non-positive n
        sy0 = float(a[i - 1] + n_avg[i - 1] * (a[i] - a[i - 1]) / (n_avg[i - 1] - n_avg[i]))
        j = int(np.argmin(n_avg))
        syE = sy0 + 3.0 * (float(a[j]) - sy0) if j > i and j < a.size - 1 else 2.0 * sy0
        syE = max(syE, 1.5 * sy0)
    else:
        sy0 = 0.5 * sy_max
        syE = 0.9 * sy_max
    return nL0, max(sy0, 1e-3), syE
