"""``tmeasy vehicle``: the two-track vehicle's built-in maneuvers.

``--vehicle NAME_OR_FILE`` is a built-in vehicle (``hmmwv``, ``paper``) or a
vehicle TOML file (:mod:`tmeasy_sym.params.io_vehicle`); without ``--tire``
the vehicle runs on its own tire set (``hmmwv`` for the HMMWV, ``paper``
for four paper quarter cars).  ``--set`` takes the fields of the tire, of
:class:`~tmeasy_sym.params.vehicles.TwoTrackParameters` and the maneuver's
options (:data:`tmeasy_sym.sim.vehicle_maneuvers.OPTIONS`, plus
load_transfer_filtered, output_step and the controller gains).
"""

from __future__ import annotations

import argparse

from ..errors import SimulationError, SolverError
from ..params.overrides import apply_overrides, parse_sets
from ..params.tires import load_tire
from ..params.vehicles import load_vehicle
from ..sim.vehicle_maneuvers import COMMON_OPTIONS, OPTIONS, run_maneuver
from ..sim.vehicle_plotting import plot_vehicle
from .helptext import command_help
from .options import common_parser


def register(sub, common: argparse.ArgumentParser) -> None:
    """Add ``vehicle`` to the sub-parsers.

    It gets its own parent of the common options (:func:`~.options.common_parser`)
    whose ``--tire`` says that it defaults to the vehicle's own tire: argparse
    shares a parent's option objects among its children, so the shared
    ``common`` is not changed.
    """
    common = common_parser(
        {"tire": {"help": "tire set or file (default: the vehicle's own, e.g. hmmwv)"}}
    )
    options = "; ".join(f"{k}: {', '.join(v)}" for k, v in OPTIONS.items())
    cmd = sub.add_parser(
        "vehicle",
        parents=[common],
        help="two-track vehicle with four dynamic tires (hill, side slope, mu-split, curve)",
        **command_help(
            "Simulate a maneuver of the planar two-track vehicle with four dynamic TMeasy"
            " tires (IDAS, load transfer as a DAE) and print its summary.",
            details="--set takes the tire's and the vehicle's fields and the maneuver's"
            " options (" + options + "; every maneuver: " + ", ".join(COMMON_OPTIONS) + ").",
            outputs=(
                "maneuver, vehicle, tire, wheel_loads_N, integration_wall_time_s, inputs (what"
                " defines the maneuver: alpha_deg, beta_deg, tire_mu, mu_left, mu_right,"
                " road_mu_left, road_mu_right, v0_m_s, path, radius_m, phases with their"
                " torques, steering, ABS, driver and speed, control) and the"
                " maneuver's figures, e.g. for side-slope: lateral_creep_velocity_mm_s,"
                " closed_form_creep_velocity_mm_s, linear_creep_velocity_mm_s,"
                " relative_error_closed_form, yaw_creep_deg_per_h, creep_window_s",
            ),
            parameters=(
                "every field of the tire and of TwoTrackParameters",
                *dict.fromkeys(o for v in OPTIONS.values() for o in v),
                *COMMON_OPTIONS,
            ),
            examples=(
                "tmeasy vehicle --maneuver hill --plot vehicle.png",
                "tmeasy vehicle --maneuver side-slope --vehicle paper --json",
            ),
        ),
    )
    cmd.add_argument("--maneuver", choices=tuple(OPTIONS), required=True, help="the maneuver")
    cmd.add_argument(
        "--vehicle", default="hmmwv", metavar="NAME_OR_FILE", help="hmmwv | paper | FILE.toml"
    )
    cmd.add_argument("--plot", metavar="FILE.png", help="write the path and signals (PNG)")
    cmd.add_argument("--csv", metavar="FILE.csv", help="write t and every output as columns")
    cmd.set_defaults(func=run_vehicle, tire=None)


def vehicle_setup(args, maneuver: str):
    """Tire, vehicle and maneuver options from ``--vehicle``, ``--tire`` and ``--set``."""
    vehicle = load_vehicle(args.vehicle)
    tire = load_tire(args.tire if args.tire is not None else vehicle.tire)
    names = (*OPTIONS[maneuver], *COMMON_OPTIONS)
    return apply_overrides(parse_sets(args.set), tire=tire, car=vehicle, scenario_names=names)


def run_vehicle(args) -> dict:
    """Run the maneuver; print or return its summary (exit 3 when IDAS fails)."""

    tire, vehicle, options = vehicle_setup(args, args.maneuver)
    try:
        result, summary = run_maneuver(args.maneuver, tire=tire, vehicle=vehicle, **options)
    except SimulationError as err:
        raise SolverError(str(err)) from None
    if args.plot:
        plot_vehicle(result, args.plot)
    if args.csv:
        result.write_csv(args.csv)
    if not args.json:
        for key, value in flat(summary).items():
            print(f"{key:36s} {value:.6g}" if isinstance(value, float) else f"{key:36s} {value}")
    return summary


def flat(summary: dict, prefix: str = "") -> dict:
    """``summary`` with its nested dicts and lists of dicts as dotted keys
    (``inputs.phases[0].TD_Nm``), for the text output."""
    out = {}
    for key, value in summary.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flat(value, f"{name}."))
        elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            for i, item in enumerate(value):
                out.update(flat(item, f"{name}[{i}]."))
        else:
            out[name] = value
    return out
