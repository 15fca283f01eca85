"""The description of an optimal control problem: data only, no NLP.

An :class:`OptimalControlProblem` names its states (with scales, bounds,
start and end values), its controls (bounds, optional rate limits), its
parameters (the NLP parameter vector P, changed without a rebuild), the
model ``(x, u, p) -> xdot`` (:func:`ocp.core.model.model_function` makes it
from any named tmeasy_sym Function), path, start and end constraints, the
cost and the end time.  A model with algebraic states z (an index-1 DAE,
such as the two-track vehicle's load transfer) is ``(x, z, u, p) -> (ode,
alg)`` with the algebraic states in ``algebraic``.
:mod:`ocp.core.transcription` turns it into an NLP.

Units are the model's own (SI for tmeasy_sym): every number given here is
in the unit of the state, control or parameter it belongs to.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca

from tmeasy_sym.errors import ParameterError
from tmeasy_sym.params.checks import require_finite, require_nonnegative, require_positive

from .quantity import check_names, check_quantity, is_number, number, quantity
from .slip import SlipVariable, speed_states

#: A value that may follow the parameters (:mod:`ocp.core.quantity`).
Quantity = float | str | ca.Function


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

    Every value but the name and the unit is a quantity
    (:mod:`ocp.core.quantity`): a number, the name of a parameter, or a
    casadi.Function ``p -> value``; then it follows the parameters a solve is
    given, without a rebuild (a scale inside the NLP, a bound, a start or end
    value per solve).

    Attributes
    ----------
    name : str
    scale : quantity
        The NLP carries x/scale (> 0): choose the state's typical magnitude.
    lower, upper : quantity
        Bounds on the way (inf for none).
    start, end : quantity or None
        Fixed value at t = 0 and at the end time; None leaves it free
        (within the bounds and the start and end constraints).
    unit : str
        For labels (``"m/s"``).
    """

    name: str
    scale: Quantity = 1.0
    lower: Quantity = -math.inf
    upper: Quantity = math.inf
    start: Quantity | None = None
    end: Quantity | None = None
    unit: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise ParameterError("State.name", self.name, "must be an identifier")
        if is_number(self.scale):
            require_positive(f"{self.name}.scale", self.scale)
        check_quantity(f"{self.name}.scale", self.scale)
        check_quantity(f"{self.name}.lower", self.lower, infinite=True)
        check_quantity(f"{self.name}.upper", self.upper, infinite=True)
        if is_number(self.lower) and is_number(self.upper):
            _bounds(self.name, self.lower, self.upper)
        for which in ("start", "end"):
            value = getattr(self, which)
            if value is not None:
                check_quantity(f"{self.name}.{which}", value)


