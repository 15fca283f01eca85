"""IDAS integration of the two-track vehicle over phased maneuvers.

A :class:`VehicleScenario` is data: the road (slopes, friction per side, the
path), the start state and a sequence of :class:`VehiclePhase`; each phase
sets the open-loop programs and switches the closed loops of
:mod:`.vehicle_control` on or off.  A phase marked ``until_stop`` is integrated in chunks of at
most :data:`CHUNK_S` on normalized time (the chunk's length is a parameter,
as in :mod:`.simulation`), so a phase marked ``until_stop`` ends at the
first output point with vx <= 0; other phases are integrated in one piece.
An integrator is built once per tire structure, form, path and grid.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from ..cache import DEFAULT_SIZE, cached, call_lock
from ..errors import IntegratorError, ParameterError
from ..model.vehicle import STATE_UNITS, STATES, state_size
from ..params.checks import require_finite
from ..params.layout import TireStructure
from ..params.parameters import TireParameters
from ..params.vehicles import TwoTrackParameters
from ..sundials import captured, failure
from .results import TrajectoryResult
from .scenario import IntegratorOptions
from .vehicle_control import CONTROL, PATHS, loop_functions, loop_layout

#: Longest integration chunk [s].
CHUNK_S = 0.5


@dataclass(frozen=True, slots=True, kw_only=True)
class VehiclePhase:
    """One phase of a vehicle maneuver (torques per wheel, all four alike).

    Attributes
    ----------
    label : str
    duration : float
        Length [s] (with ``until_stop``: the longest it may take), > 0.
    TD, TD_end : driving torque of each wheel at the start and end [N m]
    TBmax, TBmax_end : brake capacity of each wheel (without ABS) [N m], >= 0
    delta, delta_end : open-loop steering angle [rad]
    abs : bool
        Slip-tracking brake capacity (ABS) on every wheel.
    driver : bool
        The driver steers along the path.
    speed : float or None
        Speed the speed controller holds [m/s] (None: off).
    until_stop : bool
        End the phase (and the maneuver) at the first vx <= 0.
    """

    label: str
    duration: float
    TD: float = 0.0
    TD_end: float | None = None
    TBmax: float = 0.0
    TBmax_end: float | None = None
    delta: float = 0.0
    delta_end: float | None = None
    abs: bool = False
    driver: bool = False
    speed: float | None = None
    until_stop: bool = False

    def __post_init__(self) -> None:
        for name in ("duration", "TD", "TD_end", "TBmax", "TBmax_end", "delta", "delta_end"):
            if getattr(self, name) is not None:
                require_finite(f"phase '{self.label}'.{name}", getattr(self, name))
        if not self.duration > 0:
            raise ParameterError(f"phase '{self.label}'.duration", self.duration, "must be > 0")
        if min(self.TBmax, self.TBmax if self.TBmax_end is None else self.TBmax_end) < 0:
            raise ParameterError(f"phase '{self.label}'.TBmax", self.TBmax, "must be >= 0")

    def values(self) -> dict[str, float]:
        """The phase's entries of :data:`~tmeasy_sym.sim.vehicle_control.PHASE` (without T)."""

        def end(start, value):
            return start if value is None else value

        return {
            "TD0": self.TD,
            "TD1": end(self.TD, self.TD_end),
            "TBmax0": self.TBmax,
            "TBmax1": end(self.TBmax, self.TBmax_end),
            "delta0": self.delta,
            "delta1": end(self.delta, self.delta_end),
            "abs_on": float(self.abs),
            "driver_on": float(self.driver),
            "speed_on": float(self.speed is not None),
            "v_ref": 0.0 if self.speed is None else self.speed,
        }


