"""The phased scenario as an integration problem, shared by IDAS and the compiled RODAS.

Each phase of a :class:`~tmeasy_sym.sim.scenario.Scenario` is integrated on
the normalized time tau in [0, 1] with dt = T*dtau: the phase duration T,
the torques' end values and the slope are parameters (:data:`PHASE_LAYOUT`)
ahead of the tire and car vectors.  :class:`PhaseProblem` is what an
integrator is given and :class:`PhaseRun` what it gives back.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..params.layout import ParameterLayout
from .scenario import IntegratorOptions, Scenario

#: Layout of the integrator parameter vector ahead of the tire and car values.
PHASE_PARAMETERS = ("TD0", "TD1", "TBmax0", "TBmax1", "T", "alpha")
PHASE_LAYOUT = ParameterLayout.group("phase", PHASE_PARAMETERS)


def car_phase_dae(F: ca.Function) -> dict:
    """A car model as an IDAS problem on normalized phase time.

    ``F`` is a car Function ``(state, TD, TBmax, alpha, p_tire, p_car) -> (ode, ...)``
    (the rigid quarter car, the vertical one, ...).  The DAE dict has
    ``p = (TD0, TD1, TBmax0, TBmax1, T, alpha, p_tire, p_car)``; TD and TBmax
    are linear in the normalized time tau, and the phase duration T scales
    the right-hand side.
    """
    # SX symbols inline F's expressions: IDAS then evaluates one SX graph (and its
    # Jacobian) instead of an MX call of an SX Function.
    state = ca.SX.sym("state", F.size1_in(0))
    tau = ca.SX.sym("tau")
    phase = ca.SX.sym("phase", PHASE_LAYOUT.size)
    p_tire, p_car = ca.SX.sym("p_tire", F.size1_in(4)), ca.SX.sym("p_car", F.size1_in(5))
    ph = PHASE_LAYOUT.unpack(phase)
    TD, TBmax = phase_inputs(ph, tau)
    ode = F(state, TD, TBmax, ph["alpha"], p_tire, p_car)[0]
    return {"x": state, "t": tau, "p": ca.vertcat(phase, p_tire, p_car), "ode": ph["T"] * ode}


def phase_inputs(phase: dict, tau):
    """(TD, TBmax) [N m] at normalized phase time ``tau``, linear in tau.

    ``phase`` maps the names of :data:`PHASE_LAYOUT` to values (numbers or
    CasADi expressions); ``tau`` is a number, an array or a symbol.
    """
    TD = phase["TD0"] + (phase["TD1"] - phase["TD0"]) * tau
    TBmax = phase["TBmax0"] + (phase["TBmax1"] - phase["TBmax0"]) * tau
    return TD, TBmax


def phase_parameters(scenario: Scenario, index: int) -> np.ndarray:
    """(TD0, TD1, TBmax0, TBmax1, T, alpha) of phase ``index`` (:data:`PHASE_LAYOUT`)."""
    phase = scenario.phases[index]
    TD0, TD1, TBmax0, TBmax1 = phase.torques
    return PHASE_LAYOUT.pack(
        {"TD0": TD0, "TD1": TD1, "TBmax0": TBmax0, "TBmax1": TBmax1},
        {"T": phase.duration, "alpha": scenario.alpha},
    )


def intervals(scenario: Scenario) -> list[int]:
    """Number of output intervals of each phase."""
    return [max(1, round(p.duration / scenario.output_step)) for p in scenario.phases]


@dataclass(frozen=True, slots=True)
class PhaseRun:
    """Raw result of one integration of a :class:`PhaseProblem`: grid, states, inputs, statistics.

    ``wall_time_s`` [s] is the integration alone; ``build_wall_time_s`` [s]
    the building (or the cache look-up) of the phases' integrators before it.
    """

    t: np.ndarray
    X: np.ndarray
    U: np.ndarray
    stats: list
    wall_time_s: float
    success: bool
    message: str
    build_wall_time_s: float = 0.0

    @classmethod
    def of_phases(
        cls,
        times: list[np.ndarray],
        states: list[np.ndarray],
        inputs: list[np.ndarray],
        stats: list,
        wall_time_s: float,
        success: bool,
        message: str,
        build_wall_time_s: float,
    ) -> PhaseRun:
        """The run of the phases' pieces: the grid, states and inputs joined.

        The inputs at each grid point are the first phase's start value at
        t = 0, else the value the phase that ends at that point had there
        (the next phase starts from it).
        """
        U = (
            np.hstack([inputs[0][:, :1]] + [u[:, 1:] for u in inputs])
            if inputs
            else np.zeros((2, 1))
        )
        return cls(
            np.concatenate(times),
            np.hstack(states),
            U,
            stats,
            wall_time_s,
            success,
            message,
            build_wall_time_s,
        )


@dataclass(frozen=True, slots=True, kw_only=True, eq=False)
class PhaseProblem:
    """What an integrator of the phased scenario needs: the car, the scenario, the start.

    One object for IDAS (:func:`tmeasy_sym.sim.simulation.integrate_phases`),
    the compiled RODAS loop
    (:func:`tmeasy_sym.codegen.variable_step.integrate_phases_rodas`) and the
    fixed-step schemes (:func:`tmeasy_sym.codegen.fixed_phases.integrate_phases_fixed`),
    all behind :func:`tmeasy_sym.sim.simulation.integrate`.

    Attributes
    ----------
    F : car Function ``(state, TD, TBmax, alpha, p_tire, p_car) -> (ode, ...)``
    scenario : Scenario
    x0 : initial state
    p_tire, p_car : parameter vectors
    options : IntegratorOptions
    max_step : largest step [s], or None
    """

    F: ca.Function
    scenario: Scenario
    x0: np.ndarray
    p_tire: np.ndarray
    p_car: np.ndarray
    options: IntegratorOptions
    max_step: float | None = None

    @property
    def p_model(self) -> np.ndarray:
        """``p_tire`` and ``p_car`` in one vector, as the phase DAE's ``p`` ends."""
        return np.concatenate([self.p_tire, self.p_car])

    def max_tau(self, duration: float) -> float | None:
        """The largest step in the normalized time of a phase of ``duration`` [s]."""
        return None if self.max_step is None else self.max_step / duration
