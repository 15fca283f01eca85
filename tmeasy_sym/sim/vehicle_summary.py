"""Figures of the vehicle maneuvers, and the closed form of the side-slope creep.

Creep on the side slope (docs/model/vehicle.md#creep-on-a-side-slope): with
the wheels held (Omega = 0) the transport velocities are vTx = vTy = vN
(eq. 19 at Omega = 0), and in the steady creep the deflections are constant,
so eqs. 20 and 21 give Fx = cx*xe = f*sxN and Fy = cy*ye = f*syN with the
slips sxN = -vcx/vN, syN = -vcy/vN of the contact velocities: each tire
carries its steady force F(s) at the slip of its creep velocity divided by
vN.  The creep (vx, vy, r) of the rigid vehicle then solves the three
force and moment balances

    sum Fx_i + m*gx = 0,   sum Fy_i + m*gy = 0,   sum (x_i*Fy_i - y_i*Fx_i) = 0,

with vcx_i = vx - r*y_i, vcy_i = vy + r*x_i, and in the moment balance
the tires' aligning torques -n_i*Fy_i (the trail at the slip hy*syN) and,
where the tire has them, their steady bore torques RB*f*sB at the patch's
turn rate r (sB = -RB*r/vN at Omega = 0: :mod:`~tmeasy_sym.model.bore`,
its deflection at rest).  The slips, not the velocities,
are fixed by the loads, so the creep velocity is proportional to vN.  To
first order in the slip (F = dF0*s, the combined initial slope dFy0*hy in
the lateral direction) and without yaw, the lateral creep is

    vy = vN * m*g*cos(alpha)*sin(beta) / sum_i dFy0(Fz_i)*hy_i.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from ..laws.vehicle_loads import WHEELS, gravity_in_body, wheel_positions
from ..model.bore import bore_state_derivatives, has_bore
from ..model.combined import characteristic_on_road, normalizing_factors, steady_state_forces
from ..model.moments import contact_length, steady_moments
from ..params.layout import TireValues
from ..params.parameters import QuarterCarParameters
from .hill import hill_scenario
from .scenario import phase_start as scenario_phase_start
from .simulation import simulate
from .vehicle_simulation import VehicleResult


def stop_time(result: VehicleResult, after: float = 0.0) -> float | None:
    """First time after ``after`` [s] where vx <= 0, interpolated; None if it never stops."""
    t, vx = result.t, result.outputs["vx [m/s]"]
    k = np.nonzero((t > after) & (vx <= 0.0))[0]
    if k.size == 0:
        return None
    i = int(k[0])
    return float(t[i - 1] - vx[i - 1] * (t[i] - t[i - 1]) / (vx[i] - vx[i - 1]))


def path_length(result: VehicleResult, start: float, end: float) -> float:
    """Distance travelled between ``start`` and ``end`` [m] (the speed integrated)."""
    t, v = result.t, result.outputs["speed [m/s]"]
    grid = np.concatenate([[start], t[(t > start) & (t < end)], [end]])
    return float(np.trapezoid(np.interp(grid, t, v), grid))


def _window(result: VehicleResult, start: float, end: float, name: str) -> np.ndarray:
    m = (result.t >= start) & (result.t <= end)
    return result.outputs[name][m]


def _max_deg(values: np.ndarray) -> float:
    return float(np.degrees(np.abs(values)).max())


def phase_start(result: VehicleResult, label: str) -> float:
    """Start time [s] of the phase ``label`` of the result's scenario
    (:func:`tmeasy_sym.sim.scenario.phase_start`)."""
    return scenario_phase_start(result.scenario, label)


def braking_summary(result: VehicleResult, brake_label: str = "brake") -> dict:
    """Stop figures of a braking maneuver, from the brake onset to the first vx <= 0."""
    t0 = phase_start(result, brake_label)
    ts = stop_time(result, t0)
    end = result.t[-1] if ts is None else ts
    e_y = np.abs(_window(result, t0, end, "e_y [m]"))
    return {
        "stopped": ts is not None,
        "stopping_distance_m": path_length(result, t0, end) if ts is not None else None,
        "stopping_time_s": None if ts is None else ts - t0,
        "max_lateral_offset_m": float(e_y.max()),
        "lateral_offset_at_stop_m": result.at("e_y [m]", end),
        "max_yaw_rate_deg_s": float(
            np.degrees(np.abs(_window(result, t0, end, "r [rad/s]"))).max()
        ),
        "max_steer_deg": float(np.degrees(np.abs(_window(result, t0, end, "delta [rad]"))).max()),
        "speed_at_brake_m_s": result.at("speed [m/s]", t0),
        "integration_wall_time_s": float(result.stats["wall_time_s"]),
    }


def turn_summary(result: VehicleResult, turn_label: str = "turn") -> dict:
    """The steady turn before the brake: lateral acceleration, steering, offset."""
    t0, t1 = phase_start(result, turn_label), phase_start(result, "brake")
    return {
        "turn_lateral_acceleration_m_s2": result.at("ay [m/s^2]", t1),
        "turn_steer_deg": math.degrees(result.at("delta [rad]", t1)),
        "turn_max_lateral_offset_m": float(np.abs(_window(result, t0, t1, "e_y [m]")).max()),
    }


def side_slope_summary(result: VehicleResult, tire, vehicle, *, settle: float = 10.0) -> dict:
    """Creep of the parked vehicle over [settle, end], against the closed form.

    Velocities are positive downhill.  Where the closed form has no solution
    (the tires cannot carry the slope: the vehicle slides) its figures are
    None and ``closed_form_note`` says why.
    """
    end = float(result.t[-1])
    a = min(settle, end / 2)
    beta = math.radians(result.scenario.beta_deg)
    downhill = -math.copysign(1.0, beta)  # gravity pulls towards -Y for beta > 0
    dY = result.at("Y [m]", end) - result.at("Y [m]", a)
    dpsi = result.at("psi [rad]", end) - result.at("psi [rad]", a)
    creep = downhill * dY / (end - a) * 1e3
    out = {
        "lateral_creep_velocity_mm_s": creep,
        "closed_form_creep_velocity_mm_s": None,
        "linear_creep_velocity_mm_s": creep_linear(tire, vehicle, beta) * 1e3,
        "relative_error_closed_form": None,
        "yaw_creep_deg_per_h": math.degrees(dpsi / (end - a)) * 3600.0,
        "closed_form_yaw_creep_deg_per_h": None,
        "creep_window_s": [a, end],
        "wheel_loads_N": [result.at(f"Fz_{w} [N]", end) for w in WHEELS],
        "integration_wall_time_s": float(result.stats["wall_time_s"]),
    }
    try:
        closed = creep_closed_form(tire, vehicle, beta)
    except RuntimeError as err:
        out["closed_form_note"] = f"no steady creep (the tires cannot hold the slope): {err}"
        return out
    vy = downhill * closed["vy"] * 1e3
    out["closed_form_creep_velocity_mm_s"] = vy
    out["relative_error_closed_form"] = creep / vy - 1.0 if vy != 0 else None
    out["closed_form_yaw_creep_deg_per_h"] = math.degrees(closed["r"]) * 3600.0
    return out


def _creep_setup(tire, vehicle, beta):
    values = {n: getattr(vehicle, n) for n in vehicle.model_names()}
    gx, gy, _ = gravity_in_body(vehicle.g, 0.0, beta, 0.0)
    return values, gx, gy, vehicle.static_loads(0.0, beta)


def creep_closed_form(tire, vehicle, beta: float) -> dict[str, float]:
    """Steady creep (vx, vy [m/s], r [rad/s]) of the held vehicle (module docstring)."""
    values, gx, gy, loads = _creep_setup(tire, vehicle, beta)
    tv = TireValues.numeric(tire)
    w = ca.SX.sym("w", 3)  # (vx, vy, r) in units of vN: the slips
    FX = FY = MZ = 0.0
    for (xi, yi), Fz in zip(wheel_positions(values), loads, strict=True):
        sx, sy = -(w[0] - w[2] * yi), -(w[1] + w[2] * xi)
        Fx, Fy = steady_state_forces(tv, sx, sy, Fz)
        Mz = steady_moments(tv, sx, sy, Fz, 0.0)["Mz"]
        if has_bore(tv):
            L = contact_length(tv, Fz)
            bore = bore_state_derivatives(tv, w[2] * tire.vN, 0.0, 0.0, Fz, 0.0, vehicle.rD, L,
                                          sx, sy)  # fmt: skip
            Mz = Mz + bore["Mb_steady"]
        FX, FY, MZ = FX + Fx, FY + Fy, MZ + xi * Fy - yi * Fx + Mz
    m = vehicle.m
    g = ca.vertcat(FX + m * gx, FY + m * gy, MZ / vehicle.wheelbase)
    solve = ca.rootfinder("creep", "newton", {"x": w, "g": g}, {"abstol": 1e-10})
    guess = creep_linear(tire, vehicle, beta) / tire.vN
    sol = np.array(solve(ca.DM([0.0, -guess, 0.0]), ca.DM())).ravel() * tire.vN
    return {"vx": float(sol[0]), "vy": float(sol[1]), "r": float(sol[2])}


def creep_linear(tire, vehicle, beta: float) -> float:
    """Downhill creep velocity [m/s] to first order in the slip, without yaw."""
    _, _, gy, loads = _creep_setup(tire, vehicle, beta)
    stiffness = 0.0
    for Fz in loads:
        if tire.has_axis("y"):
            cy = characteristic_on_road(tire, "y", Fz)
            stiffness += cy[0] * normalizing_factors(characteristic_on_road(tire, "x", Fz), cy)[1]
        else:  # isotropic: the longitudinal characteristic, hy = 1
            stiffness += characteristic_on_road(tire, "x", Fz)[0]
    return tire.vN * vehicle.m * abs(gy) / stiffness


#: The paper's figure times [s] (:data:`tmeasy_sym.sim.hill.FIGURE_TIMES`).
HILL_TIMES = (10.0, 90.0)


def hill_summary(result: VehicleResult) -> dict:
    """Fig. 5 figures of the vehicle: the stop, the hold and the creep downhill."""
    ts = stop_time(result, phase_start(result, "brake and hold"))
    a, b = HILL_TIMES
    fx = sum(result.outputs[f"Fx_{w} [N]"] for w in WHEELS)
    out = {
        "stop_time_s": ts,
        "stop_position_m": None if ts is None else result.at("X [m]", ts),
        **{f"position_m_at_{t:.0f}s": result.at("X [m]", t) for t in HILL_TIMES},
        **{f"hold_force_N_at_{t:.0f}s": float(np.interp(t, result.t, fx)) for t in HILL_TIMES},
        "creep_velocity_mm_s": -(result.at("X [m]", b) - result.at("X [m]", a)) / (b - a) * 1e3,
        "max_lateral_offset_m": float(np.abs(result.outputs["Y [m]"]).max()),
        "velocity_m_s_at_end": result.at("vx [m/s]", result.t[-1]),
        "integration_wall_time_s": float(result.stats["wall_time_s"]),
    }
    return out


def equal_loads(vehicle, tire) -> bool:
    """True where the vehicle is four quarter cars on a straight run: h = 0, a = b, rD = rS."""
    return vehicle.h == 0.0 and vehicle.a == vehicle.b and vehicle.rD == vehicle.rS


def quarter_car_comparison(result: VehicleResult, tire, vehicle) -> dict:
    """The quarter car (mass m/4) on the same program, and the largest differences.

    Only for a vehicle with :func:`equal_loads`, where the two models coincide.
    """
    car = QuarterCarParameters(
        m=vehicle.m / 4, Theta=vehicle.Theta, r=vehicle.rD, g=vehicle.g, dN=vehicle.dN
    )
    sc = result.scenario
    drive, brake = sc.phases[1], sc.phases[2]
    ends = np.cumsum([p.duration for p in sc.phases])
    quarter = simulate(
        hill_scenario(
            alpha_deg=sc.alpha_deg, TD=drive.TD, TBmax=brake.TBmax, brake_start=ends[1],
            release=ends[2], end=ends[3], output_step=sc.output_step,
        ),
        tire=tire,
        car=car,
    )  # fmt: skip
    x_q = np.interp(result.t, quarter.t, quarter.outputs["x [m]"])
    v_q = np.interp(result.t, quarter.t, quarter.outputs["v [m/s]"])
    fx = sum(result.outputs[f"Fx_{w} [N]"] for w in WHEELS) / 4
    f_q = np.interp(result.t, quarter.t, quarter.outputs["Fx [N]"])
    return {
        "quarter_car_max_position_error_m": float(np.abs(result.outputs["X [m]"] - x_q).max()),
        "quarter_car_max_velocity_error_m_s": float(
            np.abs(result.outputs["vx [m/s]"] - v_q).max()
        ),
        "quarter_car_max_force_error_N": float(np.abs(fx - f_q).max()),
        "quarter_car_position_m_at_10s": quarter.at("x [m]", 10.0),
        "quarter_car_position_m_at_90s": quarter.at("x [m]", 90.0),
    }


def _max_abs(values: np.ndarray) -> float:
    return float(np.abs(values).max())
