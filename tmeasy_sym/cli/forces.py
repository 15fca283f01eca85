"""``tmeasy forces`` and ``tmeasy curves``: steady-state forces over the slips.

``--sx``/``--sy`` are the physical slips of the literature and of Chrono,
sx = -(vx - rD*Omega)/(rD*|Omega|) and sy = -vy/(rD*|Omega|).  At steady
rolling (vN negligible against rD*|Omega|) the model's modified normalized
slips (eqs. 4, 5) are sxN = sx/hx and syN = sy/hy, with the normalizing
factors hx, hy at the given load (docs/model/slip.md).  ``--normalized`` gives sxN,
syN directly.  The moments (``Mz_Nm``, ``Mx_Nm``, ``My_Nm``) are those of
steady rolling in the ``--rolling`` direction at the camber ``--camber-deg``
(docs/model/moments.md); ``Fy_N`` includes the camber side force
``Fy_camber_N``.  Under ``--convention chrono8`` the forces and moments are
those Chrono 8 applies (docs/model/chrono.md): the camber's bore slip lowers
Fx and Fy, no camber side force is applied (``Fy_camber_N`` = 0), Mz holds
the bore torque.  A tire without the data of a moment gives 0 for it.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..errors import ParameterError
from ..model.characteristic import force
from ..model.combined import characteristic_on_road, load_ratio, normalizing_factors_of
from ..model.functions import steady_force_function, tire_vector
from ..model.moments import steady_moments
from ..params.checks import require_range
from ..params.layout import TireStructure, TireValues
from ..params.parameters import TireParameters
from ..sim.plotting import plot_curves, unit_circle
from .options import add_convention_option, setup
from .paths import saved_figure

#: Slips of the table of ``tmeasy curves``.
TABLE_SLIPS = tuple(round(0.05 * i, 2) for i in range(21))


def normalizing_factors_at(tire: TireParameters, Fz: float) -> tuple[float, float]:
    """hx, hy of ``tire`` at the wheel load ``Fz`` [N] (1, 1 for an isotropic tire)."""
    tv = TireValues.numeric(tire)
    hx, hy = normalizing_factors_of(tv, load_ratio(tv, Fz))
    return float(hx), float(hy)


#: Largest |slip| of ``--sx``/``--sy`` (a wheel about to lock has sx -> -inf; the
#: forces are those of full sliding long before this).
MAX_SLIP = 1e6
#: Relative difference from FzN within which ``--fz`` names the nominal load of a
#: tire without load data.
LOAD_TOLERANCE = 1e-9


def check_load(args, tire: TireParameters, note) -> float:
    """The wheel load of ``--fz`` [N] (default FzN), checked against the set.

    A load above the set's validated range is refused, one below it noted
    (the characteristic is extrapolated towards zero load, where it gives no
    force).  A set without load data (the paper's) has one characteristic,
    that of its FzN: any other ``--fz`` is refused rather than answered with
    the forces of FzN (a tire at zero load has none).
    """
    if args.fz is None:
        return tire.FzN
    Fz = args.fz
    if not math.isfinite(Fz) or Fz < 0:
        raise ParameterError("--fz", Fz, "must be a finite load >= 0 N")
    lo, hi = tire.load_range
    if Fz > hi:
        raise ParameterError(
            "--fz",
            Fz,
            f"is above the validated load range [{lo:g}, {hi:g}] N of tire '{tire.name}'"
            " (set Fz_max to validate a larger range)",
        )
    if not tire.load_dependent and not math.isclose(Fz, tire.FzN, rel_tol=LOAD_TOLERANCE):
        raise ParameterError(
            "--fz",
            Fz,
            f"tire '{tire.name}' has no load data: its characteristic holds at its nominal"
            f" load FzN = {tire.FzN:.10g} N only (it would give the same forces at any load,"
            " zero included); leave --fz out or choose a set with load dependence",
        )
    if tire.load_dependent and Fz < lo:
        note(
            f"--fz = {Fz:g} N is below the validated load range [{lo:g}, {hi:g}] N of tire"
            f" '{tire.name}': its characteristic is extrapolated towards zero load"
        )
    return Fz


def register(sub, common) -> None:
    """Add ``forces`` and ``curves`` to the sub-parsers."""
    forces = sub.add_parser(
        "forces",
        parents=[common],
        help="steady-state tire forces at given slips",
        description=__doc__.split("\n\n")[1].replace("``", ""),
    )
    forces.add_argument(
        "--sx", type=float, required=True, help="longitudinal slip sx (sxN with --normalized) [-]"
    )
    forces.add_argument(
        "--sy", type=float, default=0.0, help="lateral slip sy (syN with --normalized) [-]"
    )
    _load_options(forces)
    forces.add_argument(
        "--camber-deg",
        type=float,
        default=0.0,
        help="camber angle [deg] for the camber side force and Mx (default 0)",
    )
    forces.add_argument(
        "--rolling",
        choices=("forward", "backward"),
        default="forward",
        help="rolling direction for My and the camber force (default forward)",
    )
    forces.add_argument(
        "--shape",
        choices=("cubic", "parabolic"),
        default=None,
        help="transition between maximum and sliding (default: the tire's)",
    )
    add_convention_option(forces)
    forces.set_defaults(func=run_forces)
    curves = sub.add_parser(
        "curves",
        parents=[common],
        help="characteristics, a table of Fx, Fy per load, and the force map",
        description="Pure characteristics Fx(sx), Fy(sy) at several loads (a table and, with"
        " --plot, a figure with the combined-slip force map over the normalized slips).",
    )
    curves.add_argument("--plot", metavar="FILE.png", help="write the figure (PNG)")
    curves.add_argument(
        "--normalized",
        action="store_true",
        help="table over the normalized slips sxN = sx/hx, syN = sy/hy (the figure's"
        " characteristics stay over sx, sy)",
    )
    curves.set_defaults(func=run_curves)


def _load_options(parser) -> None:
    parser.add_argument("--fz", type=float, default=None, help="wheel load [N] (default: FzN)")
    parser.add_argument(
        "--normalized",
        action="store_true",
        help="--sx, --sy are the model's normalized slips sxN, syN",
    )


def run_forces(args) -> dict:
    """Steady-state forces at the given slips (physical, or normalized)."""
    tire, _, _ = setup(args)
    if args.shape:
        if tire.convention == "chrono8" and args.shape != "parabolic":
            raise ParameterError(
                "--shape", args.shape, "convention chrono8 has Chrono's parabolic transition only"
            )
        tire = dataclasses.replace(tire, shape=args.shape)
    for option, value in (("--sx", args.sx), ("--sy", args.sy)):
        require_range(option, value, -MAX_SLIP, MAX_SLIP)
    Fz = check_load(args, tire, args.note)
    hx, hy = normalizing_factors_at(tire, Fz)
    if args.normalized:
        sxN, syN = args.sx, args.sy
        sx, sy = sxN * hx, syN * hy
    else:
        sx, sy = args.sx, args.sy
        sxN, syN = sx / hx, sy / hy
    Fx, Fy = steady_force_function(tire)(sxN, syN, Fz, tire_vector(tire))
    moments = _moments(args, tire, sxN, syN, Fz)
    forces = moments.pop("forces")
    if tire.convention == "chrono8":  # the camber's bore slip enters Chrono's forces
        Fx, Fy = forces
    shape = TireStructure.of(tire).transition  # chrono8 uses Chrono's parabolic transition
    summary = {
        "Fx_N": float(Fx),
        "Fy_N": float(Fy) + moments["Fy_camber_N"],
        "sx": sx,
        "sy": sy,
        "sxN": sxN,
        "syN": syN,
        "hx": hx,
        "hy": hy,
        "Fz_N": Fz,
        "shape": shape,
        "convention": tire.convention,
        **moments,
    }
    if not args.json:
        print(f"sx = {sx:g}, sy = {sy:g} (sxN = {sxN:g}, syN = {syN:g}; hx = {hx:.6g},", end="")
        print(f" hy = {hy:.6g}), Fz = {Fz:g} N ({shape}, {tire.convention}):")
        print(f"Fx = {summary['Fx_N']:.6g} N, Fy = {summary['Fy_N']:.6g} N")
        print(
            f"Mz = {summary['Mz_Nm']:.6g} N m, Mx = {summary['Mx_Nm']:.6g} N m,"
            f" My = {summary['My_Nm']:.6g} N m (rolling {args.rolling},"
            f" camber {args.camber_deg:g} deg)"
        )
    return summary


def _moments(args, tire: TireParameters, sxN: float, syN: float, Fz: float) -> dict:
    """Steady-rolling moments (docs/model/moments.md) for the options of ``forces``."""
    gamma = args.camber_deg
    if not math.isfinite(gamma) or abs(gamma) >= 90:
        raise ParameterError("--camber-deg", gamma, "must be a finite angle within (-90, 90) deg")
    direction = 1.0 if args.rolling == "forward" else -1.0
    out = steady_moments(TireValues.numeric(tire), sxN, syN, Fz, math.radians(gamma), direction)
    return {
        "Mz_Nm": float(out["Mz"]) + 0.0,  # no -0.0
        "Mx_Nm": float(out["Mx"]) + 0.0,
        "My_Nm": float(out["My"]) + 0.0,
        "Fy_camber_N": float(out["Fy_camber"]) + 0.0,
        "forces": (float(out["Fx"]), float(out["Fy"])),
        "trail_m": float(out["n"]) + 0.0,
        "contact_length_m": float(out["L"]),
        "camber_deg": gamma,
        "rolling": args.rolling,
    }


def default_loads(tire: TireParameters) -> list[float]:
    """FzN/2, FzN, 2*FzN for a load-dependent tire, else FzN alone [N]."""
    return [0.5 * tire.FzN, tire.FzN, 2 * tire.FzN] if tire.load_dependent else [tire.FzN]


def characteristic_curves(tire: TireParameters, *, loads=None, n: int = 401) -> dict:
    """Pure characteristics Fx(sx), Fy(sy) over the physical slips at several loads [N]
    (docs/model/characteristic.md, load.md) and the combined-slip force map over the
    normalized slips (docs/model/slip.md).

    Returns
    -------
    dict
        ``slip`` (the grid of sx = sy, [-]), ``pure`` (load -> (Fx, Fy) [N]),
        ``map`` (level of |(sxN, syN)| -> (Fx, Fy) [N]) and ``map_load`` [N].
    """
    loads = loads or default_loads(tire)
    slip = np.linspace(-1.0, 1.0, n)
    pure = {Fz: pure_forces(tire, slip, Fz) for Fz in loads}
    F = steady_force_function(tire)
    c, s = unit_circle()
    Fm = F.map(c.size)
    force_map = {}
    for level in (0.02, 0.05, 0.1, 0.2, 0.4, 1.0):
        Fx, Fy = Fm(level * c, level * s, tire.FzN, tire_vector(tire))
        force_map[level] = (np.array(Fx).ravel(), np.array(Fy).ravel())
    return {"slip": slip, "pure": pure, "map": force_map, "map_load": tire.FzN}


def pure_forces(tire: TireParameters, slip, Fz: float, *, hx: float = 1.0, hy: float = 1.0):
    """Fx(hx*slip), Fy(hy*slip) of the pure characteristics at load ``Fz`` [N]."""
    slip = np.asarray(slip, dtype=float)
    axes = ("x", "y") if tire.has_axis("y") else ("x", "x")
    shape = TireStructure.of(tire).transition
    return tuple(
        np.array(force(h * slip, *characteristic_on_road(tire, axis, Fz), shape=shape)).ravel()
        for axis, h in zip(axes, (hx, hy), strict=True)
    )


def force_table(tire: TireParameters, *, normalized: bool, loads=None) -> dict:
    """Fx, Fy per load at :data:`TABLE_SLIPS` (physical or normalized slips)."""
    loads = loads or default_loads(tire)
    table = {"slip": "sxN = syN" if normalized else "sx = sy", "slips": list(TABLE_SLIPS)}
    table["loads_N"] = list(loads)
    table["Fx_N"], table["Fy_N"] = [], []
    for Fz in loads:
        h = normalizing_factors_at(tire, Fz) if normalized else (1.0, 1.0)
        Fx, Fy = pure_forces(tire, TABLE_SLIPS, Fz, hx=h[0], hy=h[1])
        table["Fx_N"].append(Fx.tolist())
        table["Fy_N"].append(Fy.tolist())
    return table


def print_table(table: dict) -> None:
    """The table of :func:`force_table` as aligned text."""
    head = "".join(f"{f'Fx@{Fz:.0f}N':>13s}{f'Fy@{Fz:.0f}N':>13s}" for Fz in table["loads_N"])
    print(f"{table['slip']:>10s}{head}")
    for i, s in enumerate(table["slips"]):
        row = "".join(
            f"{Fx[i]:13.6g}{Fy[i]:13.6g}"
            for Fx, Fy in zip(table["Fx_N"], table["Fy_N"], strict=True)
        )
        print(f"{s:10.3g}{row}")


def run_curves(args) -> dict:
    """Compute the characteristics: print a table, plot; returns maxima and table."""
    tire, _, _ = setup(args)
    curves = characteristic_curves(tire)
    if args.plot:
        with saved_figure(args.plot) as path:
            plot_curves(curves, path)
    table = force_table(tire, normalized=args.normalized)
    summary = {
        f"Fz_{Fz:.0f}_N": {"FxM_N": float(np.max(Fx)), "FyM_N": float(np.max(Fy))}
        for Fz, (Fx, Fy) in curves["pure"].items()
    }
    summary["table"] = table
    if not args.json:
        print_table(table)
    return summary
