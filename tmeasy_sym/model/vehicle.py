"""The planar two-track vehicle with four dynamic TMeasy tires (docs/model/vehicle.md).

States (:data:`STATES`): position X, Y [m] on the road plane, yaw psi [rad],
the velocities vx, vy [m/s] of the centre of gravity in the vehicle frame,
the yaw rate r [rad/s], the four wheel spins Omega_i [rad/s], the tire
deflections xe_i, ye_i [m] and the torsional deflections psie_i [rad] of
the contact patches (wheels fl, fr, rl, rr).

Yaw moments of the tires (:func:`assemble`), besides the lever arms of
their forces:

- the aligning torque Mz = -n*Fy of each tire
  (:func:`~tmeasy_sym.model.moments.tire_moments`, camber 0; 0 for a tire
  without trail data);
- the bore torque Mb with its deflection psie (:mod:`.bore`, the paper's
  first-order approach, finite at stand-still), where the tire gives its
  torsional stiffness and damping c_psi, d_psi.  The patch turns with the
  yaw rate r (the steering rate is not an input: the steering angle is,
  and in the OCP it is constant on each interval).  A tire without c_psi,
  d_psi has Mb = 0 and psie stays at its start value (dpsie = 0).

The rolling resistance My is left out: it would act on the wheel spin, and
the paper's quarter car, which the ``hill`` maneuver reproduces, has none.

Algebraic variables (:data:`ALGEBRAIC`): the accelerations ax, ay [m/s^2] of
the centre of gravity in the vehicle frame.  The wheel loads follow from them
(:func:`~tmeasy_sym.laws.vehicle_loads.wheel_loads`), the tire forces from
the loads, and the accelerations from the forces: an algebraic loop, solved
by IDAS as an index-1 DAE (``load_transfer="dae"``).  The option
``"filtered"`` makes the accelerations that load the wheels two more states,
first-order lags of the true ones with the time constant ``tau_load``: an
ODE without the algebraic loop, at the cost of a load transfer that lags by
tau_load and of two stiff modes (1/tau_load) more.

The front wheels steer by delta; each wheel has a driving torque and the
enhanced dry-friction brake of :mod:`.wheel` (its capacity TBmax_i as the
input, or a given brake torque for optimal control).  The road has the
slopes alpha and beta (:mod:`.vehicle_loads`) and a friction factor per
side (mu-split): the tire meets mu*factor.
"""

from __future__ import annotations

from dataclasses import replace

import casadi as ca

from ..errors import ParameterError
from ..laws.vehicle_loads import LEFT, WHEELS, gravity_in_body, wheel_loads, wheel_positions
from ..params.layout import ParameterLayout, ParameterValues, TireValues
from .bore import bore_state_derivatives, has_bore
from .moments import tire_moments
from .wheel import brake_torque, wheel_acceleration

BODY_STATES = ("X", "Y", "psi", "vx", "vy", "r")
BODY_UNITS = ("m", "m", "rad", "m/s", "m/s", "rad/s")
#: The differential states, in vector order.
STATES = (
    *BODY_STATES,
    *(f"Omega_{w}" for w in WHEELS),
    *(f"xe_{w}" for w in WHEELS),
    *(f"ye_{w}" for w in WHEELS),
    *(f"psie_{w}" for w in WHEELS),
)
STATE_UNITS = (*BODY_UNITS, *("rad/s",) * 4, *("m",) * 8, *("rad",) * 4)
#: Extra states of the filtered load transfer.
FILTER_STATES = ("ax_f", "ay_f")
#: Algebraic variables of the DAE form.
ALGEBRAIC = ("ax", "ay")
#: Inputs: the steering angle [rad], driving torques and brake capacities [N m].
CONTROLS = ("delta", *(f"TD_{w}" for w in WHEELS), *(f"TBmax_{w}" for w in WHEELS))
#: Road values: slopes [rad] and the friction factors of the left and right side [-].
ROAD = ("alpha", "beta", "mu_left", "mu_right")
ROAD_LAYOUT = ParameterLayout.group("road", ROAD)
LOAD_TRANSFER = ("dae", "filtered")


def state_size(load_transfer: str = "dae") -> int:
    """Number of differential states of the form ``load_transfer``."""
    check_load_transfer(load_transfer)
    return len(STATES) + (len(FILTER_STATES) if load_transfer == "filtered" else 0)


def check_load_transfer(load_transfer: str) -> None:
    """ParameterError unless ``load_transfer`` is one of :data:`LOAD_TRANSFER`."""
    if load_transfer not in LOAD_TRANSFER:
        raise ParameterError("load_transfer", load_transfer, "must be 'dae' or 'filtered'")


