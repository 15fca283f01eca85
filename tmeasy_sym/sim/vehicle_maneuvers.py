"""The built-in maneuvers of the two-track vehicle (``tmeasy vehicle --maneuver NAME``).

- ``hill``: the paper's Fig. 5 program (:mod:`.hill`) on all four wheels, up
  the 15 deg slope: roll back, drive, brake and hold, release.  The torques
  of each wheel are the quarter car's, scaled by the wheel's grip
  rS*FxM(Fz) against the paper's r*FxM = 960 N m (so the paper vehicle gets
  exactly 932.8 N m and 2000 N m), the brake limited to the vehicle's TBmax.
- ``side-slope``: parked across a side slope (beta = 15 deg), every brake
  holding with the vehicle's TBmax; the vehicle creeps downhill.
- ``mu-split-abs``: straight braking from v0 on a road with the friction
  factors mu_left and mu_right, ABS on every wheel, the driver holding the lane.
- ``curve``: a steady left turn of radius R at v0 (driver and speed
  controller), then ABS braking in the turn to stand-still.

Each maneuver is a :class:`~tmeasy_sym.sim.vehicle_simulation.VehicleScenario`
built from keyword options (:data:`OPTIONS`); its summary is computed by
:mod:`.vehicle_summary`, and its ``inputs`` (:func:`maneuver_inputs`) are the
values that define the scenario that ran: slopes, friction left and right,
start speed, path, every phase's torques, steering, ABS, driver and speed,
the controller's values.
"""

from __future__ import annotations

import math
from dataclasses import replace

from ..errors import ParameterError
from ..laws.vehicle_loads import LEFT, WHEELS, wheel_positions
from ..model.combined import characteristic_on_road, normalizing_factors
from ..model.vehicle import STATES
from ..params.checks import require_range
from ..params.parameters import TireParameters
from ..params.sets.rill_hirschberg_2009 import ALPHA_DEG
from ..params.vehicles import TwoTrackParameters
from . import vehicle_summary as summaries
from .hill import BRAKE_CAPACITY, BRAKE_START, DRIVE_START, DRIVE_TORQUE, END, RELEASE
from .vehicle_simulation import DEFAULT_CONTROL, VehiclePhase, VehicleScenario, simulate_vehicle

#: The paper's r*FxM [N m], the grip the hill program's torques were chosen for.
PAPER_GRIP = 0.3 * 3200.0

#: Keyword options of each maneuver with their defaults (what ``--set`` may change).
OPTIONS: dict[str, dict[str, float]] = {
    "hill": {"alpha_deg": ALPHA_DEG, "brake_start": BRAKE_START, "release": RELEASE, "end": END},
    "side-slope": {"beta_deg": 15.0, "duration": 60.0},
    "mu-split-abs": {"v0": 20.0, "mu_left": 0.8, "mu_right": 0.2},
    "curve": {"v0": 15.0, "radius": 100.0, "turn_time": 3.0, "mu_left": 1.0, "mu_right": 1.0},
}
#: Range (lo, hi, unit) of each maneuver option: lo < value <= hi (lo <= value for
#: the slopes), so that no option asks for an impossible road or unbounded work.
OPTION_RANGES: dict[str, tuple[float, float, str]] = {
    "alpha_deg": (-59.0, 59.0, "deg"),
    "beta_deg": (-59.0, 59.0, "deg"),
    "brake_start": (0.0, 1e4, "s"),
    "release": (0.0, 1e4, "s"),
    "end": (0.0, 1e4, "s"),
    "duration": (0.0, 1e4, "s"),
    "v0": (0.0, 70.0, "m/s"),
    "mu_left": (0.0, 2.0, ""),
    "mu_right": (0.0, 2.0, ""),
    "radius": (0.0, 1e5, "m"),
    "turn_time": (0.0, 100.0, "s"),
    "output_step": (0.0, 1.0, "s"),
}
SIGNED_OPTIONS = ("alpha_deg", "beta_deg")
#: Controller gains every maneuver takes (:data:`~tmeasy_sym.sim.vehicle_control.CONTROL`).
CONTROL_OPTIONS = ("bandwidth", "k_y", "k_psi", "k_r", "k_v")
COMMON_OPTIONS = ("load_transfer_filtered", "output_step", *CONTROL_OPTIONS)


def rolling_state(vehicle: TwoTrackParameters, v0: float, yaw_rate: float = 0.0) -> tuple:
    """Start state: vx = v0, yaw rate r, each wheel rolling freely, tires undeflected
    (xe, ye and psie 0)."""
    Omegas = [(v0 - yaw_rate * yi) / vehicle.rD for _, yi in wheel_positions(_values(vehicle))]
    state = (0.0, 0.0, 0.0, v0, 0.0, yaw_rate, *Omegas)
    return state + (0.0,) * (len(STATES) - len(state))


def _values(vehicle: TwoTrackParameters) -> dict:
    return {n: getattr(vehicle, n) for n in vehicle.model_names()}


