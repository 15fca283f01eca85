"""Scenarios as data: phases of driving and brake torque programs.

A scenario is a sequence of phases; within a phase the driving torque TD and
the brake capacity TBmax vary linearly from their start to their end values
(constant when no end value is given).  Phase boundaries are where the
integrator restarts, so steps in the torques cost nothing in accuracy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..errors import ParameterError, SimulationError
from ..params.checks import require_finite

#: Largest |torque| of a phase [N m]: far beyond any wheel, and finite in every product.
MAX_TORQUE = 1e7
#: Most points of a scenario's output grid (each a row of every output).
MAX_OUTPUT_POINTS = 2_000_000


@dataclass(frozen=True, slots=True, kw_only=True)
class Phase:
    """One phase of a torque program.

    Attributes
    ----------
    label : str
        What happens in the phase.
    duration : float
        Length of the phase [s], > 0.
    TD, TD_end : float
        Driving torque at the start and end of the phase [N m].
    TBmax, TBmax_end : float
        Brake capacity at the start and end [N m], >= 0.

    Every torque is at most :data:`MAX_TORQUE` in magnitude.
    """

    label: str
    duration: float = field(metadata={"unit": "s"})
    TD: float = field(default=0.0, metadata={"unit": "N m"})
    TD_end: float | None = field(default=None, metadata={"unit": "N m"})
    TBmax: float = field(default=0.0, metadata={"unit": "N m"})
    TBmax_end: float | None = field(default=None, metadata={"unit": "N m"})

    def __post_init__(self) -> None:
        for name in ("duration", "TD", "TD_end", "TBmax", "TBmax_end"):
            value = getattr(self, name)
            if value is not None:
                require_finite(f"phase '{self.label}'.{name}", value)
        for name in ("TD", "TD_end", "TBmax", "TBmax_end"):
            value = getattr(self, name)
            if value is not None and not abs(value) <= MAX_TORQUE:
                where = f"phase '{self.label}'.{name}"
                raise ParameterError(where, value, f"must satisfy |{name}| <= {MAX_TORQUE:g} N m")
        if not self.duration > 0:
            raise ParameterError(f"phase '{self.label}'.duration", self.duration, "must be > 0")
        for name in ("TBmax", "TBmax_end"):
            value = getattr(self, name)
            if value is not None and value < 0:
                raise ParameterError(f"phase '{self.label}'.{name}", value, "must be >= 0")

    @property
    def torques(self) -> tuple[float, float, float, float]:
        """(TD start, TD end, TBmax start, TBmax end) [N m]."""
        TD_end = self.TD if self.TD_end is None else self.TD_end
        TB_end = self.TBmax if self.TBmax_end is None else self.TBmax_end
        return (self.TD, TD_end, self.TBmax, TB_end)


@dataclass(frozen=True, slots=True, kw_only=True)
class Scenario:
    """A quarter-car maneuver on a slope.

    Attributes
    ----------
    name : str
    alpha_deg : float
        Slope [deg], positive when +x goes uphill; |alpha_deg| < 90.
    phases : tuple of Phase
    x0, v0, Omega0, xe0 : float
        Initial state [m], [m/s], [rad/s], [m].
    output_step : float
        Spacing of the output grid [s], > 0; the grid has at most
        :data:`MAX_OUTPUT_POINTS` points.
    """

    name: str
    alpha_deg: float
    phases: tuple[Phase, ...]
    x0: float = 0.0
    v0: float = 0.0
    Omega0: float = 0.0
    xe0: float = 0.0
    output_step: float = 0.005

    def __post_init__(self) -> None:
        for name in ("alpha_deg", "x0", "v0", "Omega0", "xe0", "output_step"):
            require_finite(name, getattr(self, name))
        if not abs(self.alpha_deg) < 90:
            raise ParameterError("alpha_deg", self.alpha_deg, "must satisfy |alpha_deg| < 90")
        if not self.output_step > 0:
            raise ParameterError("output_step", self.output_step, "must be > 0")
        if not self.phases or not all(isinstance(p, Phase) for p in self.phases):
            raise ParameterError("phases", self.phases, "must be a non-empty tuple of Phase")
        points = self.duration / self.output_step
        if not points <= MAX_OUTPUT_POINTS:
            raise ParameterError(
                "output_step",
                self.output_step,
                f"gives {points:.3g} output points over {self.duration:g} s,"
                f" more than {MAX_OUTPUT_POINTS:g}: shorten the maneuver or coarsen the grid",
            )

    @property
    def duration(self) -> float:
        """Total length [s]."""
        return sum(p.duration for p in self.phases)

    @property
    def alpha(self) -> float:
        """Slope [rad]."""
        return math.radians(self.alpha_deg)

    def initial_state(self) -> tuple[float, float, float, float]:
        """(x, v, Omega, xe) at t = 0."""
        return (self.x0, self.v0, self.Omega0, self.xe0)


#: Integration methods of :class:`IntegratorOptions`.
METHODS = ("auto", "idas", "rodas")


def phase_start(scenario, label: str) -> float:
    """Start time [s] of the phase labelled ``label`` of ``scenario``.

    Any scenario whose ``phases`` have a ``label`` and a ``duration`` (the
    quarter car's :class:`Scenario`, the vehicle's ``VehicleScenario``).

    Raises
    ------
    SimulationError
        The scenario has no such phase.
    """
    start = 0.0
    for phase in scenario.phases:
        if phase.label == label:
            return start
        start += phase.duration
    name = getattr(scenario, "name", "")
    raise SimulationError(f"the scenario '{name}' has no phase '{label}'")


@dataclass(frozen=True, slots=True, kw_only=True)
class IntegratorOptions:
    """Options of the integration.

    Attributes
    ----------
    reltol, abstol : float
        Relative and absolute tolerance (IDAS's weighted RMS norm, the same
        norm in RODAS).
    max_num_steps : int
        Step limit per phase.
    method : str
        ``"auto"`` (default): for :func:`~tmeasy_sym.sim.simulation.simulate`
        the compiled variable-step RODAS4 loop of
        :mod:`tmeasy_sym.codegen.variable_step` where a C compiler builds it
        and its kernel loads (about 10x faster than IDAS on the hill, 1.5e-8
        m from it, ``benchmarks/bench_hill.py``; it compiles once per tire
        structure into the kernel cache, about 1.2 s), else IDAS; the vertical
        car, the parking wheel and the two-track vehicle have no compiled
        loop, their ``"auto"`` is IDAS.  ``"idas"``: SUNDIALS IDAS through
        CasADi, the model's reference integrator, everywhere; ``"rodas"``:
        the compiled loop or an error.  The method used is in the result's
        ``stats["method"]``.
    """

    reltol: float = 1e-8
    abstol: float = 1e-10
    max_num_steps: int = 200_000
    method: str = "auto"

    def __post_init__(self) -> None:
        for name in ("reltol", "abstol"):
            value = getattr(self, name)
            require_finite(name, value)
            if not value > 0:
                raise ParameterError(name, value, "must be > 0")
        if not isinstance(self.max_num_steps, int) or self.max_num_steps < 1:
            raise ParameterError("max_num_steps", self.max_num_steps, "must be an integer >= 1")
        if self.method not in METHODS:
            raise ParameterError("method", self.method, f"must be one of {', '.join(METHODS)}")
