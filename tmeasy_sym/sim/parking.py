"""Parking: the bore torque of a standing wheel (docs/model/bore.md#parking).

Two IDAS runs of a wheel at stand-still (Omega = 0, v = 0, no camber) under
the load Fz, with the bore torque of :mod:`tmeasy_sym.model.bore`:

1. **Steer loop.**  The rim is steered through psi(t) = A*sin(2*pi*f*t) for a
   number of cycles; the state is the torsional deflection psie.  The torque
   against the steering angle forms a hysteresis loop: its area over the last
   cycle, -integral(Mb dpsi), is the energy the steering spends per cycle.
2. **Creep.**  A steering system of inertia Theta_s (assumed, see
   :class:`ParkingScenario`), at rest, is held by a constant torque Ts below
   the largest steady bore torque RB*FM.  The states are psi, psi_dot, psie:
   Theta_s*psi'' = Ts + Mb.  The wheel does not stick: it creeps with the rate
   the stand-still equations give in closed form, psi_dot = vN*s*/RB with
   F(s*) = Ts/RB (:func:`creep_closed_form`), proportional to vN.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from ..cache import cached, call_lock
from ..errors import IntegratorError, ParameterError
from ..model.bore import BORE_OUTPUTS, bore_function, patch_length_at, require_bore
from ..model.combined import characteristic_on_road, combined_parameters, normalizing_factors
from ..model.functions import tire_vector
from ..params.checks import require_finite
from ..params.layout import TireStructure
from ..params.parameters import TireParameters
from ..sundials import captured, failure
from .results import ResultMixin
from .scenario import IntegratorOptions

#: Names of :class:`ParkingScenario` that ``--set`` may change.
PARKING_OPTIONS = (
    *("Fz", "amplitude_deg", "frequency_hz", "cycles", "steer_inertia"),
    *("hold_fraction", "hold_duration", "creep_window"),
)


@dataclass(frozen=True, slots=True, kw_only=True)
class ParkingScenario:
    """The parking maneuver.

    Attributes
    ----------
    Fz : float or None
        Wheel load [N]; None: the tire's FzN.
    amplitude_deg, frequency_hz : float
        Steer amplitude [deg] and frequency [Hz] of the loop (30 deg, 0.2 Hz).
    cycles : int
        Number of steer cycles (2); the loop area is that of the last one.
    steer_inertia : float
        Theta_s [kg m^2] of the creep run, ASSUMED: 1 kg m^2, the order of a
        passenger car's wheel, tire and knuckle about the steering axis.
    hold_fraction : float
        Ts = hold_fraction * RB*FM, in (0, 1): the holding steering torque as
        a share of the largest steady bore torque.
    hold_duration, creep_window : float
        Length of the creep run [s] and its last part over which the creep
        rate is measured [s].
    output_step : float
        Spacing of the output grids [s].
    """

    Fz: float | None = None
    amplitude_deg: float = 30.0
    frequency_hz: float = 0.2
    cycles: int = 2
    steer_inertia: float = field(default=1.0, metadata={"unit": "kg m^2", "assumed": True})
    hold_fraction: float = 0.5
    hold_duration: float = 10.0
    creep_window: float = 2.0
    output_step: float = 0.01

    def __post_init__(self) -> None:
        positive = ("amplitude_deg", "frequency_hz", "steer_inertia", "hold_duration")
        for name in (*positive, "creep_window", "output_step", "hold_fraction"):
            require_finite(name, getattr(self, name))
            if not getattr(self, name) > 0:
                raise ParameterError(name, getattr(self, name), "must be > 0")
        if self.Fz is not None and not (require_finite("Fz", self.Fz) > 0):
            raise ParameterError("Fz", self.Fz, "must be a load > 0 N (no load, no bore torque)")
        if float(self.cycles) != int(self.cycles) or self.cycles < 1:
            raise ParameterError("cycles", self.cycles, "must be a whole number >= 1")
        object.__setattr__(self, "cycles", int(self.cycles))
        if not self.hold_fraction < 1:
            raise ParameterError(
                "hold_fraction", self.hold_fraction, "must be < 1 (the wheel slides away)"
            )
        if not self.creep_window < self.hold_duration:
            raise ParameterError("creep_window", self.creep_window, "must be < hold_duration")


@dataclass(frozen=True, slots=True, kw_only=True)
class ParkingResult(ResultMixin):
    """Result of :func:`simulate_parking`.

    Attributes
    ----------
    t, outputs : the steer loop: time [s] and ``"psi [deg]"``, ``"Mb [N m]"``,
        ``"psie [deg]"``, ``"sB [-]"``
    hold_t, hold_outputs : the creep run: time [s] and ``"psi [deg]"``,
        ``"psi_dot [deg/s]"``, ``"Mb [N m]"``
    figures : dict
        ``bore_torque_max_Nm``, ``loop_area_Nm_rad``, ``steer_amplitude_deg``,
        ``steer_creep_deg_s`` and the values behind them.
    stats, success, status, message : integrator statistics and outcome
    scenario : ParkingScenario
    """

    PLOT_PANELS = (("psi [deg]",), ("Mb [N m]",), ("psie [deg]",))

    t: np.ndarray
    outputs: dict[str, np.ndarray]
    hold_t: np.ndarray
    hold_outputs: dict[str, np.ndarray]
    figures: dict[str, float]
    stats: dict[str, Any]
    success: bool
    message: str
    scenario: Any = field(default=None, repr=False)
    status: str = ""

    def _extra_dict(self) -> dict[str, Any]:
        hold = {"t [s]": self.hold_t, **self.hold_outputs}
        return {"figures": self.figures, "hold": hold, "stats": self.stats}


@cached()
def _bore(structure: TireStructure) -> ca.Function:
    return bore_function(structure, "SX")


def _steer_dae(F: ca.Function) -> dict:
    """psie' of a standing wheel steered through A*sin(w*t); p = (A, w, Fz, L, rD, p_tire)."""
    psie, t = ca.SX.sym("psie"), ca.SX.sym("t")
    A, w, Fz, L, rD = (ca.SX.sym(n) for n in ("A", "w", "Fz", "L", "rD"))
    p_tire = ca.SX.sym("p_tire", F.size1_in(9))
    out = F(A * w * ca.cos(w * t), 0.0, 0.0, Fz, psie, rD, L, 0.0, 0.0, p_tire)
    p = ca.vertcat(A, w, Fz, L, rD, p_tire)
    return {"x": psie, "t": t, "p": p, "ode": out[1]}


