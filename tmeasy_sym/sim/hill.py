"""The paper's Fig. 5 maneuver: braking to stand-still on a 15 degree hill.

The paper does not give its torque program.  Ours (docs/model/quarter_car.md#torque-program):

====================  ===============  ===========  ==============
phase                 time [s]         TD [N m]     TBmax [N m]
====================  ===============  ===========  ==============
roll back             0 - 1            0            0
drive up the hill     1 - 4.505        932.8        0
brake, stop and hold  4.505 - 98       0            2000
release               98 - 100         0            0
====================  ===============  ===========  ==============

The car starts at rest and rolls backwards for 1 s; TD = 932.8 N m (just
below the torque r*FxM = 960 N m the tire can take) drives it up the hill; at
4.505 s the brake (2000 N m, more than r*FxM) locks the wheel at once; the
car slides to rest at t = 6.0 s and, once the hold oscillation has died out,
stands at x = 32.614 m at t = 10 s (the paper: 32.615 m): TD and the brake
onset were solved for these two figures of the paper.  The brake holds the car until 98 s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import ParameterError, SimulationError
from ..model.functions import quarter_car_function
from ..params.checks import require_finite, require_nonnegative
from ..params.layout import model_layout
from ..params.parameters import QuarterCarParameters, TireParameters
from ..params.sets.rill_hirschberg_2009 import ALPHA_DEG
from .results import SimulationResult
from .scenario import Phase, Scenario, phase_start

#: Torque program of the built-in hill scenario (see the module docstring).
DRIVE_TORQUE = 932.8
DRIVE_START, BRAKE_START, RELEASE, END = 1.0, 4.505, 98.0, 100.0
BRAKE_CAPACITY = 2000.0
#: Latest end of the hill maneuver [s] (2e6 points of the 5 ms output grid).
MAX_END = 1e4


def hill_scenario(
    *,
    alpha_deg: float = ALPHA_DEG,
    TD: float = DRIVE_TORQUE,
    TBmax: float = BRAKE_CAPACITY,
    drive_start: float = DRIVE_START,
    brake_start: float = BRAKE_START,
    release: float = RELEASE,
    end: float = END,
    output_step: float = 0.005,
) -> Scenario:
    """The paper's maneuver as a :class:`Scenario` (times [s], torques [N m]).

    Raises
    ------
    ParameterError
        A time out of order (0 < drive_start < brake_start < release < end) or
        ``end`` beyond :data:`MAX_END` s, naming the option; the phases and the
        scenario check the rest (torques, slope, output step).
    """
    times = {"drive_start": drive_start, "brake_start": brake_start, "release": release}
    times["end"] = end
    previous, before = "0", 0.0
    for name, value in times.items():
        require_finite(name, value)
        if name == "end" and not before < value <= MAX_END:
            rule = f"must lie in ({previous} = {before:g} s, {MAX_END:g} s]"
            raise ParameterError(name, value, rule)
        if not before < value:
            raise ParameterError(name, value, f"must be > {previous} = {before:g} s")
        previous, before = name, value
    return Scenario(
        name="hill",
        alpha_deg=alpha_deg,
        phases=(
            Phase(label="roll back", duration=drive_start),
            Phase(label="drive", duration=brake_start - drive_start, TD=TD),
            Phase(label="brake and hold", duration=release - brake_start, TBmax=TBmax),
            Phase(label="release", duration=end - release),
        ),
        output_step=output_step,
    )


def stop_index(result: SimulationResult) -> int:
    """Index of the first grid point after the brake onset where v <= 0."""
    t, v = result.t, result.outputs["v [m/s]"]
    brake_start = phase_start(result.scenario, "brake and hold")
    candidates = np.nonzero((t > brake_start) & (v <= 0.0))[0]
    if candidates.size == 0:
        raise SimulationError("the car did not come to rest after the brake onset")
    return int(candidates[0])


def stop_time(result: SimulationResult) -> float:
    """Time [s] of the stop: v = 0, linearly interpolated on the output grid."""
    i = stop_index(result)
    t, v = result.t, result.outputs["v [m/s]"]
    return float(t[i - 1] - v[i - 1] * (t[i] - t[i - 1]) / (v[i] - v[i - 1]))


def zero_crossings(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Times [s] where ``y`` changes sign, linearly interpolated."""
    i = np.nonzero(np.sign(y[1:]) != np.sign(y[:-1]))[0]
    return t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i])