@dataclass(frozen=True, slots=True, kw_only=True)
class Control:
    """One control, piecewise constant on the mesh (or, with a rate limit, a state).

    ``lower``, ``upper``, ``rate`` and ``start`` are quantities
    (:mod:`ocp.core.quantity`: a number, a parameter's name or a Function of p).

    Attributes
    ----------
    name : str
    lower, upper : quantity
        Bounds (finite).
    scale : quantity or None
        The NLP carries u/scale (> 0); None (default): the larger magnitude
        of the bounds, max(|lower|, |upper|).  Give the control's typical
        magnitude where a bound is far from it (a steering angle bounded at
        0.5 rad that stays below 0.05): the control penalty
        (``Cost.control_change``) weighs the changes of u/scale.
    rate : quantity or None
        A limit of |du/dt| [unit/s]: the control becomes a state whose rate
        is the NLP's control, bounded by +-rate.
    regularization : quantity
        Weight w >= 0 of w*sum over the intervals of (u_k/scale)^2 in the
        cost (default 0): a Tikhonov term, zero with zero gradient where u
        = 0, that gives IPOPT curvature in a direction the problem leaves
        flat (a mirror-symmetric stop's steering).  For a rate-limited
        control it weighs the rate.
    slew : quantity or None
        A limit of the steps of the piecewise-constant control [unit/s]:
        |u_k - u_(k-1)| <= slew*(h_(k-1) + h_k)/2 (h_k interval k's
        duration), and |u_0 - start| <= slew*h_0 where ``start`` is given.
        The control stays piecewise constant (a zero-order hold with a slew
        limit, a brake torque that takes 0.1 s to build up); the rows follow
        the durations, also those of a placed mesh.  Not with ``rate``.
    start : quantity or None
        With a rate limit: u(0) (None: free within the bounds); with a slew
        limit: the value before the first interval.
    unit : str
    """

    name: str
    lower: Quantity
    upper: Quantity
    rate: Quantity | None = None
    start: Quantity | None = None
    unit: str = ""
    scale: Quantity | None = None
    regularization: Quantity = 0.0
    slew: Quantity | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise ParameterError("Control.name", self.name, "must be an identifier")
        check_quantity(f"{self.name}.lower", self.lower)
        check_quantity(f"{self.name}.upper", self.upper)
        if self.scale is not None:
            check_quantity(f"{self.name}.scale", self.scale)
            if is_number(self.scale):
                require_positive(f"{self.name}.scale", self.scale)
        check_quantity(f"{self.name}.regularization", self.regularization)
        if is_number(self.regularization):
            require_nonnegative(f"{self.name}.regularization", self.regularization)
        numbers = is_number(self.lower) and is_number(self.upper)
        if numbers:
            _bounds(self.name, self.lower, self.upper)
            if self.lower == self.upper:
                raise ParameterError(f"{self.name}.upper", self.upper, "must be > lower")
        if self.rate is not None:
            check_quantity(f"{self.name}.rate", self.rate)
            if is_number(self.rate):
                require_positive(f"{self.name}.rate", self.rate)
        if self.slew is not None:
            if self.rate is not None:
                rule = "must be None with a rate limit (a control has one or the other)"
                raise ParameterError(f"{self.name}.slew", self.slew, rule)
            check_quantity(f"{self.name}.slew", self.slew)
            if is_number(self.slew):
                require_positive(f"{self.name}.slew", self.slew)
        if self.start is not None:
            check_quantity(f"{self.name}.start", self.start)
            if numbers and is_number(self.start) and not self.lower <= self.start <= self.upper:
                rule = f"must lie in [{self.lower:g}, {self.upper:g}]"
                raise ParameterError(f"{self.name}.start", self.start, rule)

    @property
    def follows(self) -> bool:
        """Whether the scale follows the parameters: the given one, or (None) a bound."""
        if self.scale is not None:
            return not is_number(self.scale)
        return not (is_number(self.lower) and is_number(self.upper))

    def scale_at(self, parameters: tuple[str, ...], p):
        """The scale at p: ``scale``, else max(|lower|, |upper|) (a float where it does
        not follow p, else an expression of ``p``, numbers or symbols alike)."""
        if self.scale is not None:
            if is_number(self.scale):
                return float(self.scale)
            return quantity(self.scale, parameters, p)
        if is_number(self.lower) and is_number(self.upper):
            return float(max(abs(self.lower), abs(self.upper)))
        lo, hi = (quantity(q, parameters, p) for q in (self.lower, self.upper))
        return ca.fmax(ca.fabs(lo), ca.fabs(hi))


@dataclass(frozen=True, slots=True, kw_only=True)
class Constraint:
    """``lower <= g(...) <= upper`` of a CasADi Function ``g``.

    Path constraints take ``(x, u, p)``, start and end constraints
    ``(x, p)``; x, u, p in the model's units.  ``lower``/``upper`` are
    numbers (one per output entry, or one for all).

    ``window = (a, b)`` (a path constraint on a mesh placed in a state,
    :meth:`ocp.core.transcription.Transcription.placed`): the constraint
    holds only where that state lies in [a, b], that is at the collocation
    points of the intervals between the mesh points a and b and at the
    node of a itself (not at t = 0, as no path constraint does).  a and b
    must be mesh points, so that no interval lies partly inside (a gate of
    a course, a speed limit on a stretch of road).
    """

    function: ca.Function
    lower: float | tuple[float, ...] = 0.0
    upper: float | tuple[float, ...] = 0.0
    name: str = "constraint"
    window: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if self.window is not None:
            object.__setattr__(self, "window", check_window(f"{self.name}.window", self.window))