@dataclass(frozen=True, slots=True, kw_only=True)
class VehicleScenario:
    """A maneuver of the two-track vehicle.

    Attributes
    ----------
    name : str
    phases : tuple of VehiclePhase
    alpha_deg, beta_deg : float
        Longitudinal and side slope of the road [deg], |.| < 60.
    mu_left, mu_right : float
        Factors on the tire's road friction mu, left and right side [-], > 0.
    path : str
        ``"straight"`` or ``"circle"`` (the driver's reference).
    radius : float
        Radius of the circle [m] (unused on the straight).
    control : dict
        Controller values of :data:`~tmeasy_sym.sim.vehicle_control.CONTROL`.
    x0 : tuple
        Start state (:data:`~tmeasy_sym.model.vehicle.STATES`).
    output_step : float
        Spacing of the output grid [s].
    load_transfer : str
        ``"dae"`` or ``"filtered"`` (:mod:`tmeasy_sym.model.vehicle`).
    """

    name: str
    phases: tuple[VehiclePhase, ...]
    alpha_deg: float = 0.0
    beta_deg: float = 0.0
    mu_left: float = 1.0
    mu_right: float = 1.0
    path: str = "straight"
    radius: float = 100.0
    control: dict[str, float] = field(default_factory=dict)
    x0: tuple[float, ...] = ()
    output_step: float = 0.005
    load_transfer: str = "dae"

    def __post_init__(self) -> None:
        for name in ("alpha_deg", "beta_deg", "mu_left", "mu_right", "radius", "output_step"):
            require_finite(name, getattr(self, name))
        for name in ("alpha_deg", "beta_deg"):
            if not abs(getattr(self, name)) < 60:
                raise ParameterError(name, getattr(self, name), "must satisfy |.| < 60 deg")
        for name in ("mu_left", "mu_right", "radius", "output_step"):
            if not getattr(self, name) > 0:
                raise ParameterError(name, getattr(self, name), "must be > 0")
        if self.path not in PATHS:
            raise ParameterError("path", self.path, f"must be one of {', '.join(PATHS)}")
        if len(self.x0) != len(STATES):
            raise ParameterError("x0", len(self.x0), f"needs {len(STATES)} values (STATES)")
        if not self.phases or not all(isinstance(p, VehiclePhase) for p in self.phases):
            raise ParameterError(
                "phases", self.phases, "must be a non-empty tuple of VehiclePhase"
            )
        for key, value in self.control.items():
            if key not in CONTROL:
                raise ParameterError(
                    key, value, f"is not a controller value; known: {', '.join(CONTROL)}"
                )
            require_finite(key, value)


@dataclass(frozen=True, slots=True, kw_only=True)
class VehicleResult(TrajectoryResult):
    """Result of :func:`simulate_vehicle`: grid, states and named outputs with units.

    The fields of :class:`~tmeasy_sym.sim.results.TrajectoryResult`;
    ``outputs`` holds the states (``"X [m]"``, ...), the per-wheel forces,
    slips and brake torques (``"Fx_fl [N]"``, ...), the steering angle, the
    accelerations and the path errors.
    """

    PLOT_PANELS = (
        ("vx [m/s]", "vy [m/s]"),
        ("Y [m]", "e_y [m]"),
        ("sxN_fl [-]", "sxN_fr [-]", "sxN_rl [-]", "sxN_rr [-]"),
        ("TB_fl [N m]", "TB_fr [N m]", "TB_rl [N m]", "TB_rr [N m]"),
        ("delta [rad]",),
    )

    def _extra_dict(self) -> dict[str, Any]:
        return {"stats": self.stats}

    def _title(self) -> str:
        """The maneuver that was simulated; the message on failure."""
        name = getattr(self.scenario, "name", "")
        text = f"Two-track vehicle, {name} maneuver" if name else "Two-track vehicle"
        return text if self.success else f"{text}: {self.message}"