def _hold_dae(F: ca.Function) -> dict:
    """(psi, psi_dot, psie)' of the held steering; p = (Ts, Theta_s, Fz, L, rD, p_tire)."""
    x = ca.SX.sym("x", 3)
    Ts, Theta, Fz, L, rD = (ca.SX.sym(n) for n in ("Ts", "Theta_s", "Fz", "L", "rD"))
    p_tire = ca.SX.sym("p_tire", F.size1_in(9))
    out = F(x[1], 0.0, 0.0, Fz, x[2], rD, L, 0.0, 0.0, p_tire)
    ode = ca.vertcat(x[1], (Ts + out[0]) / Theta, out[1])
    return {"x": x, "p": ca.vertcat(Ts, Theta, Fz, L, rD, p_tire), "ode": ode}


@cached()
def _integrator(structure: TireStructure, kind: str, grid: tuple, options: IntegratorOptions):
    F = _bore(structure)
    dae = _steer_dae(F) if kind == "steer" else _hold_dae(F)
    opts = {
        "reltol": options.reltol,
        "abstol": options.abstol,
        "max_num_steps": options.max_num_steps,
    }
    return ca.integrator(f"parking_{kind}", "idas", dae, 0.0, list(grid[1:]), opts)


def _run(structure, kind, grid, x0, p, options) -> np.ndarray:
    integrator = _integrator(structure, kind, tuple(float(g) for g in grid), options)
    try:
        with call_lock(integrator), captured() as messages:
            xf = np.array(integrator(x0=x0, p=p)["xf"])
    except RuntimeError as err:
        reason = failure(err, messages)
        raise IntegratorError(f"IDAS failed in the parking {kind} run: {reason}") from None
    return np.hstack([np.reshape(x0, (-1, 1)), xf])


def bore_limit(tire: TireParameters, Fz: float, L: float) -> tuple[float, tuple]:
    """(RB [m], the characteristic (dF0, FM, sM, FS, sS) at pure bore slip and load Fz).

    At pure bore slip the direction weights are (1/2, 1/2) (docs/model/bore.md):
    the combined characteristic at 45 degrees, on the road ``tire.mu``.
    """
    RB = (L + (tire.patch_width or tire.width)) / 6.0
    char_x = characteristic_on_road(tire, "x", Fz)
    if not tire.has_axis("y"):
        return RB, char_x
    char_y = characteristic_on_road(tire, "y", Fz)
    hx, hy = normalizing_factors(char_x, char_y)
    return RB, tuple(float(v) for v in combined_parameters(char_x, char_y, hx, hy, 0.5, 0.5))


def creep_closed_form(tire: TireParameters, Fz: float, L: float, Ts: float) -> float:
    """Steady creep rate psi_dot [rad/s] of a standing wheel held by the torque Ts [N m].

    Steady creep (psi'' = 0, psie' = 0) needs Mb = -Ts and, from the
    deflection equation, RB^2*f(s)*psi_dot = vN*Ts, that is F(s) = Ts/RB with
    s = RB*psi_dot/vN: s* solves the first segment of the characteristic,
    Fb*sigma^2 + (Fb*(dF0*sM/FM - 2) - dF0*sM)*sigma + Fb = 0 (sigma = s/sM,
    Fb = Ts/RB < FM, the smaller root), and psi_dot = vN*s*/RB.
    """
    RB, (dF0, FM, sM, _, _) = bore_limit(tire, Fz, L)
    Fb = Ts / RB
    if not 0 <= Fb < FM:
        raise ParameterError("Ts", Ts, f"must lie in [0, RB*FM) = [0, {RB * FM:.6g}) N m")
    b = Fb * (dF0 * sM / FM - 2.0) - dF0 * sM
    sigma = 2.0 * Fb / (-b + math.sqrt(b * b - 4.0 * Fb * Fb))  # smaller root, stable form
    return tire.vN * sigma * sM / RB