def peak_slip_targets(
    tire: TireParameters, vehicle: TwoTrackParameters, mu_left: float, mu_right: float
) -> dict[str, float]:
    """ABS targets sxN = -sxM/hx of each wheel at its static load on its side's road [-]."""
    out = {}
    for i, (w, Fz) in enumerate(zip(WHEELS, vehicle.static_loads(), strict=True)):
        road = replace(tire, mu=tire.mu * (mu_left if LEFT[i] else mu_right))
        cx = characteristic_on_road(road, "x", Fz)
        hx = 1.0  # an isotropic tire has hx = hy = 1
        if road.has_axis("y"):
            hx = normalizing_factors(cx, characteristic_on_road(road, "y", Fz))[0]
        out[f"s_target_{w}"] = -cx[2] / hx
    return out


def hill_torques(tire: TireParameters, vehicle: TwoTrackParameters, alpha_deg: float):
    """(TD, TBmax) of each wheel for the hill program [N m] (module docstring)."""
    Fz = min(vehicle.static_loads(math.radians(alpha_deg)))
    scale = vehicle.rS * tire.characteristic_at("x", Fz)[1] * tire.mu / tire.mu0 / PAPER_GRIP
    return DRIVE_TORQUE * scale, min(BRAKE_CAPACITY * scale, vehicle.TBmax)


def maneuver(
    name: str, *, tire: TireParameters, vehicle: TwoTrackParameters, **options
) -> VehicleScenario:
    """The built-in maneuver ``name`` with keyword ``options`` (:data:`OPTIONS`).

    ``load_transfer_filtered=1`` selects the filtered load transfer,
    ``output_step`` the output grid [s] (default 0.005), and the gains of
    :data:`CONTROL_OPTIONS` replace those of
    :data:`~tmeasy_sym.sim.vehicle_simulation.DEFAULT_CONTROL`.

    Raises
    ------
    ParameterError
        An unknown maneuver or option, or an option outside its range
        (:data:`OPTION_RANGES`).
    """
    if name not in OPTIONS:
        raise ParameterError("maneuver", name, f"must be one of {', '.join(OPTIONS)}")
    known = set(OPTIONS[name]) | set(COMMON_OPTIONS)
    for key in options:
        if key not in known:
            raise ParameterError(key, options[key], f"is not an option of '{name}'; known:"
                                 f" {', '.join(sorted(known))}")  # fmt: skip
    values = {**OPTIONS[name], **options}
    for key, value in values.items():
        if key in OPTION_RANGES:
            lo, hi, unit = OPTION_RANGES[key]
            require_range(key, value, lo, hi, unit, lo_open=key not in SIGNED_OPTIONS)
    form = "filtered" if values.pop("load_transfer_filtered", 0.0) else "dae"
    common = {"load_transfer": form, "output_step": values.pop("output_step", 0.005)}
    gains = {k: float(values.pop(k)) for k in CONTROL_OPTIONS if k in values}
    build = {"hill": _hill, "side-slope": _side_slope, "mu-split-abs": _mu_split, "curve": _curve}
    scenario = build[name](tire, vehicle, common, **values)
    return replace(scenario, control={**scenario.control, **gains}) if gains else scenario


def _hill(tire, vehicle, common, *, alpha_deg, brake_start, release, end):
    TD, TBmax = hill_torques(tire, vehicle, alpha_deg)
    times = (("drive_start", DRIVE_START), ("brake_start", brake_start), ("release", release))
    for (before, earlier), (name, value) in zip(times, (*times[1:], ("end", end)), strict=True):
        if not earlier < value:
            raise ParameterError(name, value, f"must be > {before} = {earlier:g} s")
    phases = (
        VehiclePhase(label="roll back", duration=DRIVE_START),
        VehiclePhase(label="drive", duration=brake_start - DRIVE_START, TD=TD),
        VehiclePhase(label="brake and hold", duration=release - brake_start, TBmax=TBmax),
        VehiclePhase(label="release", duration=end - release),
    )
    return VehicleScenario(
        name="hill", phases=phases, alpha_deg=alpha_deg, x0=(0.0,) * len(STATES), **common
    )


def _side_slope(tire, vehicle, common, *, beta_deg, duration):
    phase = VehiclePhase(label="parked", duration=duration, TBmax=vehicle.TBmax)
    return VehicleScenario(
        name="side-slope", phases=(phase,), beta_deg=beta_deg, x0=(0.0,) * len(STATES), **common
    )


def _mu_split(tire, vehicle, common, *, v0, mu_left, mu_right):
    _positive(v0=v0)
    phase = VehiclePhase(
        label="brake", duration=_horizon(v0, tire, min(mu_left, mu_right), vehicle.g),
        abs=True, driver=True, until_stop=True,
    )  # fmt: skip
    return VehicleScenario(
        name="mu-split-abs",
        phases=(phase,),
        mu_left=mu_left,
        mu_right=mu_right,
        control=peak_slip_targets(tire, vehicle, mu_left, mu_right),
        x0=rolling_state(vehicle, v0),
        **common,
    )