def split_state(x) -> dict:
    """The state vector by name (:data:`STATES`, then :data:`FILTER_STATES` if present)."""
    names = STATES + (FILTER_STATES if x.shape[0] > len(STATES) else ())
    return {n: x[i] for i, n in enumerate(names)}


def tire_forces(tv: TireValues, vp: ParameterValues, x, acc, delta, road) -> dict:
    """Wheel loads, contact velocities and the four tires' forces.

    Parameters
    ----------
    tv, vp : tire and vehicle values
    x : state vector (:data:`STATES`)
    acc : (ax, ay) that load the wheels [m/s^2]
    delta : steering angle of the front wheels [rad]
    road : mapping of :data:`ROAD`

    Returns
    -------
    dict with ``Fz``, ``gravity`` (gx, gy, gN), ``delta`` (per wheel) and
    ``tires``: per wheel the dict of
    :func:`~tmeasy_sym.model.moments.tire_moments` (camber 0: the forces of
    :func:`~tmeasy_sym.model.dynamics.tire_state_derivatives`, the aligning
    torque ``Mz``) plus ``vxw``, ``vyw`` (contact velocity in the wheel frame)
    [m/s] and the bore torque ``Mb`` [N m] with ``dpsie`` [rad/s]
    (module docstring).
    """
    s = split_state(x)
    gravity = gravity_in_body(vp["g"], road["alpha"], road["beta"], s["psi"])
    Fz = wheel_loads(vp, acc[0], acc[1], *gravity)
    steer = (delta, delta, 0.0, 0.0)
    tires = []
    for i, (w, (xi, yi)) in enumerate(zip(WHEELS, wheel_positions(vp), strict=True)):
        vcx, vcy = s["vx"] - s["r"] * yi, s["vy"] + s["r"] * xi
        c, sn = ca.cos(steer[i]), ca.sin(steer[i])
        vxw, vyw = c * vcx + sn * vcy, -sn * vcx + c * vcy
        factor = road["mu_left"] if LEFT[i] else road["mu_right"]
        tires.append(wheel_tire(
            tv, vp, vxw, vyw, s[f"Omega_{w}"], Fz[i], s[f"xe_{w}"], s[f"ye_{w}"],
            s[f"psie_{w}"], s["r"], factor,
        ))  # fmt: skip
    return {"Fz": Fz, "gravity": gravity, "delta": steer, "tires": tires}


def wheel_tire(tv: TireValues, vp: ParameterValues, vxw, vyw, Omega, Fz, xe, ye, psie, r,
               factor) -> dict:  # fmt: skip
    """One wheel's tire on a road of friction factor ``factor``, in the wheel frame.

    The dict of :func:`~tmeasy_sym.model.moments.tire_moments` (camber 0) plus
    ``vxw``, ``vyw`` [m/s], the bore torque ``Mb`` [N m] and ``dpsie`` [rad/s];
    the same expressions for every wheel (:func:`tire_forces` calls it four
    times; the vehicle's C kernels run the four in SIMD lanes).
    """
    on_road = replace(tv, values={**tv.values, "mu": tv["mu"] * factor})
    out = tire_moments(on_road, vxw, vyw, Omega, Fz, xe, ye, 0.0, vp["rD"])
    bore = {"Mb": 0.0, "dpsie": 0.0 * psie}
    if has_bore(tv):
        bore = bore_state_derivatives(
            on_road, r, Omega, 0.0, Fz, psie, vp["rD"], out["L"], out["sxN"], out["syN"]
        )
    return {**out, "vxw": vxw, "vyw": vyw, "Mb": bore["Mb"], "dpsie": bore["dpsie"]}


