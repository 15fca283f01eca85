"""``tmeasy parking``: the bore torque of a standing wheel, its steer loop and its creep."""

from __future__ import annotations

from ..errors import ParameterError
from ..params.overrides import apply_overrides, parse_sets
from ..params.sets import paper_quarter_car
from ..params.tires import load_tire
from ..sim.parking import PARKING_OPTIONS, ParkingScenario, simulate_parking
from ..sim.parking_plot import plot_parking
from .helptext import command_help
from .paths import saved_figure

#: The keys of the summary, in print order.
SUMMARY_KEYS = (
    *("bore_torque_max_Nm", "loop_area_Nm_rad", "steer_amplitude_deg", "steer_creep_deg_s"),
    *("steer_creep_closed_form_deg_s", "hold_torque_Nm", "bore_torque_limit_Nm"),
    *("bore_radius_m", "patch_length_m", "Fz_N", "vN_m_s", "steer_inertia_kg_m2"),
)


def register(sub, common) -> None:
    """Add ``parking`` to the sub-parsers."""
    parking = sub.add_parser(
        "parking",
        parents=[common],
        help="bore torque of a standing wheel: steer loop and creep under a held torque",
        **command_help(
            "Compute the bore torque of a standing wheel steered through +-30 deg (its"
            " largest value and the loop area) and the creep of a steering held by a"
            " constant torque, beside its closed form.",
            details="A standing wheel (Omega = 0, v = 0) under load (FzN unless --set"
            " Fz=...) is steered through +-30 deg and back at 0.2 Hz for two cycles (IDAS);"
            " the steering system (inertia 1 kg m^2, assumed) is then held by a constant"
            " torque of half the largest steady bore torque; its creep rate is proportional"
            " to vN.",
            outputs=(*SUMMARY_KEYS, "tire", "assumed"),
            parameters=("every TireParameters field", *PARKING_OPTIONS),
            examples=("tmeasy parking --plot parking.png", "tmeasy parking --set vN=0.02 --json"),
        ),
    )
    parking.add_argument("--plot", metavar="FILE.png", help="write the loop and creep figure")
    parking.set_defaults(func=run_parking)


def run_parking(args) -> dict:
    """Simulate the parking maneuver; print or return its figures."""
    tire, _, options = apply_overrides(
        parse_sets(args.set),
        tire=load_tire(args.tire),
        car=paper_quarter_car(),
        scenario_names=PARKING_OPTIONS,
    )
    scenario = ParkingScenario(**options)
    _check_load(tire, tire.FzN if scenario.Fz is None else scenario.Fz, args.note)
    result = simulate_parking(tire, scenario)
    if args.plot:
        with saved_figure(args.plot) as path:
            plot_parking(result, path)
    summary = {key: result.figures[key] for key in SUMMARY_KEYS}
    summary["tire"] = tire.name
    summary["assumed"] = list(tire.assumed)
    if not args.json:
        for key in SUMMARY_KEYS:
            print(f"{key:30s} {summary[key]:.6g}")
        if tire.assumed:
            print(f"{'assumed values of the tire':30s} {', '.join(tire.assumed)}")
    return summary


def _check_load(tire, Fz: float, note) -> None:
    """Refuse a load above the set's validated range; a note below it (as ``forces``)."""
    lo, hi = tire.load_range
    if Fz > hi:
        raise ParameterError(
            "Fz",
            Fz,
            f"is above the validated load range [{lo:g}, {hi:g}] N of tire '{tire.name}'"
            " (set Fz_max to validate a larger range)",
        )
    if tire.load_dependent and Fz < lo:
        note(
            f"Fz = {Fz:g} N is below the validated load range [{lo:g}, {hi:g}] N of tire"
            f" '{tire.name}': its characteristic is extrapolated towards zero load"
        )
