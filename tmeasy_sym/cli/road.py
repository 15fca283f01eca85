"""Commands ``tmeasy contact`` and ``tmeasy ride``, and ``tmeasy hill --vertical``.

``contact --road SPEC`` pushes a wheel along the road (see
:mod:`tmeasy_sym.road.contact_sweep`) and reports how the four-point contact
smooths it; ``ride --maneuver NAME`` runs a built-in maneuver of the
vertical quarter car (:mod:`tmeasy_sym.sim.vertical_scenarios`); ``hill
--vertical [--road SPEC]`` runs the paper's Fig. 5 program with the
vertical car (:func:`run_vertical_hill`, called from ``tmeasy hill``).
SPEC is the road mini-language of :mod:`tmeasy_sym.road.spec`.

With ``--tire paper`` (the default) these commands use the paper's tire with
the assumed vertical data of
:mod:`tmeasy_sym.params.sets.rill_hirschberg_2009_vertical`; any other
tire needs cz1 and cz2 (``--set cz1=... --set cz2=...``).
"""

from __future__ import annotations

import argparse
import inspect

import numpy as np

from ..files import atomic_write
from ..model.vertical_car import VerticalCarParameters
from ..params.layout import TireValues
from ..params.overrides import apply_overrides, parse_sets
from ..params.parameters import TireParameters
from ..params.sets import rill_hirschberg_2009_vertical as vertical_set
from ..params.sets.rill_hirschberg_2009 import ALPHA_DEG
from ..params.tires import load_tire
from ..road.contact import ContactOptions, point_spacing
from ..road.contact_sweep import contact_sweep, tilt_range
from ..road.plotting import plot_contact_sweep, plot_vertical
from ..road.spec import parse_road
from ..road.surfaces import Plane
from ..sim.hill import check_holdable, hill_scenario, hill_summary
from ..sim.plotting import plot_hill
from ..sim.vertical_scenarios import MANEUVERS, airborne_summary, maneuver
from ..sim.vertical_simulation import simulate_vertical
from .helptext import command_help
from .options import HILL_OPTIONS, apply_convention
from .paths import saved_figure

ROAD_HELP = (
    "road: flat | slope:DEG | ramp:H,L@X | step:H[,W]@X | bump:H,L@X | sine:A,WL | points:F"
)


def register(sub, common: argparse.ArgumentParser) -> None:
    """Add ``contact`` and ``ride`` to the sub-parsers."""
    contact = sub.add_parser(
        "contact",
        parents=[common],
        help="contact geometry on a road",
        **command_help(
            "Push a wheel along a road and report how the four-point contact smooths it"
            " (contact point, track normal, tilt range).",
            details="--tire paper uses the paper's tire with assumed vertical data; any other"
            " tire needs cz1 and cz2. " + ROAD_HELP + ", joined with +.",
            outputs=(
                "road",
                "dx_m",
                "dy_m",
                "centre_height_m",
                "x_range_m",
                "tilt_range_m",
                "tilt_length_m",
                "max_track_normal_angle_deg",
                "max_road_angle_deg",
                "contact_z_range_m",
                "dz_range_m",
                "raw_dz_range_m",
            ),
            parameters=("every TireParameters field",),
            examples=(
                "tmeasy contact --road bump:0.05,0.5@1 --plot contact.png",
                "tmeasy contact --road step:0.03@1 --json",
            ),
        ),
    )
    contact.add_argument("--road", required=True, metavar="SPEC", help=ROAD_HELP)
    contact.add_argument("--plot", metavar="FILE.png", help="write the sweep's figure (PNG)")
    contact.add_argument("--csv", metavar="FILE.csv", help="write the sweep's columns")
    contact.add_argument(
        "--start", type=float, help="first wheel centre x [m] (default: before the features)"
    )
    contact.add_argument(
        "--end", type=float, help="last wheel centre x [m] (default: after the features)"
    )
    contact.add_argument("--points", type=int, default=1201, help="number of positions")
    contact.add_argument(
        "--height",
        type=float,
        help="centre above the base plane [m] (default: loaded radius at FzN)",
    )
    contact.add_argument("--camber", type=float, default=0.0, help="camber [deg]")
    contact.set_defaults(func=run)
    ride = sub.add_parser(
        "ride",
        parents=[common],
        help="vertical quarter car maneuvers",
        **command_help(
            "Simulate a built-in maneuver of the quarter car with vertical dynamics on a road"
            " (" + ", ".join(MANEUVERS) + ") and report its flights and wheel loads.",
            details="--set takes tire and vertical-car values and the keyword options of the"
            " maneuver.",
            outputs=(
                "maneuver",
                "airborne_s",
                "flights",
                "liftoff_s",
                "landing_s",
                "peak_Fz_N",
                "peak_Fz_landing_N",
                "min_Fz_N",
                "finite",
                "idas_steps",
                "integration_wall_time_s",
                "build_wall_time_s",
            ),
            parameters=(
                "every TireParameters and VerticalCarParameters field",
                "the maneuver's keyword options",
            ),
            examples=("tmeasy ride --maneuver jump --plot ride.png", "tmeasy ride --json"),
        ),
    )
    ride.add_argument(
        "--maneuver", choices=tuple(MANEUVERS), default="jump", help="the maneuver to run"
    )
    ride.add_argument("--plot", metavar="FILE.png", help="write the maneuver's figure (PNG)")
    ride.add_argument("--csv", metavar="FILE.csv", help="write t and every output as columns")
    ride.set_defaults(func=run_ride)