def _curve(tire, vehicle, common, *, v0, radius, turn_time, mu_left, mu_right):
    _positive(v0=v0, radius=radius, turn_time=turn_time)
    phases = (
        VehiclePhase(label="turn", duration=turn_time, driver=True, speed=v0),
        VehiclePhase(
            label="brake", duration=_horizon(v0, tire, min(mu_left, mu_right), vehicle.g),
            abs=True, driver=True, until_stop=True,
        ),
    )  # fmt: skip
    return VehicleScenario(
        name="curve",
        phases=phases,
        mu_left=mu_left,
        mu_right=mu_right,
        path="circle",
        radius=radius,
        control=peak_slip_targets(tire, vehicle, mu_left, mu_right),
        x0=rolling_state(vehicle, v0, v0 / radius),
        **common,
    )


def _horizon(v0: float, tire: TireParameters, factor: float, g: float) -> float:
    """Give-up time [s]: three times the stop at the sliding friction of the worse side, + 2 s."""
    grip = factor * tire.mu / tire.mu0 * tire.FxS / tire.FzN
    return 3.0 * v0 / (grip * g) + 2.0


def _positive(**values) -> None:
    for name, value in values.items():
        if not value > 0:
            raise ParameterError(name, value, "must be > 0")


def maneuver_inputs(scenario: VehicleScenario, tire: TireParameters) -> dict:
    """The values that define ``scenario`` (its options after the defaults), JSON-able.

    ``mu_left``, ``mu_right`` are the factors on the tire's road friction
    ``tire_mu``; ``road_mu_left``, ``road_mu_right`` their products, the
    friction of each side.  ``phases`` lists each phase's duration, torques
    per wheel (``TD_Nm``, ``TBmax_Nm``, at the start and end), open-loop
    steering (``delta_deg``), ``abs``, ``driver`` (closed-loop steering along
    the path), ``speed_m_s`` (the speed controller's set point, or None) and
    ``until_stop``; ``control`` the controller's values (ABS slip targets,
    driver and speed gains).
    """

    def ramp(start, end, scale=1.0):
        return [start * scale, (start if end is None else end) * scale]

    phases = [
        {
            "label": p.label,
            "duration_s": p.duration,
            "TD_Nm": ramp(p.TD, p.TD_end),
            "TBmax_Nm": ramp(p.TBmax, p.TBmax_end),
            "delta_deg": ramp(p.delta, p.delta_end, math.degrees(1.0)),
            "abs": p.abs,
            "driver": p.driver,
            "speed_m_s": p.speed,
            "until_stop": p.until_stop,
        }
        for p in scenario.phases
    ]
    start = dict(zip(STATES, scenario.x0, strict=True))
    return {
        "alpha_deg": scenario.alpha_deg,
        "beta_deg": scenario.beta_deg,
        "tire_mu": tire.mu,
        "mu_left": scenario.mu_left,
        "mu_right": scenario.mu_right,
        "road_mu_left": tire.mu * scenario.mu_left,
        "road_mu_right": tire.mu * scenario.mu_right,
        "v0_m_s": start["vx"],
        "yaw_rate0_deg_s": math.degrees(start["r"]),
        "path": scenario.path,
        "radius_m": scenario.radius if scenario.path == "circle" else None,
        "phases": phases,
        "control": {**DEFAULT_CONTROL, **scenario.control},
        "output_step_s": scenario.output_step,
        "load_transfer": scenario.load_transfer,
    }


def run_maneuver(
    name: str, *, tire: TireParameters, vehicle: TwoTrackParameters, options=None, **kw
):
    """Simulate the built-in maneuver ``name`` and summarize it.

    Parameters
    ----------
    name : str
        One of :data:`OPTIONS`.
    tire, vehicle : parameters
    options : IntegratorOptions, optional
    **kw : the maneuver's keyword options (:func:`maneuver`)

    Returns
    -------
    (VehicleResult, dict)
        The simulation and its figures (:mod:`.vehicle_summary`), with the
        maneuver's defining values under ``"inputs"`` (:func:`maneuver_inputs`); the hill
        of a vehicle that is four quarter cars (h = 0, a = b, rD = rS) also
        gives its differences from the quarter car on the same program.

    Raises
    ------
    SimulationError
        IDAS failed.
    """
    scenario = maneuver(name, tire=tire, vehicle=vehicle, **kw)
    result = simulate_vehicle(scenario, tire=tire, vehicle=vehicle, options=options)
    if name == "hill":
        summary = summaries.hill_summary(result)
        if summaries.equal_loads(vehicle, tire):
            summary.update(summaries.quarter_car_comparison(result, tire, vehicle))
    elif name == "side-slope":
        summary = summaries.side_slope_summary(result, tire, vehicle)
    else:
        summary = summaries.braking_summary(result)
    if name == "curve":
        summary.update(summaries.turn_summary(result))
    summary = {"maneuver": name, "vehicle": vehicle.name, "tire": tire.name, **summary}
    summary["load_transfer"] = scenario.load_transfer
    summary["inputs"] = maneuver_inputs(scenario, tire)
    return result, summary


#: Names of the public face (``tm.vehicle_maneuver``, ``tm.run_vehicle_maneuver``).
vehicle_maneuver = maneuver
run_vehicle_maneuver = run_maneuver
