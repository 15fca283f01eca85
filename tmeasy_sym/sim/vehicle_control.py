"""Closed loops of the two-track vehicle: a driver, a speed controller and ABS.

Every law is part of the DAE that IDAS integrates (continuous in time), and
each phase switches them on or off by parameters (:data:`PHASE`), so one
integrator per tire structure, form and path serves every maneuver.

- Driver (``driver_on``): front steering that follows the path,

      delta = clip(delta_prog + kappa*l - k_y*e_y - k_psi*e_psi - k_r*(r - kappa*vx), +-delta_max),

  with the path's curvature kappa (0 on the straight, 1/R on the circle), the
  lateral offset e_y (positive to the left of the path) and the heading
  error e_psi; kappa*l is the kinematic (Ackermann) steering angle.
- Speed controller (``speed_on``): TD_i = TD_prog + k_v*(v_ref - vx) on each wheel.
- ABS (``abs_on``): per wheel the slip-tracking law of the quarter car's
  baseline (``ocp.problems.braking.baselines``), with the wheel's own load and road:

      TB_des = rS*Fx - TD + Theta*(1 + s_t)*ax/rD - K*(sxN - s_t),
      capacity = clip(-TB_des, 0, TBmax),   K = omega_c*Theta*(|vxw| + vN)/rD,

  the first terms keep rD*Omega/vxw constant, the last is the slip feedback
  with a speed-scheduled gain; the brake is the dry-friction brake of the
  model with this capacity.  The rear axle is controlled select-low (both
  rear wheels get the smaller of their two capacities), as production ABS
  does to limit the yaw moment on mu-split.  Without ABS the capacity is the
  phase's program.

Paths: ``"straight"`` is the X axis; ``"circle"`` a left turn of radius R
about (0, R), starting at the origin heading along X.
"""

from __future__ import annotations

import casadi as ca

from ..cache import cached
from ..errors import ParameterError
from ..model.vehicle import (
    ROAD_LAYOUT,
    WHEELS,
    assemble,
    check_load_transfer,
    close,
    loading_accelerations,
    split_state,
    tire_forces,
)
from ..model.vehicle_functions import vehicle_symbols
from ..model.wheel import brake_torque
from ..params.layout import (
    ParameterLayout,
    ParameterValues,
    TireStructure,
    TireValues,
    tire_layout,
)
from ..params.vehicles import vehicle_layout

#: Values of a phase: duration, open-loop programs (linear in the phase) and switches.
PHASE = ("T", "TD0", "TD1", "TBmax0", "TBmax1", "delta0", "delta1")
PHASE += ("abs_on", "driver_on", "speed_on", "v_ref")
#: Controller values: slip targets per wheel, ABS bandwidth, driver and speed gains, radius.
CONTROL = (*(f"s_target_{w}" for w in WHEELS), "bandwidth", "k_y", "k_psi", "k_r", "k_v")
CONTROL += ("radius",)
PATHS = ("straight", "circle")


def loop_layout(structure: TireStructure) -> ParameterLayout:
    """Layout of the closed loop's parameter vector: phase, control, road, tire, vehicle."""
    return ParameterLayout.concat(
        ParameterLayout.group("phase", PHASE),
        ParameterLayout.group("control", CONTROL),
        ROAD_LAYOUT,
        tire_layout(structure),
        vehicle_layout(),
    )


def path_errors(s: dict, path: str, radius):
    """(e_y [m], e_psi [rad], kappa [1/m]) of the state ``s`` against the path."""
    if path == "straight":
        return s["Y"], s["psi"], 0.0
    if path != "circle":
        raise ParameterError("path", path, f"must be one of {', '.join(PATHS)}")
    dX, dY = s["X"], radius - s["Y"]
    theta = ca.atan2(dX, dY)
    e_psi = ca.atan2(ca.sin(s["psi"] - theta), ca.cos(s["psi"] - theta))
    return radius - ca.sqrt(dX * dX + dY * dY), e_psi, 1.0 / radius