def _steer(tire, scenario, structure, Fz, L, p_tire, options):
    A, w = math.radians(scenario.amplitude_deg), 2 * math.pi * scenario.frequency_hz
    T = scenario.cycles / scenario.frequency_hz
    t = np.linspace(0.0, T, max(2, round(T / scenario.output_step)) + 1)
    p = np.concatenate([[A, w, Fz, L, tire.r0], p_tire])
    psie = _run(structure, "steer", t, np.zeros(1), p, options)[0]
    psi, psi_dot = A * np.sin(w * t), A * w * np.cos(w * t)
    out = _evaluate(structure, t.size, psi_dot, psie, Fz, L, tire.r0, p_tire)
    last = t >= T - 1.0 / scenario.frequency_hz - 1e-9
    area = -float(np.trapezoid(out["Mb"][last], psi[last]))
    outputs = {
        "psi [deg]": np.degrees(psi),
        "Mb [N m]": out["Mb"],
        "psie [deg]": np.degrees(psie),
        "sB [-]": out["sB"],
    }
    return t, outputs, area


def _hold(tire, scenario, structure, Fz, L, Ts, p_tire, options):
    T = scenario.hold_duration
    t = np.linspace(0.0, T, max(2, round(T / scenario.output_step)) + 1)
    p = np.concatenate([[Ts, scenario.steer_inertia, Fz, L, tire.r0], p_tire])
    X = _run(structure, "hold", t, np.zeros(3), p, options)
    out = _evaluate(structure, t.size, X[1], X[2], Fz, L, tire.r0, p_tire)
    window = t >= T - scenario.creep_window - 1e-9
    tw = t[window]
    rate = float((X[0][window][-1] - X[0][window][0]) / (tw[-1] - tw[0]))
    outputs = {
        "psi [deg]": np.degrees(X[0]),
        "psi_dot [deg/s]": np.degrees(X[1]),
        "Mb [N m]": out["Mb"],
    }
    return t, outputs, rate


def _evaluate(structure, n, psi_dot, psie, Fz, L, rD, p_tire) -> dict[str, np.ndarray]:
    values = _bore(structure).map(n)(psi_dot, 0.0, 0.0, Fz, psie, rD, L, 0.0, 0.0, p_tire)
    return {name: np.array(v).ravel() for name, v in zip(BORE_OUTPUTS, values, strict=True)}


def simulate_parking(
    tire: TireParameters,
    scenario: ParkingScenario | None = None,
    *,
    options: IntegratorOptions | None = None,
) -> ParkingResult:
    """The steer loop and the creep run of a standing wheel (module docstring).

    Raises
    ------
    ParameterError
        The tire lacks c_psi, d_psi or a patch length (:func:`patch_length_at`).
    SimulationError
        IDAS failed.
    """
    scenario = scenario or ParkingScenario()
    options = options or IntegratorOptions()
    require_bore(tire)
    structure = TireStructure.of(tire)
    Fz = tire.FzN if scenario.Fz is None else float(scenario.Fz)
    L = patch_length_at(tire, Fz)
    RB, char = bore_limit(tire, Fz, L)
    limit = RB * char[1]
    Ts = scenario.hold_fraction * limit
    p_tire = tire_vector(tire)
    start = time.perf_counter()
    t, outputs, area = _steer(tire, scenario, structure, Fz, L, p_tire, options)
    hold_t, hold_outputs, rate = _hold(tire, scenario, structure, Fz, L, Ts, p_tire, options)
    figures = {
        "bore_torque_max_Nm": float(np.max(np.abs(outputs["Mb [N m]"]))),
        "loop_area_Nm_rad": area,
        "steer_amplitude_deg": scenario.amplitude_deg,
        "steer_creep_deg_s": math.degrees(rate),
        "steer_creep_closed_form_deg_s": math.degrees(creep_closed_form(tire, Fz, L, Ts)),
        "hold_torque_Nm": Ts,
        "bore_torque_limit_Nm": limit,
        "bore_radius_m": RB,
        "patch_length_m": L,
        "Fz_N": Fz,
        "vN_m_s": tire.vN,
        "steer_inertia_kg_m2": scenario.steer_inertia,
    }
    return ParkingResult(
        t=t,
        outputs=outputs,
        hold_t=hold_t,
        hold_outputs=hold_outputs,
        figures=figures,
        stats={"wall_time_s": time.perf_counter() - start},
        success=True,
        message="integration finished",
        scenario=scenario,
    )