def oscillation_frequency(result: SimulationResult, *, window: float = 4.0) -> float:
    """Frequency [Hz] of the hold oscillation, measured from the simulation.

    The signal is Fx minus its value at the end of the hold, over ``window``
    seconds after the stop; the first half-wave (the patch still slides off
    the stop) is dropped, and the frequency is 1/(2 * mean half period).
    """
    i = stop_index(result)
    t0 = result.t[i]
    hold_end = phase_start(result.scenario, "release")
    m = (result.t >= t0) & (result.t <= t0 + window)
    Fx = result.outputs["Fx [N]"]
    crossings = zero_crossings(result.t[m], Fx[m] - np.interp(hold_end, result.t, Fx))
    if crossings.size < 4:
        return math.nan
    return 0.5 / float(np.mean(np.diff(crossings[1:])))


#: The paper's figure times [s]: hold force and position at 10 s and 90 s.
FIGURE_TIMES = (10.0, 90.0)
#: Largest |v| [m/s] of the creep that still counts as stand-still.
STILL_SPEED = 0.01


def creep_window(result: SimulationResult) -> tuple[float, float] | str:
    """Times (start, end) [s] over which the held car creeps, or why there are none.

    The stand-still is reached at the first stop after the brake onset
    (:func:`stop_time`) plus the settling of the hold oscillation: the first
    time after which v stays within ``max(|v_c|/4, 0.1 mm/s)`` of the creep
    velocity v_c (the median of v between the stop and the end of the
    window) until the end.  The window is the paper's 10-90 s
    (:data:`FIGURE_TIMES`), starting later where the stand-still comes after
    10 s and ending at the release where it comes before 90 s.  It needs
    at least 1 s, and |v_c| <= :data:`STILL_SPEED`.
    """
    try:
        t_stop = stop_time(result)
    except SimulationError:
        return "the car does not come to rest after the brake onset"
    end = min(FIGURE_TIMES[1], phase_start(result.scenario, "release"))
    t, v = result.t, result.outputs["v [m/s]"]
    m = (t >= t_stop) & (t <= end)
    if t_stop >= end - 1.0 or np.count_nonzero(m) < 3:
        return f"the car stops at {t_stop:.4g} s, less than 1 s before {end:.4g} s"
    v_c = float(np.median(v[m]))
    if abs(v_c) > STILL_SPEED:
        return f"no stand-still: the held car moves at {1e3 * v_c:.4g} mm/s after the stop"
    off = np.nonzero(np.abs(v[m] - v_c) > max(0.25 * abs(v_c), 1e-4))[0]
    settled = t[m][off[-1] + 1] if off.size else t_stop
    start = max(float(settled), FIGURE_TIMES[0])
    if start > end - 1.0:
        return f"the hold oscillation settles only at {settled:.4g} s (window ends {end:.4g} s)"
    return start, end