def loop_equations(structure: TireStructure, load_transfer: str, path: str):
    """Symbols and expressions of the closed loop (module docstring).

    Returns
    -------
    dict with ``x``, ``z``, ``tau``, ``p`` (symbols), ``ode`` (derivatives in
    normalized phase time), ``alg`` and ``outputs`` (dict of expressions).
    """
    check_load_transfer(load_transfer)
    x, z, *_ = vehicle_symbols(structure, "SX", load_transfer)
    layout = loop_layout(structure)
    p, tau = ca.SX.sym("p", layout.size), ca.SX.sym("tau")
    named = layout.unpack(p)
    road = {n: named[n] for n in ROAD_LAYOUT.names}
    tv = TireValues.from_vector(structure, layout.part(p, "tire"))
    vp = ParameterValues.from_vector(vehicle_layout(), layout.part(p, "vehicle"))
    s = split_state(x)

    def program(name):
        return named[name + "0"] + (named[name + "1"] - named[name + "0"]) * tau

    e_y, e_psi, kappa = path_errors(s, path, named["radius"])
    delta = driver_steering(named, vp, s, (e_y, e_psi, kappa), program("delta"))
    TD = program("TD") + named["speed_on"] * named["k_v"] * (named["v_ref"] - s["vx"])
    acc = loading_accelerations(x, z, load_transfer)
    forces = tire_forces(tv, vp, x, acc, delta, road)
    capacity = brake_capacities(named, tv, vp, forces, TD, acc[0], program("TBmax"))
    TB = [
        brake_torque(TD, cap, tire["Fx"], s[f"Omega_{w}"], vp["rS"], vp["dN"])
        for w, tire, cap in zip(WHEELS, forces["tires"], capacity, strict=True)
    ]
    motion = assemble(vp, x, forces, [TD] * 4, TB)
    ode, alg = close(vp, x, z, motion, load_transfer)
    outputs = {
        "delta [rad]": delta,
        "TD [N m]": TD,
        "ax [m/s^2]": motion["ax"],
        "ay [m/s^2]": motion["ay"],
        "e_y [m]": e_y,
        "e_psi [rad]": e_psi,
        **wheel_outputs(forces, TB, capacity),
    }
    return {"x": x, "z": z, "tau": tau, "p": p, "ode": named["T"] * ode, "alg": alg,
            "outputs": outputs}  # fmt: skip


def driver_steering(named, vp, s, errors, delta_program):
    """Steering angle [rad]: the program plus the driver (when on), clipped to delta_max."""
    e_y, e_psi, kappa = errors
    steer = (
        kappa * (vp["a"] + vp["b"])
        - named["k_y"] * e_y
        - named["k_psi"] * e_psi
        - named["k_r"] * (s["r"] - kappa * s["vx"])
    )
    delta = delta_program + named["driver_on"] * steer
    return ca.fmin(ca.fmax(delta, -vp["delta_max"]), vp["delta_max"])


def brake_capacities(named, tv, vp, forces, TD, ax, program) -> list:
    """Capacity of each brake [N m]: ABS (rear select-low) when on, else the program."""
    wanted = [
        abs_capacity(tv, vp, tire, TD, ax, named[f"s_target_{w}"], named["bandwidth"])
        for w, tire in zip(WHEELS, forces["tires"], strict=True)
    ]
    low = ca.fmin(wanted[2], wanted[3])  # select-low on the rear axle
    on = named["abs_on"]
    return [on * (wanted[i] if i < 2 else low) + (1.0 - on) * program for i in range(4)]


def wheel_outputs(forces: dict, TB, capacity) -> dict:
    """Per-wheel outputs by name with units."""
    out = {}
    for i, w in enumerate(WHEELS):
        tire = forces["tires"][i]
        out.update(
            {
                f"Fz_{w} [N]": forces["Fz"][i],
                f"Fx_{w} [N]": tire["Fx"],
                f"Fy_{w} [N]": tire["Fy"],
                f"sxN_{w} [-]": tire["sxN"],
                f"syN_{w} [-]": tire["syN"],
                f"TB_{w} [N m]": TB[i],
                f"capacity_{w} [N m]": capacity[i],
            }
        )
    return out


def abs_capacity(tv, vp, tire: dict, TD, ax, s_target, bandwidth):
    """Brake capacity [N m] the slip-tracking law asks for (module docstring)."""
    Theta, rD = vp["Theta"], vp["rD"]
    gain = bandwidth * Theta * (ca.fabs(tire["vxw"]) + tv["vN"]) / rD
    desired = (
        vp["rS"] * tire["Fx"]
        - TD
        + Theta * (1.0 + s_target) * ax / rD
        - gain * (tire["sxN"] - s_target)
    )
    return ca.fmin(ca.fmax(-desired, 0.0), vp["TBmax"])


@cached()
def loop_functions(structure: TireStructure, load_transfer: str, path: str):
    """(DAE dict, outputs Function ``(x, z, tau, p) -> y``, output names, z0 solver).

    The z0 solver (Newton on the algebraic equations, ``(z guess, (x, tau,
    p)) -> z``; None for the filtered form) gives consistent accelerations at
    the start; chunks after it start from the consistent end of the last.
    """
    eq = loop_equations(structure, load_transfer, path)
    # common subexpressions merged (the tire's characteristic is built for hx, hy and
    # for f alike): about 28 % fewer operations per residual, the same values
    ode, alg = ca.cse([eq["ode"], eq["alg"]])
    dae = {"x": eq["x"], "t": eq["tau"], "p": eq["p"], "ode": ode}
    if load_transfer == "dae":
        dae.update(z=eq["z"], alg=alg)
    names = tuple(eq["outputs"])
    values = ca.vertcat(*eq["outputs"].values())
    out = ca.Function(
        "two_track_outputs", [eq["x"], eq["z"], eq["tau"], eq["p"]], [values],
        ["x", "z", "tau", "p"], ["y"], {"cse": True},
    )  # fmt: skip
    init = None
    if load_transfer == "dae":
        p = ca.vertcat(eq["x"], eq["tau"], eq["p"])
        init = ca.rootfinder("two_track_z0", "newton", {"x": eq["z"], "p": p, "g": eq["alg"]})
    return dae, out, names, init