@cached(maxsize=4 * DEFAULT_SIZE)
def chunk_integrator(
    structure: TireStructure,
    load_transfer: str,
    path: str,
    n: int,
    options: IntegratorOptions,
    calc_ic: bool = True,
) -> ca.Function:
    """IDAS over one chunk (normalized time 0..1) with ``n`` output intervals, cached.

    ``calc_ic=False`` starts from zero state derivatives instead of IDAS'
    consistent-initial-condition search (the fallback where that search
    fails: on held wheels, whose derivatives are nearly zero).
    """
    dae = loop_functions(structure, load_transfer, path)[0]
    grid = np.linspace(0.0, 1.0, n + 1)[1:]
    opts = {"reltol": options.reltol, "abstol": options.abstol}
    opts["max_num_steps"] = options.max_num_steps
    if load_transfer == "dae":
        opts["calc_ic"] = calc_ic
    return ca.integrator(f"two_track_{path}_{n}", "idas", dae, 0.0, grid, opts)


def _integrate_chunk(structure, scenario, n, options, x, z, p):
    """One chunk: IDAS with its initial-condition search, else from zero derivatives."""
    error = None
    for calc_ic in (True, False):
        integ = chunk_integrator(structure, scenario.load_transfer, scenario.path, n, options,
                                 calc_ic)  # fmt: skip
        try:
            with call_lock(integ), captured() as messages:  # one IDAS instance: one thread
                res = integ(x0=x, z0=z, p=p)
                return res, _stats(integ)
        except RuntimeError as err:
            error = RuntimeError(failure(err, messages))
            if scenario.load_transfer != "dae":
                break
    raise error


def _parameters(scenario, phase, T, tau0, tau1, tire, vehicle) -> np.ndarray:
    """Loop parameters of a chunk covering [tau0, tau1] of ``phase``."""
    values = phase.values()
    for name in ("TD", "TBmax", "delta"):  # the chunk's part of the linear programs
        a, b = values[name + "0"], values[name + "1"]
        values[name + "0"], values[name + "1"] = a + (b - a) * tau0, a + (b - a) * tau1
    road = {
        "alpha": math.radians(scenario.alpha_deg),
        "beta": math.radians(scenario.beta_deg),
        "mu_left": scenario.mu_left,
        "mu_right": scenario.mu_right,
    }
    control = {"radius": scenario.radius, **DEFAULT_CONTROL, **scenario.control}
    structure = TireStructure.of(tire)
    return loop_layout(structure).pack(
        {"T": T, **values}, control, road, tire=tire, vehicle=vehicle
    )


#: Defaults of the controller values (slip targets are set by the maneuver).
DEFAULT_CONTROL = {
    **{f"s_target_{w}": -0.1 for w in ("fl", "fr", "rl", "rr")},
    "bandwidth": 100.0,
    "k_y": 0.1,
    "k_psi": 2.0,
    "k_r": 0.3,
    "k_v": 2000.0,
}


def simulate_vehicle(
    scenario: VehicleScenario,
    *,
    tire: TireParameters,
    vehicle: TwoTrackParameters,
    options: IntegratorOptions | None = None,
    throw: bool = True,
) -> VehicleResult:
    """Integrate the vehicle over ``scenario`` with IDAS (see the module docstring).

    Raises
    ------
    SimulationError
        IDAS failed (unless ``throw=False``: then ``success=False``).
    """
    start = time.perf_counter()
    run = _integrate(scenario, tire, vehicle, options or IntegratorOptions())
    wall = time.perf_counter() - start
    if not run.success and throw:
        raise IntegratorError(run.message)
    _, out_f, names, _ = loop_functions(TireStructure.of(tire), scenario.load_transfer,
                                        scenario.path)  # fmt: skip
    t, X, Z, taus, P = run.arrays()
    Y = np.array(out_f.map(X.shape[1])(X, Z, taus, P))
    outputs = {
        f"{n} [{u}]": X[i] for i, (n, u) in enumerate(zip(STATES, STATE_UNITS, strict=True))
    }
    outputs.update({name: Y[i] for i, name in enumerate(names)})
    outputs["speed [m/s]"] = np.hypot(X[3], X[4])
    stats = {"chunks": run.stats, "wall_time_s": wall}
    stats["states"] = state_size(scenario.load_transfer)
    return VehicleResult(t=t, outputs=outputs, stats=stats, success=run.success,
                         message=run.message, scenario=scenario)  # fmt: skip


