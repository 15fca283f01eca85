"""``tmeasy parking``: the bore torque of a standing wheel, its steer loop and its creep."""

from __future__ import annotations

from ..params.overrides import apply_overrides, parse_sets
from ..params.sets import paper_quarter_car
from ..params.tires import load_tire
from ..sim.parking import PARKING_OPTIONS, ParkingScenario, simulate_parking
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
        description="A standing wheel (Omega = 0, v = 0) under load (FzN unless --set"
        " Fz=...) is steered through +-30 deg and back at 0.2 Hz for two cycles (IDAS);"
        " prints the largest bore torque, the area of the torque-steer loop of the last"
        " cycle, then the creep rate of a steering system (inertia 1 kg m^2, assumed)"
        " held by a constant torque of half the largest steady bore torque, beside its"
        " closed form (proportional to vN). Values --set may change: every field of"
        " TireParameters and the options " + ", ".join(PARKING_OPTIONS) + ".",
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
    result = simulate_parking(tire, ParkingScenario(**options))
    if args.plot:
        from ..sim.parking_plot import plot_parking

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