def vertical_setup(args, scenario_names=()) -> tuple[TireParameters, VerticalCarParameters, dict]:
    """Tire, vertical car and scenario options from ``--tire``, ``--set``, ``--convention``."""
    tire = vertical_set.tire() if args.tire == "paper" else load_tire(args.tire)
    tire, car, options = apply_overrides(
        parse_sets(args.set), tire=tire, car=vertical_set.car(), scenario_names=scenario_names
    )
    return apply_convention(args, tire), car, options


def _sweep_range(args, road, dx: float) -> tuple[float, float]:
    span = road.feature_range()
    margin = max(0.25, 3.0 * dx)
    lo, hi = (0.0, 2.0) if span is None else (span[0] - margin, span[1] + margin)
    return (lo if args.start is None else args.start, hi if args.end is None else args.end)


def run(args) -> dict:
    """``tmeasy contact``: sweep a wheel along the road; print or return the summary."""
    road = parse_road(args.road)
    tire, _, _ = vertical_setup(args)
    dx = float(point_spacing(TireValues.numeric(tire), ContactOptions())[0])
    start, end = _sweep_range(args, road, dx)
    sweep = contact_sweep(
        road,
        tire,
        start=start,
        end=end,
        points=args.points,
        height=args.height,
        camber_deg=args.camber,
    )
    summary = _sweep_summary(args.road, sweep, tilt_range(sweep))
    if args.plot:
        with saved_figure(args.plot) as path:
            plot_contact_sweep(sweep, path, title=f"on '{args.road}'")
    if args.csv:
        _write_columns(args.csv, {k: v for k, v in sweep.items() if np.ndim(v) == 1})
    if not args.json:
        _print(summary)
    return summary


def _sweep_summary(spec: str, sweep: dict, tilt) -> dict:
    angle, raw = sweep["track normal angle [deg]"], sweep["road angle [deg]"]
    return {
        "road": spec,
        "dx_m": sweep["dx [m]"],
        "dy_m": sweep["dy [m]"],
        "centre_height_m": sweep["height [m]"],
        "x_range_m": [float(sweep["x [m]"][0]), float(sweep["x [m]"][-1])],
        "tilt_range_m": None if tilt is None else list(tilt),
        "tilt_length_m": None if tilt is None else tilt[1] - tilt[0],
        "max_track_normal_angle_deg": float(np.max(np.abs(angle))),
        "max_road_angle_deg": float(np.max(np.abs(raw))),
        "contact_z_range_m": [float(np.min(sweep["Q z [m]"])), float(np.max(sweep["Q z [m]"]))],
        "dz_range_m": [float(np.min(sweep["dz [m]"])), float(np.max(sweep["dz [m]"]))],
        "raw_dz_range_m": [float(np.min(sweep["raw dz [m]"])), float(np.max(sweep["raw dz [m]"]))],
    }


