"""The description of an optimal control problem: data only, no NLP.

An :class:`OptimalControlProblem` names its states (with scales, bounds,
start and end values), its controls (bounds, optional rate limits), its
parameters (the NLP parameter vector P, changed without a rebuild), the
model ``(x, u, p) -> xdot`` (:func:`ocp.core.model.model_function` makes it
from any named tmeasy_sym Function), path, start and end constraints, the
cost and the end time.  :mod:`ocp.core.transcription` turns it into an NLP.

Units are the model's own (SI for tmeasy_sym): every number given here is
in the unit of the state, control or parameter it belongs to.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca

from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.checks import require_finite, require_positive


def _bound(name: str, value: float) -> float:
    """A bound: a real number, inf allowed (nan and non-numbers refused)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or math.isnan(value):
        raise ParameterError(name, value, "must be a real number (inf allowed)")
    return float(value)


def _bounds(name: str, lower: float, upper: float) -> None:
    if _bound(f"{name}.lower", lower) > _bound(f"{name}.upper", upper):
        raise ParameterError(f"{name}.lower", lower, f"must be <= {name}.upper = {upper!r}")


@dataclass(frozen=True, slots=True, kw_only=True)
class State:
    """One state of the model, in the model's own unit.

    Attributes
    ----------
    name : str
    scale : float
        The NLP carries x/scale (> 0): choose the state's typical magnitude.
    lower, upper : float
        Bounds on the way (inf for none).
    start, end : float or None
        Fixed value at t = 0 and at the end time; None leaves it free
        (within the bounds and the start and end constraints).
    unit : str
        For labels (``"m/s"``).
    """

    name: str
    scale: float = 1.0
    lower: float = -math.inf
    upper: float = math.inf
    start: float | None = None
    end: float | None = None
    unit: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise ParameterError("State.name", self.name, "must be an identifier")
        require_positive(f"{self.name}.scale", self.scale)
        _bounds(self.name, self.lower, self.upper)
        for which in ("start", "end"):
            value = getattr(self, which)
            if value is not None:
                require_finite(f"{self.name}.{which}", value)


@dataclass(frozen=True, slots=True, kw_only=True)
class Control:
    """One control, piecewise constant on the mesh (or, with a rate limit, a state).

    Attributes
    ----------
    name : str
    lower, upper : float
        Bounds (finite: the control is scaled by the larger magnitude).
    rate : float or None
        A limit of |du/dt| [unit/s]: the control becomes a state whose rate
        is the NLP's control, bounded by +-rate.
    start : float or None
        With a rate limit: u(0) (None: free within the bounds).
    unit : str
    """

    name: str
    lower: float
    upper: float
    rate: float | None = None
    start: float | None = None
    unit: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise ParameterError("Control.name", self.name, "must be an identifier")
        require_finite(f"{self.name}.lower", self.lower)
        require_finite(f"{self.name}.upper", self.upper)
        _bounds(self.name, self.lower, self.upper)
        if self.lower == self.upper:
            raise ParameterError(f"{self.name}.upper", self.upper, "must be > lower")
        if self.rate is not None:
            require_positive(f"{self.name}.rate", self.rate)
        if self.start is not None:
            require_finite(f"{self.name}.start", self.start)
            if not self.lower <= self.start <= self.upper:
                rule = f"must lie in [{self.lower:g}, {self.upper:g}]"
                raise ParameterError(f"{self.name}.start", self.start, rule)

    @property
    def scale(self) -> float:
        """max(|lower|, |upper|): the NLP carries u/scale."""
        return max(abs(self.lower), abs(self.upper))


@dataclass(frozen=True, slots=True, kw_only=True)
class Constraint:
    """``lower <= g(...) <= upper`` of a CasADi Function ``g``.

    Path constraints take ``(x, u, p)``, start and end constraints
    ``(x, p)``; x, u, p in the model's units.  ``lower``/``upper`` are
    numbers (one per output entry, or one for all).
    """

    function: ca.Function
    lower: float | tuple[float, ...] = 0.0
    upper: float | tuple[float, ...] = 0.0
    name: str = "constraint"


@dataclass(frozen=True, slots=True, kw_only=True)
class EndTime:
    """The end time T [s]: fixed (``value``) or free in [lower, upper] from ``guess``.

    ``scale`` [s] is the NLP's unit of time (default: ``value`` or ``guess``).
    """

    value: float | None = None
    lower: float = 0.0
    upper: float = math.inf
    guess: float | None = None
    scale: float | None = None

    def __post_init__(self) -> None:
        if self.value is not None:
            require_positive("end_time.value", self.value)
            return
        if self.guess is None:
            raise ParameterError("end_time.guess", None, "a free end time needs a guess [s]")
        require_positive("end_time.guess", self.guess)
        _bounds("end_time", self.lower, self.upper)
        if not self.lower <= self.guess <= self.upper:
            raise ParameterError("end_time.guess", self.guess, "must lie within the bounds")

    @property
    def free(self) -> bool:
        return self.value is None

    @property
    def time_scale(self) -> float:
        return float(self.scale or self.value or self.guess)


