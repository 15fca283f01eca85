"""A measured road profile z(x): C2 B-spline interpolation of points."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from ..cache import cached
from ..errors import ParameterError
from ..files import read_text_file
from ..params.checks import require_finite, require_positive
from .surfaces import Road, smoothstep

#: Most stations a profile file may hold.
MAX_POINTS = 100_000
#: Largest |x| and |z| [m] in a profile file.
LIMITS = {"x": 1e6, "z": 1e4}


@dataclass(frozen=True, slots=True, kw_only=True)
class Profile(Road):
    """A measured longitudinal profile z(x), the same across the lane.

    Interpolated by CasADi's cubic B-spline (C2).  Over its first and last
    ``blend`` metres the profile fades (quintic smoothstep) into its first
    and last heights, which it keeps outside the data: C2 everywhere.

    Attributes
    ----------
    x : tuple of float
        Strictly increasing stations [m], at least 4.
    z : tuple of float
        Heights [m] at the stations.
    blend : float
        Length [m] of the blend into the end heights, > 0.
    name : str
        Label (the file it was read from).
    """

    x: tuple[float, ...]
    z: tuple[float, ...]
    blend: float = 0.2
    name: str = "profile"

    def __post_init__(self) -> None:
        if len(self.x) != len(self.z):
            raise ParameterError(
                "z", len(self.z), f"must have as many values as x ({len(self.x)})"
            )
        if len(self.x) < 4:
            raise ParameterError("x", len(self.x), "a profile needs at least 4 points")
        for i, (xi, zi) in enumerate(zip(self.x, self.z, strict=True)):
            require_finite(f"x[{i}]", xi)
            require_finite(f"z[{i}]", zi)
        steps = np.diff(self.x)
        if not np.all(steps > 0):
            i = int(np.argmax(steps <= 0)) + 1
            raise ParameterError(f"x[{i}]", self.x[i], "stations must increase strictly")
        require_positive("blend", self.blend)
        if not self.blend <= 0.5 * (self.x[-1] - self.x[0]):
            raise ParameterError("blend", self.blend, "must be <= half the profile length")

    @classmethod
    def from_csv(cls, path: str | Path, *, blend: float = 0.2) -> Profile:
        """Read two columns x [m], z [m] (comma, semicolon or blank separated).

        A first line that is not numeric is taken as a header; ``#`` starts a
        comment line.  At most :data:`MAX_POINTS` rows, |x| <= 1e6 m and
        |z| <= 1e4 m (:data:`LIMITS`).

        Raises
        ------
        ParameterFileError
            The file is missing, a folder, not text or too large
            (:func:`tmeasy_sym.files.read_text_file`).
        ParameterError
            A row that is not two finite numbers within the limits (the
            message names the file and the line), or a profile the class refuses.
        """
        rows = _read_rows(Path(path))
        return cls(
            x=tuple(r[0] for r in rows),
            z=tuple(r[1] for r in rows),
            blend=blend,
            name=Path(path).name,
        )

    def height(self, x, y):
        """Profile height [m] at (x, y) [m]."""
        x0, x1 = self.x[0], self.x[-1]
        inside = _spline(self.x, self.z)(ca.fmin(ca.fmax(x, x0), x1))
        w0 = smoothstep((x - x0) / self.blend)
        w1 = smoothstep((x1 - x) / self.blend)
        # w0, w1 and their first two derivatives vanish at the ends: C2 fade.
        faded = w0 * inside + (1.0 - w0) * self.z[0]
        return w1 * faded + (1.0 - w1) * self.z[-1]

    def feature_range(self) -> tuple[float, float]:
        """The stations [m]."""
        return (self.x[0], self.x[-1])


@cached()
def _spline(x: tuple[float, ...], z: tuple[float, ...]) -> ca.Function:
    return ca.interpolant("profile", "bspline", [list(x)], list(z))


def _read_rows(path: Path) -> list[tuple[float, float]]:
    """The (x, z) rows of a profile file, each number finite and within :data:`LIMITS`."""
    text = read_text_file(path, "road profile file")  # missing, folder, binary, too large
    lines = [(n, t.strip()) for n, t in enumerate(text.splitlines(), start=1)]
    lines = [(n, t) for n, t in lines if t and not t.startswith("#")]
    if len(lines) > MAX_POINTS + 1:
        raise ParameterError("points", str(path), f"has {len(lines)} rows, at most {MAX_POINTS}")
    rows: list[tuple[float, float]] = []
    for k, (number, line) in enumerate(lines):
        cells = [c for c in line.replace(";", ",").replace(",", " ").split() if c]
        try:
            values = [float(c) for c in cells]
        except ValueError:
            if k == 0:
                continue  # header line
            values = []
        where = f"{path} line {number}"
        if len(values) != 2:
            raise ParameterError(where, line, "must be two numbers: x, z")
        for name, value in zip("xz", values, strict=True):
            limit = LIMITS[name]
            if not (math.isfinite(value) and abs(value) <= limit):
                raise ParameterError(
                    where, line, f"{name} must be finite, |{name}| <= {limit:g} m"
                )
        rows.append((values[0], values[1]))
    return rows
