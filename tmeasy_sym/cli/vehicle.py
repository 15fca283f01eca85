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

from ..errors import SolverError
from ..params.overrides import apply_overrides, parse_sets
from ..params.tires import load_tire
from ..params.vehicles import load_vehicle
from ..sim.vehicle_maneuvers import COMMON_OPTIONS, OPTIONS, run_maneuver


def register(sub, common: argparse.ArgumentParser) -> None:
    """Add ``vehicle`` to the sub-parsers.

    It gets its own copy of the common options (``common_parser()``), whose
    ``--tire`` defaults to None (the vehicle's own tire): argparse shares a
    parent's option objects among its children, so changing the default on
    ``common`` would change it for every command.
    """
    from .main import common_parser

    common = common_parser()
    for action in common._actions:  # this copy's own --tire: the vehicle's tire by default
        if action.dest == "tire":
            action.help = "tire set or file (default: the vehicle's own, e.g. hmmwv)"
    options = "; ".join(f"{k}: {', '.join(v)}" for k, v in OPTIONS.items())
    cmd = sub.add_parser(
        "vehicle",
        parents=[common],
        help="two-track vehicle with four dynamic tires (hill, side slope, mu-split, curve)",
        description="Simulate a maneuver of the planar two-track vehicle with four dynamic"
        " TMeasy tires (IDAS, load transfer as a DAE); prints the summary. --set takes the"
        " tire's and the vehicle's fields and the maneuver's options (" + options + "; every"
        " maneuver: " + ", ".join(COMMON_OPTIONS) + ").",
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
    from ..errors import SimulationError

    tire, vehicle, options = vehicle_setup(args, args.maneuver)
    try:
        result, summary = run_maneuver(args.maneuver, tire=tire, vehicle=vehicle, **options)
    except SimulationError as err:
        raise SolverError(str(err)) from None
    if args.plot:
        from ..sim.vehicle_plotting import plot_vehicle

        plot_vehicle(result, args.plot)
    if args.csv:
        result.write_csv(args.csv)
    if not args.json:
        for key, value in summary.items():
            print(f"{key:36s} {value:.6g}" if isinstance(value, float) else f"{key:36s} {value}")
    return summary