def _finite_above_zero(name: str, value: float, where: str, strict: bool = True) -> None:
    """``value`` (a quantity at a solve's p) finite and > 0 (``strict``) or >= 0.

    Raises
    ------
    ParameterError
        Naming ``name``, the value and ``where``.
    """
    if not (math.isfinite(value) and (value > 0 if strict else value >= 0)):
        rule = f"must be finite and {'>' if strict else '>='} 0 at {where}"
        raise ParameterError(name, value, rule)


def check_window(name: str, window) -> tuple[float, float]:
    """``window`` as (a, b), two finite numbers a < b.

    Raises
    ------
    ParameterError
        Naming ``name``, the value and the rule.
    """
    try:
        a, b = (float(v) for v in window)
    except (TypeError, ValueError):
        a = b = math.nan
    if not (math.isfinite(a) and math.isfinite(b) and a < b):
        rule = "must be two finite numbers a < b (the mesh state's range)"
        raise ParameterError(name, window, rule)
    return a, b


@dataclass(frozen=True, slots=True, kw_only=True)
class EndTime:
    """The end time T [s]: fixed (``value``) or free in [lower, upper] from ``guess``.

    ``scale`` [s] is the NLP's unit of time (default: ``value`` or ``guess``).
    ``value``, ``lower``, ``upper`` and ``scale`` are quantities
    (:mod:`ocp.core.quantity`: a number, a parameter's name or a Function of p);
    ``guess`` is a number.
    """

    value: Quantity | None = None
    lower: Quantity = 0.0
    upper: Quantity = math.inf
    guess: float | None = None
    scale: Quantity | None = None

    def __post_init__(self) -> None:
        if self.scale is not None:
            check_quantity("end_time.scale", self.scale)
            if is_number(self.scale):
                require_positive("end_time.scale", self.scale)
        if self.value is not None:
            check_quantity("end_time.value", self.value)
            if is_number(self.value):
                require_positive("end_time.value", self.value)
            return
        if self.guess is None:
            raise ParameterError("end_time.guess", None, "a free end time needs a guess [s]")
        require_positive("end_time.guess", self.guess)
        check_quantity("end_time.lower", self.lower, infinite=True)
        check_quantity("end_time.upper", self.upper, infinite=True)
        if is_number(self.lower) and is_number(self.upper):
            _bounds("end_time", self.lower, self.upper)
            if not self.lower <= self.guess <= self.upper:
                raise ParameterError("end_time.guess", self.guess, "must lie within the bounds")

    @property
    def free(self) -> bool:
        return self.value is None

    @property
    def time_scale(self) -> Quantity:
        """The NLP's unit of time: ``scale``, else ``value``, else ``guess`` (a float
        where it is a number)."""
        for q in (self.scale, self.value, self.guess):
            if q is not None:
                return float(q) if is_number(q) else q
        raise AssertionError("unreachable: a fixed or a guessed end time")


@dataclass(frozen=True, slots=True, kw_only=True)
class Cost:
    """J = mayer(x(T), T, p)/scale + integral of lagrange(x, u, p) dt/scale
    + control_change * sum over intervals of ((u[k+1] - u[k])/u_scale)^2.

    ``mayer`` is a Function ``(x, T, p) -> scalar``, ``lagrange`` one of
    ``(x, u, p) -> scalar`` (None for none); ``scale`` > 0 makes J O(1).
    A maximization is the minimization of the negated quantity.
    ``initial`` ``(x(0), p) -> scalar`` adds a term of the start state (the
    entry speed where it is free), also over ``scale``.  ``window = (a, b)``
    (a mesh placed in a state) integrates ``lagrange`` only over the
    intervals between the mesh points a and b (the time on a timed
    stretch of a course).
    """

    mayer: ca.Function | None = None
    lagrange: ca.Function | None = None
    control_change: float = 0.0
    scale: float = 1.0
    initial: ca.Function | None = None
    window: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        require_positive("cost.scale", self.scale)
        if self.control_change < 0:
            raise ParameterError("cost.control_change", self.control_change, "must be >= 0")
        terms = (self.mayer, self.lagrange, self.initial)
        if all(t is None for t in terms) and self.control_change == 0:
            raise ParameterError("cost", None, "needs a mayer, lagrange or initial term")
        if self.window is not None:
            if self.lagrange is None:
                raise ParameterError("cost.window", self.window, "needs a lagrange term")
            object.__setattr__(self, "window", check_window("cost.window", self.window))