def hill_summary(
    result: SimulationResult, car: QuarterCarParameters, *, tire: TireParameters | None = None
) -> dict[str, object]:
    """The figures of the paper's Fig. 5, read from a simulation of it.

    Keys: ``stop_time_s``, ``stop_position_m``, ``oscillation_frequency_hz``,
    ``hold_force_N_at_10s``, ``hold_force_N_at_90s``, ``position_m_at_10s``,
    ``position_m_at_90s``, ``creep_velocity_mm_s`` (mean over
    :func:`creep_window`, positive downhill), ``creep_window_s`` (its start
    and end), ``velocity_m_s_at_100s``, ``integration_wall_time_s`` (the
    integration alone) and ``build_wall_time_s`` (building the integrators, or
    finding them in the cache, before it); plus
    ``downhill_force_N`` = m*g*sin(alpha) and ``method``, the integrator
    that ran (``"rodas"`` or ``"idas"``).  The stop is where v crosses zero
    after the brake onset, interpolated.  Where the car does not stand still
    the stop figures, the creep and the hold forces outside the window are
    ``None``, and ``creep_velocity_note`` (``hold_force_note``) says why.
    With ``tire`` given, :func:`check_holdable` is asked first, at the
    scenario's slope and the brake capacity of its hold phase.
    """
    if tire is not None:
        hold = next(p for p in result.scenario.phases if p.label == "brake and hold")
        check_holdable(tire, car, alpha_deg=result.scenario.alpha_deg, TBmax=hold.TBmax)
    window = creep_window(result)
    stopped = not (isinstance(window, str) and window.startswith("the car does not"))
    t_stop = stop_time(result) if stopped else None
    summary: dict[str, object] = {
        "stop_time_s": t_stop,
        "stop_position_m": result.at("x [m]", t_stop) if stopped else None,
        "oscillation_frequency_hz": oscillation_frequency(result) if stopped else None,
    }
    summary.update(_hold_figures(result, window))
    summary.update(
        {
            "velocity_m_s_at_100s": result.at("v [m/s]", result.t[-1]),
            "integration_wall_time_s": float(result.stats["wall_time_s"]),
            "build_wall_time_s": float(result.stats.get("build_wall_time_s", math.nan)),
            "downhill_force_N": car.m * car.g * math.sin(result.scenario.alpha),
            "method": result.stats.get("method", "idas"),
        }
    )
    return summary


def _hold_figures(result: SimulationResult, window: tuple[float, float] | str) -> dict:
    """Hold forces, positions and the creep over the window (None with notes outside)."""
    out: dict[str, object] = {}
    notes = {}
    for t in FIGURE_TIMES:
        held = not isinstance(window, str) and window[0] <= t <= window[1]
        out[f"hold_force_N_at_{t:.0f}s"] = result.at("Fx [N]", t) if held else None
        if not held:
            notes[t] = "not standing still" if isinstance(window, str) else "outside the window"
    out.update({f"position_m_at_{t:.0f}s": result.at("x [m]", t) for t in FIGURE_TIMES})
    if isinstance(window, str):
        out.update(creep_velocity_mm_s=None, creep_window_s=None, creep_velocity_note=window)
    else:
        (a, b), downhill = window, -math.copysign(1.0, result.scenario.alpha)
        dx = result.at("x [m]", b) - result.at("x [m]", a)
        out.update(creep_velocity_mm_s=downhill * dx / (b - a) * 1000.0, creep_window_s=[a, b])
    if notes:
        out["hold_force_note"] = "; ".join(f"at {t:.0f} s: {n}" for t, n in notes.items())
    return out


@dataclass(frozen=True, slots=True)
class HoldLinearization:
    """The held car linearized about its creep state.

    Attributes
    ----------
    state : ndarray
        Creep state (v [m/s], Omega [rad/s], xe [m]).
    eigenvalues : ndarray
        Eigenvalues of the Jacobian [1/s].
    frequency_hz : float
        Damped frequency of the oscillatory pair [Hz].
    damping_ratio : float
        Its damping ratio [-].
    sticking_frequency_hz : float
        sqrt(cx/m)/(2*pi), a patch that sticks (the paper's 3.4 Hz) [Hz].
    """

    state: np.ndarray
    eigenvalues: np.ndarray
    frequency_hz: float
    damping_ratio: float
    sticking_frequency_hz: float