@dataclass(frozen=True, slots=True, kw_only=True)
class Cost:
    """J = mayer(x(T), T, p)/scale + integral of lagrange(x, u, p) dt/scale
    + control_change * sum over intervals of ((u[k+1] - u[k])/u_scale)^2.

    ``mayer`` is a Function ``(x, T, p) -> scalar``, ``lagrange`` one of
    ``(x, u, p) -> scalar`` (None for none); ``scale`` > 0 makes J O(1).
    A maximization is the minimization of the negated quantity.
    """

    mayer: ca.Function | None = None
    lagrange: ca.Function | None = None
    control_change: float = 0.0
    scale: float = 1.0

    def __post_init__(self) -> None:
        require_positive("cost.scale", self.scale)
        if self.control_change < 0:
            raise ParameterError("cost.control_change", self.control_change, "must be >= 0")
        if self.mayer is None and self.lagrange is None and self.control_change == 0:
            raise ParameterError("cost", None, "needs a mayer or a lagrange term")


@dataclass(frozen=True, slots=True, kw_only=True)
class OptimalControlProblem:
    """An optimal control problem for :func:`ocp.core.solve.build_solver`.

    Attributes
    ----------
    model : casadi.Function
        ``(x, u, p) -> (xdot, outputs...)``: the first output the state
        derivative, the further ones named outputs (kept in the solution).
    states, controls : tuple of State, Control
        In the model's order (x and u of ``model``).
    parameters : tuple of str
        Names of the entries of p (the model's third input), in order.
    values : tuple of float
        Default values of p (one per name); a solve may pass others.
    end_time : EndTime
    cost : Cost
    path, start, end : tuple of Constraint
    slip : SlipVariable or None
        The stand-still slip handling (:mod:`ocp.core.slip`).
    name : str
    """

    model: ca.Function
    states: tuple[State, ...]
    controls: tuple[Control, ...]
    parameters: tuple[str, ...]
    values: tuple[float, ...]
    end_time: EndTime
    cost: Cost
    path: tuple[Constraint, ...] = ()
    start: tuple[Constraint, ...] = ()
    end: tuple[Constraint, ...] = ()
    slip: object | None = None
    name: str = "ocp"
    outputs: tuple[str, ...] = field(default=(), init=False)

    def __post_init__(self) -> None:
        if not isinstance(self.model, ca.Function) or self.model.n_in() != 3:
            raise ParameterError("model", self.model, "must be a casadi.Function (x, u, p)")
        inputs = (
            ("states", len(self.states)),
            ("controls", len(self.controls)),
            ("parameters", len(self.parameters)),
        )
        for i, (what, n) in enumerate(inputs):
            if self.model.numel_in(i) != n:
                rule = f"must have {self.model.numel_in(i)} entries (the model's input {i})"
                raise ParameterError(what, n, rule)
        if self.model.numel_out(0) != len(self.states):
            raise ParameterError("model", self.model.name(), "its first output must be xdot")
        if len(self.values) != len(self.parameters):
            raise ParameterError("values", len(self.values), "must give one per parameter")
        for name, value in zip(self.parameters, self.values, strict=True):
            require_finite(name, value)
        names = [s.name for s in self.states] + [c.name for c in self.controls]
        if len(set(names)) != len(names):
            raise ParameterError("states", names, "state and control names must be distinct")
        outputs = tuple(self.model.name_out(i) for i in range(1, self.model.n_out()))
        object.__setattr__(self, "outputs", outputs)

    def index(self, name: str) -> int:
        """Position of state ``name`` in x."""
        for i, s in enumerate(self.states):
            if s.name == name:
                return i
        raise ParameterError("state", name, f"must be one of {[s.name for s in self.states]}")

    def parameter_index(self, name: str) -> int:
        """Position of parameter ``name`` in p."""
        if name not in self.parameters:
            raise ParameterError("parameter", name, "is not a parameter of the problem")
        return self.parameters.index(name)

    def parameter_vector(self, **changes: float):
        """p with the defaults and ``changes`` by name."""
        p = list(self.values)
        for name, value in changes.items():
            p[self.parameter_index(name)] = require_finite(name, value)
        return p