@dataclass(slots=True)
class _Run:
    """The grid, states, algebraic values, phase times and parameters gathered so far."""

    t: list
    X: list
    Z: list
    tau: list
    P: list
    p0: np.ndarray
    stats: list = field(default_factory=list)
    success: bool = True
    message: str = "integration finished"
    stop_from: float | None = None

    def add(self, t0: float, T: float, X: np.ndarray, Z: np.ndarray, p: np.ndarray) -> None:
        n = X.shape[1]
        tau = np.linspace(0.0, 1.0, n + 1)[1:]
        self.t.extend(t0 + T * tau)
        self.X.append(X)
        self.Z.append(Z)
        self.tau.extend(tau)
        self.P.extend([p] * n)

    def arrays(self):
        """(t, X, Z, tau, P) as arrays; with a stop, up to the first point with vx <= 0."""
        P = [self.p0, *self.P]  # the start point takes the first phase's parameters
        t, X, Z = np.array(self.t), np.hstack(self.X), np.hstack(self.Z)
        tau, P = np.array(self.tau), np.array(P).T
        if self.stop_from is not None:
            keep = int(np.nonzero((t > self.stop_from) & (X[3] <= 0.0))[0][0]) + 1
            t, X, Z, tau, P = t[:keep], X[:, :keep], Z[:, :keep], tau[:keep], P[:, :keep]
        return t, X, Z, tau, P


def _integrate(scenario, tire, vehicle, options) -> _Run:
    """Phase after phase, chunk after chunk, until the end, a stop or a failure."""
    structure, form = TireStructure.of(tire), scenario.load_transfer
    init = loop_functions(structure, form, scenario.path)[3]
    x = np.array(scenario.x0 + ((0.0, 0.0) if form == "filtered" else ()), dtype=float)
    z = np.zeros(2 if form == "dae" else 0)
    first = scenario.phases[0]
    p0 = _parameters(scenario, first, first.duration, 0.0, 0.0, tire, vehicle)
    if init is not None:  # consistent accelerations at the start
        z = np.array(init(z, np.concatenate([x, [0.0], p0]))).ravel()
    run = _Run(t=[0.0], X=[x[:, None]], Z=[z[:, None]], tau=[0.0], P=[], p0=p0)
    t0 = 0.0
    for phase in scenario.phases:
        done = 0.0
        while done < phase.duration - 1e-12:
            T = min(CHUNK_S if phase.until_stop else phase.duration, phase.duration - done)
            n = max(1, round(T / scenario.output_step))
            p = _parameters(scenario, phase, T, done / phase.duration,
                            (done + T) / phase.duration, tire, vehicle)  # fmt: skip
            try:
                res, step_stats = _integrate_chunk(structure, scenario, n, options, x, z, p)
            except RuntimeError as err:
                run.success = False
                run.message = f"IDAS failed in '{phase.label}' at t = {t0:g} s: {err}"
                return run
            run.stats.append({"phase": phase.label, **step_stats})
            X, Z = np.array(res["xf"]), np.array(res["zf"]).reshape(len(z), n)
            run.add(t0, T, X, Z, p)
            x, z, t0, done = X[:, -1], Z[:, -1], t0 + T, done + T
            if phase.until_stop and np.any(X[3] <= 0.0):
                run.stop_from = t0 - T - 1e-9
                return run
    return run


def _stats(integrator: ca.Function) -> dict:
    s = integrator.stats()
    return {k: int(s[k]) for k in ("nsteps", "nfevals", "netfails") if k in s}