def check_holdable(tire: TireParameters, car, *, alpha_deg: float, TBmax: float) -> None:
    """Refuse, in words, a slope the tire or a brake the car cannot be held with.

    At rest on the slope the tire must carry the downhill force
    m*g*sin(alpha), at most its peak FxM (at the load Fz = m*g*cos(alpha) for a
    load-dependent tire), and the brake the torque r*m*g*sin(alpha), at most
    TBmax.  ``r`` is the car's wheel radius (the tire's r0 for a car without one).

    Raises
    ------
    ParameterError
        On ``alpha_deg`` when the car slides, on ``TBmax`` when the brake slips,
        naming both figures [N, N m].
    """
    if not abs(require_finite("alpha_deg", alpha_deg)) < 90:
        raise ParameterError("alpha_deg", alpha_deg, "must lie in (-90, 90) degrees")
    require_nonnegative("TBmax", TBmax)
    alpha = math.radians(alpha_deg)
    downhill = abs(car.m * car.g * math.sin(alpha))
    FxM = tire.characteristic_at("x", car.m * car.g * math.cos(alpha))[1]
    if downhill > FxM:
        raise ParameterError(
            "alpha_deg",
            alpha_deg,
            f"m*g*sin(alpha) = {downhill:.1f} N exceeds the tire's FxM = {FxM:.6g} N:"
            " the car slides",
        )
    torque = getattr(car, "r", tire.r0) * downhill
    if torque > TBmax:
        raise ParameterError(
            "TBmax",
            TBmax,
            f"r*m*g*sin(alpha) = {torque:.1f} N m exceeds TBmax: the brake cannot hold the car",
        )


def hold_equations(tire: TireParameters, *, alpha: float, TBmax: float):
    """The creep equilibrium of the held car as SX expressions.

    Parameters
    ----------
    tire : TireParameters
        Fixes the structure; its values enter through ``p_model``.
    alpha : float
        Slope [rad].
    TBmax : float
        Brake capacity [N m].

    Returns
    -------
    z : SX (3,)
        The creep state (v [m/s], Omega [rad/s], xe [m]).
    p_model : SX
        The model values (:func:`~tmeasy_sym.params.layout.model_layout`).
    residual : SX (3,)
        (dv/dt, dOmega/dt, dxe/dt) at x = 0, TD = 0; zero at the creep state.
    """
    F = quarter_car_function(tire, "SX")
    layout = model_layout(tire)
    z, P = ca.SX.sym("z", 3), ca.SX.sym("p_model", layout.size)
    pt, pc = layout.part(P, "tire"), layout.part(P, "car")
    residual = F(ca.vertcat(0, z), 0.0, TBmax, alpha, pt, pc)[0][1:]
    return z, P, residual


def creep_rootfinder(z, P, residual) -> ca.Function:
    """Newton's method on :func:`hold_equations`: ``(guess, p_model) -> z*``."""
    return ca.rootfinder("creep", "newton", {"x": z, "p": P, "g": residual}, {"abstol": 1e-14})


def creep_guess(tire: TireParameters, car, alpha: float) -> list[float]:
    """Analytical creep state v = -vN*Fx/dF0, Omega = 0, xe = Fx/cx at Fx = m*g*sin(alpha)."""
    downhill = car.m * car.g * math.sin(alpha)
    return [-tire.vN * downhill / tire.dFx0, 0.0, downhill / tire.cx]


def hold_linearization(
    tire: TireParameters, car: QuarterCarParameters, *, alpha_deg: float, TBmax: float
) -> HoldLinearization:
    """Creep equilibrium of the braked car and the eigenvalues about it.

    The creep state solves dv/dt = dOmega/dt = dxe/dt = 0 with the brake
    holding (Newton from :func:`creep_guess`), after :func:`check_holdable`.

    Raises
    ------
    ParameterError
        The tire or the brake cannot hold the car (:func:`check_holdable`).
    """
    check_holdable(tire, car, alpha_deg=alpha_deg, TBmax=TBmax)
    alpha = math.radians(alpha_deg)
    z, P, residual = hold_equations(tire, alpha=alpha, TBmax=TBmax)
    p = model_layout(tire).pack(tire=tire, car=car)
    state = np.array(creep_rootfinder(z, P, residual)(creep_guess(tire, car, alpha), p)).ravel()
    J = np.array(ca.Function("J", [z, P], [ca.jacobian(residual, z)])(state, p))
    eig = np.linalg.eigvals(J)
    pair = eig[np.argmax(np.abs(eig.imag))]
    return HoldLinearization(
        state=state,
        eigenvalues=eig,
        frequency_hz=float(abs(pair.imag) / (2 * math.pi)),
        damping_ratio=float(-pair.real / abs(pair)),
        sticking_frequency_hz=math.sqrt(tire.cx / car.m) / (2 * math.pi),
    )
