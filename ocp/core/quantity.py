"""Values of a problem that may follow its parameters: a number, a name, or a Function.

A state's scale, bounds, start and end value, a control's bounds, rate and
start, the end time's value, bounds and scale, and the slip handling's r,
vN, hx and sM are *quantities*: a
number, the name of an entry of the parameter vector p, or a CasADi
Function ``p -> value`` (one input of p's size, one scalar output).  So one
built :class:`~ocp.core.solve.CoreSolver` serves a sweep of p (a start
speed, a slope, a horizon), its NLP unchanged:

- a scale (a state's, the end time's, a control's: the larger magnitude of
  its bounds, or its rate) enters the NLP as an expression of p: the NLP's
  variables are x/scale(p), O(1) at every p;
- a bound, a start or an end value is a number of each solve, evaluated at
  that solve's p.

A number is used as it is, so a problem given only numbers builds the NLP
it built before quantities could follow p.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from tmeasy_sym.errors import ParameterError


def is_number(value) -> bool:
    """Whether ``value`` is a plain real number (bool excluded)."""
    return isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(value, bool)


def check_quantity(field: str, value, *, infinite: bool = False) -> None:
    """A quantity's form: a real number (finite unless ``infinite``), an identifier
    (a parameter name, checked against the problem's by :func:`check_names`) or a
    casadi.Function of one input with one scalar output; else a ParameterError
    naming ``field``."""
    if is_number(value):
        if math.isnan(value) or (not infinite and math.isinf(value)):
            rule = "must be a real number (inf allowed)" if infinite else "must be finite"
            raise ParameterError(field, value, rule)
        return
    if isinstance(value, str):
        if not value.isidentifier():
            raise ParameterError(field, value, "a parameter's name must be an identifier")
        return
    if isinstance(value, ca.Function):
        if value.n_in() != 1 or value.n_out() != 1 or value.numel_out(0) != 1:
            rule = "a Function must map p (one input) to one scalar"
            raise ParameterError(field, value.name(), rule)
        return
    rule = "must be a number, the name of a parameter or a casadi.Function p -> value"
    raise ParameterError(field, value, rule)


def check_names(field: str, value, parameters: tuple[str, ...]) -> None:
    """A name must be one of ``parameters``, a Function must take all of p."""
    if isinstance(value, str) and value not in parameters:
        raise ParameterError(field, value, f"must name a parameter of the problem {parameters}")
    if isinstance(value, ca.Function) and value.numel_in(0) != len(parameters):
        rule = f"its input must be p ({len(parameters)} entries)"
        raise ParameterError(field, value.name(), rule)


def quantity(value, parameters: tuple[str, ...], p):
    """The value of a quantity (number, parameter name or Function of p) at p: a float
    for a number, else an entry or expression of ``p`` (numbers or symbols alike)."""
    if isinstance(value, str):
        if value not in parameters:
            raise ParameterError("quantity", value, "must name a parameter of the problem")
        return p[parameters.index(value)]
    if isinstance(value, ca.Function):
        return value(p)
    return float(value)


def number(value, parameters: tuple[str, ...], P) -> float:
    """A quantity at the numeric parameters ``P`` as a float."""
    if is_number(value):
        return float(value)
    return float(quantity(value, parameters, ca.DM(np.asarray(P, dtype=float))))