def assemble(vp: ParameterValues, x, forces: dict, TD, TB) -> dict:
    """Equations of motion from the tire forces and the wheel torques.

    Returns the derivatives of :data:`STATES` (``ode``) and the accelerations
    ``ax``, ``ay`` of the centre of gravity the forces give [m/s^2].  The
    tires' aligning and bore torques add to the yaw moment.
    """
    s = split_state(x)
    m = vp["m"]
    gx, gy, _ = forces["gravity"]
    FX = FY = MZ = 0.0
    dOmega = []
    for i, (xi, yi) in enumerate(wheel_positions(vp)):
        tire = forces["tires"][i]
        c, sn = ca.cos(forces["delta"][i]), ca.sin(forces["delta"][i])
        Fxb, Fyb = c * tire["Fx"] - sn * tire["Fy"], sn * tire["Fx"] + c * tire["Fy"]
        FX, FY = FX + Fxb, FY + Fyb
        MZ = MZ + xi * Fyb - yi * Fxb + tire["Mz"] + tire["Mb"]
        dOmega.append(wheel_acceleration(TD[i], TB[i], tire["Fx"], vp["rS"], vp["Theta"]))
    ax, ay = FX / m + gx, FY / m + gy
    cp, sp = ca.cos(s["psi"]), ca.sin(s["psi"])
    ode = ca.vertcat(
        s["vx"] * cp - s["vy"] * sp,
        s["vx"] * sp + s["vy"] * cp,
        s["r"],
        ax + s["r"] * s["vy"],
        ay - s["r"] * s["vx"],
        MZ / vp["Iz"],
        *dOmega,
        *(t["dxe"] for t in forces["tires"]),
        *(t["dye"] for t in forces["tires"]),
        *(t["dpsie"] for t in forces["tires"]),
    )
    return {"ode": ode, "ax": ax, "ay": ay}


def loading_accelerations(x, z, load_transfer: str):
    """(ax, ay) that load the wheels: the algebraic z, or the filter states."""
    if load_transfer == "dae":
        return z[0], z[1]
    s = split_state(x)
    return s["ax_f"], s["ay_f"]


def close(vp, x, z, motion: dict, load_transfer: str) -> tuple:
    """(ode, alg) of the form ``load_transfer`` from :func:`assemble`'s output."""
    if load_transfer == "dae":
        return motion["ode"], ca.vertcat(z[0] - motion["ax"], z[1] - motion["ay"])
    s = split_state(x)
    tau = vp["tau_load"]
    lag = ca.vertcat((motion["ax"] - s["ax_f"]) / tau, (motion["ay"] - s["ay_f"]) / tau)
    return ca.vertcat(motion["ode"], lag), ca.SX(0, 1) if isinstance(x, ca.SX) else ca.MX(0, 1)


def two_track_equations(
    tv: TireValues,
    vp: ParameterValues,
    x,
    z,
    u,
    road,
    *,
    load_transfer: str = "dae",
    brake: str = "capacity",
) -> dict:
    """The vehicle with open-loop inputs ``u`` (:data:`CONTROLS`).

    ``brake="capacity"``: the inputs TBmax_i are the capacities of the
    dry-friction brake; ``"torque"``: they are the brake torques themselves
    (optimal control; a torque opposes the spin when negative).

    Returns
    -------
    dict with ``ode``, ``alg`` and the outputs ``Fz``, ``Fx``, ``Fy`` (wheel
    frame), ``sxN``, ``syN``, ``TB`` (per wheel, vertcat) and ``acc`` (ax, ay).
    """
    check_load_transfer(load_transfer)
    if brake not in ("capacity", "torque"):
        raise ParameterError("brake", brake, "must be 'capacity' or 'torque'")
    delta, TD, TBin = u[0], [u[1 + i] for i in range(4)], [u[5 + i] for i in range(4)]
    forces = tire_forces(tv, vp, x, loading_accelerations(x, z, load_transfer), delta, road)
    if brake == "capacity":
        Omegas = [split_state(x)[f"Omega_{w}"] for w in WHEELS]
        TB = [
            brake_torque(TD[i], TBin[i], t["Fx"], Omegas[i], vp["rS"], vp["dN"])
            for i, t in enumerate(forces["tires"])
        ]
    else:
        TB = TBin
    motion = assemble(vp, x, forces, TD, TB)
    ode, alg = close(vp, x, z, motion, load_transfer)
    return {"ode": ode, "alg": alg, **outputs(forces, TB, motion)}


def outputs(forces: dict, TB, motion: dict) -> dict:
    """The per-wheel outputs as column vectors, and the accelerations."""
    tires = forces["tires"]
    return {
        "Fz": ca.vertcat(*forces["Fz"]),
        "Fx": ca.vertcat(*(t["Fx"] for t in tires)),
        "Fy": ca.vertcat(*(t["Fy"] for t in tires)),
        "sxN": ca.vertcat(*(t["sxN"] for t in tires)),
        "syN": ca.vertcat(*(t["syN"] for t in tires)),
        "TB": ca.vertcat(*TB),
        "acc": ca.vertcat(motion["ax"], motion["ay"]),
        "Mz": ca.vertcat(*(t["Mz"] for t in tires)),
        "Mb": ca.vertcat(*(t["Mb"] for t in tires)),
    }