@dataclass(frozen=True, slots=True, kw_only=True)
class OptimalControlProblem:
    """An optimal control problem for :func:`ocp.core.solve.build_solver`.

    Attributes
    ----------
    model : casadi.Function
        ``(x, u, p) -> (xdot, outputs...)``: the first output the state
        derivative, the further ones named outputs (kept in the solution).
        With ``algebraic`` states: ``(x, z, u, p) -> (ode, alg, outputs...)``,
        ``ode`` = dx/dt and ``alg`` the residuals that vanish on the solution
        (an index-1 DAE: d alg/dz regular), one per algebraic state and in its
        unit (the NLP divides residual i by the scale of algebraic state i).
    states, controls : tuple of State, Control
        In the model's order (x and u of ``model``).
    algebraic : tuple of State
        The algebraic states z, in the model's order (default none).  Their
        scale and bounds count; they have no start or end value of their
        own (their values follow from the states and controls), and the
        path and end constraints and the cost see x and u only (bound an
        algebraic state where it needs a limit).
    parameters : tuple of str
        Names of the entries of p (the model's third input), in order.
    values : tuple of float
        Default values of p (one per name); a solve may pass others.
    end_time : EndTime
    cost : Cost
    path, start, end : tuple of Constraint
    slip : SlipVariable, tuple of SlipVariable, or None
        The stand-still slip handling (:mod:`ocp.core.slip`), one per wheel;
        a vehicle's wheels with their corner speeds as Functions of x and p.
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
    algebraic: tuple[State, ...] = ()
    outputs: tuple[str, ...] = field(default=(), init=False)

    def __post_init__(self) -> None:
        dae = bool(self.algebraic)
        signature = "(x, z, u, p)" if dae else "(x, u, p)"
        if not isinstance(self.model, ca.Function) or self.model.n_in() != 3 + dae:
            raise ParameterError("model", self.model, f"must be a casadi.Function {signature}")
        inputs = (
            ("states", len(self.states)),
            *((("algebraic", len(self.algebraic)),) if dae else ()),
            ("controls", len(self.controls)),
            ("parameters", len(self.parameters)),
        )
        for i, (what, n) in enumerate(inputs):
            if self.model.numel_in(i) != n:
                rule = f"must have {self.model.numel_in(i)} entries (the model's input {i})"
                raise ParameterError(what, n, rule)
        if self.model.numel_out(0) != len(self.states):
            raise ParameterError("model", self.model.name(), "its first output must be xdot")
        if dae and (self.model.n_out() < 2 or self.model.numel_out(1) != len(self.algebraic)):
            rule = f"its second output must be the {len(self.algebraic)} algebraic residuals"
            raise ParameterError("model", self.model.name(), rule)
        for z in self.algebraic:
            if not isinstance(z, State):
                raise ParameterError("algebraic", z, "must be State objects")
            for which in ("start", "end"):
                if getattr(z, which) is not None:
                    rule = "an algebraic state has none (its value follows from the others)"
                    raise ParameterError(f"{z.name}.{which}", getattr(z, which), rule)
        self._check_slips()
        if len(self.values) != len(self.parameters):
            raise ParameterError("values", len(self.values), "must give one per parameter")
        for name, value in zip(self.parameters, self.values, strict=True):
            require_finite(name, value)
        names = [s.name for s in (*self.states, *self.algebraic)]
        names += [c.name for c in self.controls]
        if len(set(names)) != len(names):
            rule = "state, algebraic state and control names must be distinct"
            raise ParameterError("states", names, rule)
        first = 2 if dae else 1
        outputs = tuple(self.model.name_out(i) for i in range(first, self.model.n_out()))
        object.__setattr__(self, "outputs", outputs)
        for field_name, value in self.quantities():
            check_names(field_name, value, self.parameters)
        for where in ("start", "end"):
            for c in getattr(self, where):
                if c.window is not None:
                    rule = "only a path constraint has a window"
                    raise ParameterError(f"{c.name}.window", c.window, rule)
        self.check_values(self.values, "the default values")

    def quantities(self):
        """(field, quantity) of every state, control, end-time and slip value that may
        follow p."""
        for s in (*self.states, *self.algebraic):
            for which in ("scale", "lower", "upper", "start", "end"):
                value = getattr(s, which)
                if value is not None:
                    yield f"{s.name}.{which}", value
        for c in self.controls:
            for which in ("lower", "upper", "rate", "start", "scale", "regularization", "slew"):
                value = getattr(c, which)
                if value is not None:
                    yield f"{c.name}.{which}", value
        et = self.end_time
        for which in ("value", "lower", "upper", "scale"):
            value = getattr(et, which)
            if value is not None:
                yield f"end_time.{which}", value
        for label, slip in self.slip_labels():
            for which in ("radius", "vN", "hx", "peak_slip", "onset"):
                yield f"{label}.{which}", getattr(slip, which)
            if slip.locked_speed is not None:
                yield f"{label}.locked_speed", slip.locked_speed

    @property
    def slips(self) -> tuple:
        """The slip variables: ``slip`` as a tuple (empty for None)."""
        if self.slip is None:
            return ()
        return tuple(self.slip) if isinstance(self.slip, (tuple, list)) else (self.slip,)

    def slip_labels(self):
        """(field name, SlipVariable): ``slip`` for one, ``slip[i]`` for several."""
        slips = self.slips
        if len(slips) == 1 and not isinstance(self.slip, (tuple, list)):
            return [("slip", slips[0])]
        return [(f"slip[{i}]", s) for i, s in enumerate(slips)]

    def _check_slips(self) -> None:
        """Each slip variable's wheel a state, distinct; its speed a state that is no
        wheel, or a Function (x, p) -> v of the right sizes that no wheel enters."""
        if isinstance(self.slip, (tuple, list)) and not self.slip:
            raise ParameterError("slip", "()", "must name at least one SlipVariable (or be None)")
        states = [s.name for s in self.states]
        labels = self.slip_labels()
        for label, slip in labels:
            if not isinstance(slip, SlipVariable):
                raise ParameterError(label, slip, "must be a SlipVariable")
        wheels = [slip.wheel for _, slip in labels]
        for k, (label, slip) in enumerate(labels):
            if slip.wheel not in states:
                raise ParameterError(f"{label}.wheel", slip.wheel, f"must be one of {states}")
            if slip.wheel in wheels[:k]:
                raise ParameterError(f"{label}.wheel", slip.wheel, "must be one slip's only")
            if slip.rolling_start and self.states[states.index(slip.wheel)].start is not None:
                rule = "must be False where the wheel's start is fixed (it fixes sigma(0))"
                raise ParameterError(f"{label}.rolling_start", True, rule)
            if slip.speed_state:
                if slip.speed not in states or slip.speed in wheels:
                    rule = f"must be a state that is no slip's wheel ({states}, wheels {wheels})"
                    raise ParameterError(f"{label}.speed", slip.speed, rule)
                if slip.variable:
                    self._check_fixed_speed(slip)
                continue
            f = slip.speed
            if not slip.variable:
                rule = "must be a state's name where variable=False (the slip bound's rows)"
                raise ParameterError(f"{label}.speed", f.name(), rule)
            if f.numel_in(0) != len(states) or f.numel_in(1) != len(self.parameters):
                rule = (
                    f"must take (x, p) with {len(states)} states and"
                    f" {len(self.parameters)} parameters"
                )
                raise ParameterError(f"{label}.speed", f.name(), rule)
            used = speed_states(slip, tuple(states), len(self.parameters))
            on_wheels = [states[i] for i in used if states[i] in wheels]
            if on_wheels:
                rule = f"must not depend on a wheel state (it does on {on_wheels})"
                raise ParameterError(f"{label}.speed", f.name(), rule)
            self._check_fixed_speed(slip)

    def _check_fixed_speed(self, slip) -> None:
        """A slip variable's fixed start or end (the wheel's) needs v there: every state
        its speed depends on fixed at the same end."""
        names = tuple(s.name for s in self.states)
        needed = [self.states[i] for i in speed_states(slip, names, len(self.parameters))]
        wheel = self.states[self.index(slip.wheel)]
        for which in ("start", "end"):
            if getattr(wheel, which) is None:
                continue
            for s in needed:
                if getattr(s, which) is None:
                    rule = (
                        f"a fixed wheel {which} needs a fixed speed {which} with a slip variable"
                    )
                    if not slip.speed_state:
                        rule += f" (the speed of wheel {slip.wheel} depends on it)"
                    raise ParameterError(f"{s.name}.{which}", None, rule)

    def value(self, q, P) -> float:
        """The quantity ``q`` at the numeric parameters ``P``."""
        return number(q, self.parameters, P)

    def check_values(self, P, where: str = "p") -> None:
        """The rules the quantities must keep at the numeric ``P``: scales and a fixed end
        time > 0, finite scales, starts and ends, lower <= upper (a ParameterError naming
        the field, its value and ``where``)."""
        for s in (*self.states, *self.algebraic):
            _finite_above_zero(f"{s.name}.scale", self.value(s.scale, P), where)
            lo, hi = self.value(s.lower, P), self.value(s.upper, P)
            if math.isnan(lo) or math.isnan(hi) or lo > hi:
                raise ParameterError(
                    f"{s.name}.lower", lo, f"must be <= upper = {hi!r} at {where}"
                )
            for which in ("start", "end"):
                q = getattr(s, which)
                if q is not None and not math.isfinite(self.value(q, P)):
                    raise ParameterError(
                        f"{s.name}.{which}", self.value(q, P), f"must be finite at {where}"
                    )
        for c in self.controls:
            weight = self.value(c.regularization, P)
            _finite_above_zero(f"{c.name}.regularization", weight, where, strict=False)
            for which in ("scale", "rate", "slew"):
                q = getattr(c, which)
                if q is not None:
                    _finite_above_zero(f"{c.name}.{which}", self.value(q, P), where)
            lo, hi = self.value(c.lower, P), self.value(c.upper, P)
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise ParameterError(
                    f"{c.name}.lower", lo, f"must be finite and < upper = {hi!r} at {where}"
                )
            if c.start is not None and not lo <= self.value(c.start, P) <= hi:
                rule = f"must lie in [{lo:g}, {hi:g}] at {where}"
                raise ParameterError(f"{c.name}.start", self.value(c.start, P), rule)
        et = self.end_time
        for which in ("scale",) + (("value",) if not et.free else ()):
            q = getattr(et, which)
            if q is not None:
                _finite_above_zero(f"end_time.{which}", self.value(q, P), where)
        for label, slip in self.slip_labels():
            _finite_above_zero(f"{label}.onset", self.value(slip.onset, P), where, strict=False)
            if slip.locked_speed is not None:
                locked = self.value(slip.locked_speed, P)
                _finite_above_zero(f"{label}.locked_speed", locked, where)
        if et.free:
            lo, hi = self.value(et.lower, P), self.value(et.upper, P)
            if math.isnan(lo) or math.isnan(hi) or lo > hi:
                raise ParameterError("end_time.lower", lo, f"must be <= upper = {hi!r} at {where}")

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