def _print(summary: dict) -> None:
    for key, value in summary.items():
        if isinstance(value, float):
            value = f"{value:.6g}"
        elif isinstance(value, list):
            value = ", ".join(f"{v:.6g}" for v in value)
        print(f"{key:28s} {value}")


def _write_columns(path, columns: dict) -> None:
    names = list(columns)
    data = np.column_stack([columns[n] for n in names])
    with atomic_write(path) as handle:
        np.savetxt(handle, data, delimiter=",", header=",".join(names), comments="")


def run_ride(args) -> dict:
    """``tmeasy ride``: a built-in maneuver of the vertical quarter car."""
    names = tuple(inspect.signature(MANEUVERS[args.maneuver]).parameters)
    if args.maneuver == "hill-bump":
        names = names[:-1] + HILL_OPTIONS
    tire, car, options = vertical_setup(args, names)
    m = maneuver(args.maneuver, **options)
    result = simulate_vertical(
        m.scenario, m.road, tire=tire, car=car, rolling_start=m.rolling_start
    )
    summary = {"maneuver": m.name, **airborne_summary(result), **_effort(result)}
    if m.name == "hill-bump":
        summary.update(hill_summary(result, car))
    _outputs(args, result, summary)
    return summary


def _effort(result) -> dict:
    steps = sum(p.get("nsteps", 0) for p in result.stats["phases"])
    return {
        "idas_steps": steps,
        "integration_wall_time_s": result.stats["wall_time_s"],
        "build_wall_time_s": result.stats["build_wall_time_s"],
    }


def _outputs(args, result, summary: dict, *, hill: bool = False) -> None:
    if args.plot:
        if hill:
            with saved_figure(args.plot) as path:
                plot_hill(result, path)
        else:
            with saved_figure(args.plot) as path:
                plot_vertical(result, path)
    if args.csv:
        result.write_csv(args.csv)
    if not args.json:
        _print(summary)


def hill_road(spec: str | None, options: dict):
    """The road of ``hill --vertical`` and its spec as run (:func:`run_vertical_hill`);
    sets ``options["alpha_deg"]`` where it is not given."""
    road = None if spec is None else parse_road(spec)
    parts = () if road is None else getattr(road, "parts", (road,))
    if any(isinstance(part, Plane) for part in parts):  # the road gives the slope
        options.setdefault("alpha_deg", road.base_slope_deg)
        return road, spec
    alpha = options.setdefault("alpha_deg", ALPHA_DEG)
    plane = Plane(slope_deg=alpha)
    if road is None:
        return plane, f"slope:{alpha:g}"
    return plane + road, f"slope:{alpha:g}+{spec}"  # the profile lies on the hill


def run_vertical_hill(args) -> dict:
    """``tmeasy hill --vertical [--road SPEC]``: Fig. 5 with the vertical quarter car.

    The road is the plane of the scenario's slope (``alpha_deg``, default
    15 deg) with the terms of ``--road`` on top of it (their heights add, as
    ``slope:15+bump:...`` does), so ``--road bump:0.02,1@25`` is a bump on the
    hill.  A ``--road`` with a plane term (``slope:DEG`` or ``flat``) gives the
    slope itself: ``alpha_deg`` defaults to it and ``--set alpha_deg`` must
    agree.  The summary says which road ran (``road``, ``road_slope_deg``).
    """
    tire, car, options = vertical_setup(args, HILL_OPTIONS)
    road, spec = hill_road(args.road, options)
    scenario = hill_scenario(**options)
    check_holdable(tire, car, alpha_deg=scenario.alpha_deg, TBmax=scenario.phases[2].TBmax)
    result = simulate_vertical(scenario, road, tire=tire, car=car)
    summary = {**hill_summary(result, car), **airborne_summary(result), **_effort(result)}
    summary.update(road=spec, road_slope_deg=road.base_slope_deg)
    _outputs(args, result, summary, hill=True)
    return summary
