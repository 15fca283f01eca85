"""Measured (or Magic Formula) points a TMeasy fit is made to (docs/model/fit.md).

A :class:`FitData` holds one row per wheel state: the physical slips ``sx``,
``sy`` of the project (docs/model/conventions.md#slips), the load ``Fz``, the
camber and any of ``Fx``, ``Fy``, ``Mz`` (NaN where a quantity was not
measured), with the kind of each row (pure longitudinal, pure lateral or
combined) and the load it belongs to.

From a ``.tir`` file (:func:`tir_data`) the Magic Formula is sampled at the
same wheel state.  Its slips are ``kappa = (Omega R - vx)/|vx|`` and
``alpha = atan(vy/|vx|)``; ours are ``sx = (rD Omega - vx)/(rD |Omega|)`` and
``sy = -vy/(rD |Omega|)``.  Rolling forward (vx > 0, Omega > 0) with the same
radius R = rD, rD Omega = vx (1 + kappa), so

    sx = kappa / (1 + kappa),   sy = -tan(alpha) / (1 + kappa).

kappa = -1 is the locked wheel (sx -> -inf); rows with kappa below
:data:`KAPPA_FLOOR` are not sampled (the relation has its pole there).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ParameterError
from ..files import read_text_file
from ..model.magic_formula import mf_function
from ..params.io_tir import TirFile

#: The kinds of rows.
KINDS = ("pure_x", "pure_y", "combined")
#: Quantities a fit compares.
QUANTITIES = ("Fx", "Fy", "Mz")
#: Smallest kappa sampled: kappa = -1 is a locked wheel, where sx = kappa/(1+kappa) is infinite.
KAPPA_FLOOR = -0.9
#: Largest kappa of the pure longitudinal rows (sx = 0.5); beyond it is left out and reported.
KAPPA_CAP = 1.0
#: Largest |alpha| [rad] sampled in pure lateral slip (sy = tan(alpha) = 2.75).
ALPHA_CAP = math.radians(70.0)
#: Combined slip grid: |kappa| <= 0.3, |alpha| <= 10 deg (inside the file's ranges).
COMBINED_KAPPA = 0.3
COMBINED_ALPHA = math.radians(10.0)
#: Default load factors of a fit (times FNOMIN*LFZO).
DEFAULT_LOADS = (0.5, 1.0, 1.5, 2.0)
#: Points per pure-slip curve and per side of the combined grid.
PURE_POINTS = 41
COMBINED_POINTS = 7
#: Below this slip (kappa, alpha [rad]) a force of the wrong sign is not refused.
SIGN_SLIP = 0.02
#: Largest CSV file: rows.
MAX_ROWS = 200_000


@dataclass(frozen=True, slots=True)
class FitData:
    """Rows a fit is made to (module docstring).

    Attributes
    ----------
    sx, sy, Fz, gamma : ndarray
        Physical slips [-], load [N], camber [rad] per row.
    values : dict
        Quantity (``"Fx"``, ``"Fy"``, ``"Mz"``) -> ndarray [N], [N m]; NaN where
        not measured.
    kind : ndarray of str
        ``pure_x``, ``pure_y`` or ``combined`` per row.
    load : ndarray
        The nominal load of the row's group [N] (rows are grouped by load).
    source : str
        What the rows come from, for the TOML file's ``source``.
    notes : list of str
        Exclusions and extrapolations, reported with the fit.
    kappa, alpha : ndarray
        The Magic Formula slips of the rows (NaN for measured data).
    """

    sx: np.ndarray
    sy: np.ndarray
    Fz: np.ndarray
    gamma: np.ndarray
    values: dict[str, np.ndarray]
    kind: np.ndarray
    load: np.ndarray
    source: str
    notes: list[str] = field(default_factory=list)
    kappa: np.ndarray | None = None
    alpha: np.ndarray | None = None
    vertical: dict[str, float] = field(default_factory=dict)

    @property
    def loads(self) -> tuple[float, ...]:
        """The distinct group loads [N], ascending."""
        return tuple(float(v) for v in np.unique(self.load))

    def quantities(self) -> tuple[str, ...]:
        """The quantities with at least one value."""
        return tuple(q for q in QUANTITIES if np.isfinite(self.values[q]).any())

    def select(self, mask: np.ndarray) -> FitData:
        """The rows where ``mask`` is True."""
        pick = {q: v[mask] for q, v in self.values.items()}
        extra = {
            k: None if getattr(self, k) is None else getattr(self, k)[mask]
            for k in ("kappa", "alpha")
        }
        return FitData(
            self.sx[mask],
            self.sy[mask],
            self.Fz[mask],
            self.gamma[mask],
            pick,
            self.kind[mask],
            self.load[mask],
            self.source,
            list(self.notes),
            vertical=dict(self.vertical),
            **extra,
        )


def _slip_range(tir: TirFile, section: str, low: str, high: str, floor: float, cap: float):
    found = tir.range(section, low, high)
    lo, hi = found if found is not None else (-cap, cap)
    return max(lo, floor), min(hi, cap), found


def fit_loads(tir: TirFile, loads: tuple[float, ...] | None) -> tuple[list[float], list[str]]:
    """The loads [N] of a fit of ``tir``: factors times FNOMIN*LFZO inside FZMIN..FZMAX.

    Explicit ``loads`` outside the file's range are refused; of the default
    ones those outside it are left out and reported.
    """
    Fz0 = tir.value("VERTICAL", "FNOMIN") * tir.value("SCALING_COEFFICIENTS", "LFZO", 1.0)
    span = tir.range("VERTICAL_FORCE_RANGE", "FZMIN", "FZMAX") or (0.0, math.inf)
    notes: list[str] = []
    chosen: list[float] = []
    for factor in loads if loads is not None else DEFAULT_LOADS:
        if not (isinstance(factor, int | float) and math.isfinite(factor) and factor > 0):
            raise ParameterError("--loads", factor, "must be a finite factor > 0 of FNOMIN*LFZO")
        Fz = factor * Fz0
        if not span[0] <= Fz <= span[1]:
            if loads is not None:
                raise ParameterError(
                    "--loads",
                    factor,
                    f"gives Fz = {Fz:.6g} N, outside [VERTICAL_FORCE_RANGE]"
                    f" FZMIN..FZMAX = [{span[0]:g}, {span[1]:g}] N of {tir.name}",
                )
            notes.append(
                f"load {factor:g}*Fz0 = {Fz:.6g} N left out: outside FZMIN..FZMAX"
                f" = [{span[0]:g}, {span[1]:g}] N"
            )
            continue
        chosen.append(Fz)
    if len(set(chosen)) < 2:
        raise ParameterError(
            "--loads",
            loads,
            f"a fit needs two distinct loads inside"
            f" FZMIN..FZMAX = [{span[0]:g}, {span[1]:g}] N of {tir.name}",
        )
    return sorted(set(chosen)), notes


def _clustered(lo: float, hi: float) -> np.ndarray:
    """:data:`PURE_POINTS` slips from lo to hi, quadratically denser towards 0 (the peak)."""
    u = np.linspace(-1.0, 1.0, PURE_POINTS)
    return np.where(u < 0, -lo * -(u * u), hi * u * u)


def combined_slip_keys(tir: TirFile) -> list[str]:
    """The combined-slip coefficients RBX1, RBY1 that ``tir`` lacks (or gives as 0).

    Without RBX1 (RBY1) the Magic Formula's weighting function of Fx (Fy) is 1:
    its combined force is the pure one, with no friction limit, which no
    combined-slip model follows; those combined values are not fitted (nor
    Mz's, which is made of both forces), and without either there are no
    combined rows.
    """
    return [
        key
        for section, key in (
            ("LONGITUDINAL_COEFFICIENTS", "RBX1"),
            ("LATERAL_COEFFICIENTS", "RBY1"),
        )
        if tir.value(section, key, 0.0) == 0.0
    ]


def _grid(tir: TirFile, Fz: float, gamma: float, combined: bool = True):
    """kappa, alpha, kind of one load's rows, and notes on the ranges."""
    klo, khi, kfound = _slip_range(
        tir, "LONG_SLIP_RANGE", "KPUMIN", "KPUMAX", KAPPA_FLOOR, KAPPA_CAP
    )
    alo, ahi, afound = _slip_range(
        tir, "SLIP_ANGLE_RANGE", "ALPMIN", "ALPMAX", -ALPHA_CAP, ALPHA_CAP
    )
    kappa = [*_clustered(klo, khi), *np.zeros(PURE_POINTS)]
    alpha = [*np.zeros(PURE_POINTS), *_clustered(alo, ahi)]
    kind = ["pure_x"] * PURE_POINTS + ["pure_y"] * PURE_POINTS
    ck = np.linspace(max(klo, -COMBINED_KAPPA), min(khi, COMBINED_KAPPA), COMBINED_POINTS)
    ca_ = np.linspace(max(alo, -COMBINED_ALPHA), min(ahi, COMBINED_ALPHA), COMBINED_POINTS)
    for k in ck if combined else ():
        for a in ca_:
            if abs(k) > 1e-12 and abs(a) > 1e-12:
                kappa.append(k)
                alpha.append(a)
                kind.append("combined")
    notes = []
    if kfound is not None and kfound[0] < KAPPA_FLOOR:
        notes.append(
            f"kappa < {KAPPA_FLOOR:g} left out (KPUMIN = {kfound[0]:g}): near the locked"
            " wheel kappa = -1, sx = kappa/(1+kappa) runs to -inf"
        )
    if kfound is not None and kfound[1] > KAPPA_CAP:
        notes.append(
            f"kappa > {KAPPA_CAP:g} left out (KPUMAX = {kfound[1]:g}): the driving rows end"
            f" at sx = kappa/(1+kappa) = {KAPPA_CAP / (1 + KAPPA_CAP):g}"
        )
    if afound is not None and max(-afound[0], afound[1]) > ALPHA_CAP:
        notes.append(
            f"|alpha| > {math.degrees(ALPHA_CAP):g} deg left out (ALPMIN..ALPMAX ="
            f" {afound[0]:g}..{afound[1]:g} rad): sy = tan(alpha) grows without bound"
        )
    ranges = {"kappa": (klo, khi), "alpha": (alo, ahi)}
    return np.array(kappa), np.array(alpha), np.array(kind), notes, ranges


def _extrapolation_notes(ranges: dict) -> list[str]:
    klo, khi = ranges["kappa"]
    alo, ahi = ranges["alpha"]
    notes = []
    if khi <= 0:
        notes.append(
            f"the file is valid for braking only (kappa {klo:g}..{khi:g}): the fitted"
            " characteristic is odd, its driving forces (sx > 0) are extrapolated"
        )
    if klo >= 0:
        notes.append(
            f"the file is valid for driving only (kappa {klo:g}..{khi:g}): the braking"
            " forces are extrapolated"
        )
    sy_max = math.tan(max(-alo, ahi))
    if sy_max < 1.0:
        notes.append(
            f"the file's slip angles end at |alpha| = {max(-alo, ahi):g} rad: the lateral"
            f" forces beyond |sy| = {sy_max:.3g} are extrapolated"
        )
    return notes


def tir_data(tir: TirFile, *, loads=None, camber_deg: float = 0.0) -> FitData:
    """The Magic Formula of ``tir`` sampled at the fit's wheel states.

    Parameters
    ----------
    tir : TirFile
        The file (:func:`~tmeasy_sym.params.io_tir.read_tir`).
    loads : sequence of float, optional
        Load factors times FNOMIN*LFZO (default 0.5, 1, 1.5, 2; those outside
        FZMIN..FZMAX are left out and reported).
    camber_deg : float
        Camber of every row [deg].

    Returns
    -------
    FitData
        Per load: a pure longitudinal curve over KPUMIN..KPUMAX (from
        :data:`KAPPA_FLOOR` to :data:`KAPPA_CAP`), a pure lateral one over ALPMIN..ALPMAX (within
        :data:`ALPHA_CAP`), a combined grid (see :func:`combined_slip_keys`);
        rows where the Magic Formula's force has the wrong sign (not
        physical) are left out and reported.
    """

    gamma = math.radians(_camber(camber_deg, tir))
    chosen, notes = fit_loads(tir, loads)
    missing = combined_slip_keys(tir)
    # the combined quantities without their reduction: Fx needs RBX1, Fy RBY1, Mz both
    unlimited = {"Fx"} if "RBX1" in missing else set()
    unlimited |= {"Fy", "Mz"} if "RBY1" in missing else set()
    unlimited |= {"Mz"} if missing else set()
    if missing:
        notes.append(
            f"combined {', '.join(sorted(unlimited))} not fitted: the file has no combined-slip"
            f" coefficient {', '.join(missing)} (0), so its combined"
            f" {'forces are' if len(missing) > 1 else 'force is'} the pure one"
            f"{'s' if len(missing) > 1 else ''}, without a friction limit"
        )
    rows = {k: [] for k in ("kappa", "alpha", "kind", "Fz")}
    ranges = None
    for Fz in chosen:
        kappa, alpha, kind, range_notes, ranges = _grid(tir, Fz, gamma, len(missing) < 2)
        rows["kappa"].append(kappa)
        rows["alpha"].append(alpha)
        rows["kind"].append(kind)
        rows["Fz"].append(np.full(kappa.size, Fz))
    notes = range_notes + notes + _extrapolation_notes(ranges)
    kappa, alpha = np.concatenate(rows["kappa"]), np.concatenate(rows["alpha"])
    kind, Fz = np.concatenate(rows["kind"]), np.concatenate(rows["Fz"])
    F = mf_function(tir).map(kappa.size)
    Fx, Fy, Mz = (np.asarray(v).ravel() for v in F(kappa, alpha, Fz, np.full(kappa.size, gamma)))
    for values in (v for q, v in zip(QUANTITIES, (Fx, Fy, Mz), strict=True) if q in unlimited):
        values[kind == "combined"] = np.nan
    data = FitData(
        sx=kappa / (1.0 + kappa),
        sy=-np.tan(alpha) / (1.0 + kappa),
        Fz=Fz,
        gamma=np.full(kappa.size, gamma),
        values={"Fx": Fx, "Fy": Fy, "Mz": Mz},
        kind=kind,
        load=Fz.copy(),
        source=f"Magic Formula file {tir.name} ({tir.format}), fitted by tmeasy fit",
        notes=notes,
        kappa=kappa,
        alpha=alpha,
        vertical=_vertical(tir),
    )
    return _physical(data)


def _camber(camber_deg, tir: TirFile) -> float:
    if not (isinstance(camber_deg, int | float) and math.isfinite(camber_deg)):
        raise ParameterError("--camber-deg", camber_deg, "must be a finite angle [deg]")
    span = tir.range("INCLINATION_ANGLE_RANGE", "CAMMIN", "CAMMAX")
    if span is not None and not span[0] - 1e-12 <= math.radians(camber_deg) <= span[1] + 1e-12:
        raise ParameterError(
            "--camber-deg",
            camber_deg,
            f"outside CAMMIN..CAMMAX = "
            f"[{math.degrees(span[0]):g}, {math.degrees(span[1]):g}] deg of {tir.name}",
        )
    return float(camber_deg)


def _vertical(tir: TirFile) -> dict[str, float]:
    """The file's radius, width, vertical stiffness, effective rolling radius and rolling data."""
    out = {"r0": tir.value("DIMENSION", "UNLOADED_RADIUS")}
    for key, section, name in (
        ("width", "DIMENSION", "WIDTH"),
        ("cz", "VERTICAL", "VERTICAL_STIFFNESS"),
        ("dz", "VERTICAL", "VERTICAL_DAMPING"),
        ("BREFF", "VERTICAL", "BREFF"),
        ("DREFF", "VERTICAL", "DREFF"),
        ("FREFF", "VERTICAL", "FREFF"),
        ("QSY1", "ROLLING_COEFFICIENTS", "QSY1"),
    ):
        if tir.has(section, name):
            out[key] = tir.value(section, name)
    out["Fz0"] = tir.value("VERTICAL", "FNOMIN") * tir.value("SCALING_COEFFICIENTS", "LFZO", 1.0)
    return out


def _physical(data: FitData) -> FitData:
    """Leave out the rows whose Magic Formula force has the wrong sign, and report them."""
    bad = np.zeros(data.sx.size, dtype=bool)
    x = (data.kind == "pure_x") & (np.abs(data.kappa) > SIGN_SLIP)
    bad |= x & (data.values["Fx"] * np.sign(data.kappa) <= 0)
    y = (data.kind == "pure_y") & (np.abs(data.alpha) > SIGN_SLIP)
    bad |= y & (data.values["Fy"] * np.sign(data.alpha) >= 0)
    for Fz in data.loads:
        n = int((bad & (data.load == Fz)).sum())
        if n:
            data.notes.append(
                f"{n} rows at Fz = {Fz:.6g} N left out: the file's force has the"
                " wrong sign there (not physical)"
            )
    return data.select(~bad) if bad.any() else data


def csv_data(path) -> FitData:
    """Rows from a CSV file with the columns sx, sy, Fz (optional camber_deg) and any of
    Fx, Fy, Mz; rows are grouped by their load (a few distinct values of Fz).

    Raises
    ------
    ParameterError
        A missing column, a value that is not a finite number, fewer than two loads.
    """
    name = str(path)
    text = read_text_file(path, "CSV file")
    reader = csv.DictReader(text.splitlines())
    columns = [c.strip() for c in reader.fieldnames or []]
    for required in ("sx", "sy", "Fz"):
        if required not in columns:
            raise ParameterError(f"{name}: column {required}", None, "required, missing")
    known = {"sx", "sy", "Fz", "camber_deg", *QUANTITIES}
    for c in columns:
        if c not in known:
            raise ParameterError(
                f"{name}: column {c}", None, "unknown; the columns are " + ", ".join(sorted(known))
            )
    if not set(QUANTITIES) & set(columns):
        raise ParameterError(f"{name}: columns", columns, "need at least one of Fx, Fy, Mz")
    table = {c: [] for c in columns}
    for number, row in enumerate(reader, start=2):
        if number > MAX_ROWS + 1:
            raise ParameterError(name, number, f"more than {MAX_ROWS} rows")
        for raw_key, raw in row.items():
            key = (raw_key or "").strip()
            try:
                value = float(raw)
            except (TypeError, ValueError):
                raise ParameterError(f"{name}: line {number} {key}", raw, "not a number") from None
            if not math.isfinite(value):
                raise ParameterError(f"{name}: line {number} {key}", raw, "must be finite")
            table[key].append(value)
    arrays = {k: np.array(v) for k, v in table.items()}
    if arrays["sx"].size == 0:
        raise ParameterError(name, "no rows", "needs rows")
    Fz = arrays["Fz"]
    if not (Fz > 0).all():
        raise ParameterError(f"{name}: column Fz", float(Fz.min()), "loads must be > 0 N")
    if not 2 <= np.unique(Fz).size <= 50:
        raise ParameterError(
            f"{name}: column Fz",
            int(np.unique(Fz).size),
            "the rows must come at 2 to 50 distinct loads",
        )
    sx, sy = arrays["sx"], arrays["sy"]
    kind = np.where(sy == 0, "pure_x", np.where(sx == 0, "pure_y", "combined"))
    nan = np.full(sx.size, np.nan)
    return FitData(
        sx=sx,
        sy=sy,
        Fz=Fz,
        gamma=np.radians(arrays.get("camber_deg", np.zeros(sx.size))),
        values={q: arrays.get(q, nan) for q in QUANTITIES},
        kind=kind,
        load=Fz.copy(),
        source=f"measured points {Path(name).name}, fitted by tmeasy fit",
    )
