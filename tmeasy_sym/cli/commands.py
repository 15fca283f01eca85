"""The commands of ``tmeasy`` that need only this package: hill, forces, curves."""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from ..model.characteristic import force
from ..model.combined import characteristic_on_road
from ..model.functions import steady_force_function, tire_vector
from ..params.overrides import apply_overrides, parse_sets
from ..params.parameters import TireParameters
from ..params.sets import paper_quarter_car
from ..params.tires import load_tire
from ..sim.hill import hill_scenario, hill_summary, hold_linearization
from ..sim.plotting import unit_circle
from ..sim.simulation import simulate

HILL_OPTIONS = ("alpha_deg", "TD", "TBmax", "drive_start", "brake_start", "release", "end")


def register(sub, common: argparse.ArgumentParser) -> None:
    """Add ``hill``, ``forces`` and ``curves`` to the sub-parsers."""
    hill = sub.add_parser("hill", parents=[common], help="the paper's Fig. 5 maneuver")
    hill.add_argument("--plot", metavar="FILE.png")
    hill.add_argument("--csv", metavar="FILE.csv")
    hill.add_argument("--vertical", action="store_true", help="quarter car with vertical dynamics")
    hill.add_argument("--road", metavar="SPEC", help="road of the vertical car (implies it)")
    hill.set_defaults(func=run_hill)
    forces = sub.add_parser("forces", parents=[common], help="steady-state tire forces")
    forces.add_argument("--sx", type=float, required=True, help="longitudinal slip [-]")
    forces.add_argument("--sy", type=float, default=0.0, help="lateral slip [-]")
    forces.add_argument("--fz", type=float, default=None, help="wheel load [N] (default FzN)")
    forces.add_argument("--shape", choices=("cubic", "parabolic"), default=None)
    forces.set_defaults(func=run_forces)
    curves = sub.add_parser("curves", parents=[common], help="characteristics and force map")
    curves.add_argument("--plot", metavar="FILE.png")
    curves.set_defaults(func=run_curves)


def setup(args, scenario_names=()):
    """Tire, car and scenario options from ``--tire`` and ``--set``."""
    return apply_overrides(
        parse_sets(args.set),
        tire=load_tire(args.tire),
        car=paper_quarter_car(),
        scenario_names=scenario_names,
    )


def run_hill(args) -> dict:
    """Simulate the hill maneuver; print or return its summary."""
    if args.vertical or args.road:
        from .road import run_vertical_hill

        return run_vertical_hill(args)
    tire, car, options = setup(args, HILL_OPTIONS)
    result = simulate(hill_scenario(**options), tire=tire, car=car)
    summary = hill_summary(result, car)
    lin = hold_linearization(
        tire,
        car,
        alpha_deg=result.scenario.alpha_deg,
        TBmax=result.scenario.phases[2].TBmax,
    )
    summary["linearized_frequency_hz"] = lin.frequency_hz
    summary["sticking_frequency_hz"] = lin.sticking_frequency_hz
    if args.plot:
        from ..sim.plotting import plot_hill

        plot_hill(result, args.plot)
    if args.csv:
        result.write_csv(args.csv)
    if not args.json:
        for key, value in summary.items():  # None and notes where the car does not hold
            print(f"{key:28s} {value:.6g}" if isinstance(value, float) else f"{key:28s} {value}")
    return summary


def run_forces(args) -> dict:
    """Steady-state forces at the given slips (the modified normalized slips)."""
    tire, _, _ = setup(args)
    if args.shape:
        tire = dataclasses.replace(tire, shape=args.shape)
    Fz = tire.FzN if args.fz is None else args.fz
    Fx, Fy = steady_force_function(tire)(args.sx, args.sy, Fz, tire_vector(tire))
    summary = {"Fx_N": float(Fx), "Fy_N": float(Fy)}
    if not args.json:
        print(f"sx = {args.sx:g}, sy = {args.sy:g}, Fz = {Fz:g} N ({tire.shape}):")
        print(f"Fx = {summary['Fx_N']:.6g} N, Fy = {summary['Fy_N']:.6g} N")
    return summary


def characteristic_curves(tire: TireParameters, *, loads=None, n: int = 401) -> dict:
    """Pure characteristics Fx(sx), Fy(sy) at several loads [N] (spec sections 2, 3)
    and the combined-slip force map over the normalized slips (section 4)."""
    loads = loads or (
        [0.5 * tire.FzN, tire.FzN, 2 * tire.FzN] if tire.load_dependent else [tire.FzN]
    )
    slip = np.linspace(-1.0, 1.0, n)
    axes = ("x", "y") if tire.has_axis("y") else ("x", "x")
    pure = {}
    for Fz in loads:
        pure[Fz] = tuple(  # on the road: FM, sM, FS, sS times mu/mu0
            np.array(force(slip, *characteristic_on_road(tire, a, Fz), shape=tire.shape)).ravel()
            for a in axes
        )
    F = steady_force_function(tire)
    c, s = unit_circle()
    Fm = F.map(c.size)
    force_map = {}
    for level in (0.02, 0.05, 0.1, 0.2, 0.4, 1.0):
        Fx, Fy = Fm(level * c, level * s, tire.FzN, tire_vector(tire))
        force_map[level] = (np.array(Fx).ravel(), np.array(Fy).ravel())
    return {"slip": slip, "pure": pure, "map": force_map, "map_load": tire.FzN}


def run_curves(args) -> dict:
    """Compute (and plot) the characteristics; returns the maxima per load."""
    tire, _, _ = setup(args)
    curves = characteristic_curves(tire)
    if args.plot:
        from ..sim.plotting import plot_curves

        plot_curves(curves, args.plot)
    summary = {
        f"Fz_{Fz:.0f}_N": {"FxM_N": float(np.max(Fx)), "FyM_N": float(np.max(Fy))}
        for Fz, (Fx, Fy) in curves["pure"].items()
    }
    if not args.json:
        for key, value in summary.items():
            print(key, value)
    return summary
