"""The model of a core problem, ``(x, u, p) -> (xdot, outputs...)``, from a named Function.

tmeasy_sym's Functions name their inputs (``quarter_car_torque_function``:
``state, TD, TB, alpha, p_tire, p_car``).  :func:`model_function` maps
them by name onto the three inputs the transcription wants: the state
vector x, the controls u and the parameters p (the concatenation of the
parameter inputs, named entry by entry), with the remaining inputs fixed
at numbers.  Any CasADi Function with named inputs works, the user's own
included.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import casadi as ca

from tmeasy_sym.errors import ParameterError


def model_function(
    function: ca.Function,
    *,
    state: str,
    derivative: str,
    controls: Sequence[str],
    parameters: Mapping[str, Sequence[str]],
    fixed: Mapping[str, float] | None = None,
    outputs: Sequence[str] = (),
) -> tuple[ca.Function, tuple[str, ...]]:
    """``(model, parameter_names)``: ``function`` as ``(x, u, p) -> (xdot, outputs...)``.

    Parameters
    ----------
    function : casadi.Function
        The model, with named inputs and outputs.
    state : str
        The input that is the state vector x.
    derivative : str
        The output that is dx/dt.
    controls : sequence of str
        Scalar inputs that are the controls u, in order.
    parameters : mapping of input name -> entry names
        Inputs that make up p, in order, with a name for each entry
        (``{"alpha": ["alpha"], "p_tire": tm.parameter_names(tire), ...}``).
    fixed : mapping of input name -> number
        Inputs held at a number (``{"TB": 0.0}``: no brake torque).
    outputs : sequence of str
        Further outputs to keep (``"Fx"``, ``"sxN"``).

    Notes
    -----
    The signs are the Function's own.  tmeasy_sym's quarter car: x up the
    slope, alpha positive uphill, TD the drive torque (driving positive), TB
    the brake torque (negative on a wheel turning forward), Fx the road's
    force on the tire and the slip sxN (eq. 4) positive when driving.

    Raises
    ------
    ParameterError
        An input left unmapped or mapped twice, an unknown name, or a size
        that does not match.
    """
    fixed = dict(fixed or {})
    names_in = function.name_in()
    mapped = [state, *controls, *parameters, *fixed]
    for name in mapped:
        if name not in names_in:
            raise ParameterError("model input", name, f"must be one of {names_in}")
    if len(set(mapped)) != len(mapped):
        raise ParameterError("model inputs", mapped, "each input must be mapped once")
    missing = [n for n in names_in if n not in mapped]
    if missing:
        raise ParameterError("model inputs", missing, "must be mapped (state, controls, ...)")
    for name in (derivative, *outputs):
        if name not in function.name_out():
            raise ParameterError("model output", name, f"must be one of {function.name_out()}")
    x = ca.SX.sym("x", function.numel_in(state))
    u = ca.SX.sym("u", len(controls))
    names: list[str] = []
    for name, entries in parameters.items():
        entries = tuple(entries)
        if len(entries) != function.numel_in(name):
            rule = f"must name its {function.numel_in(name)} entries"
            raise ParameterError(f"parameters[{name!r}]", len(entries), rule)
        names.extend(entries)
    if len(set(names)) != len(names):
        raise ParameterError("parameters", names, "entry names must be distinct")
    p = ca.SX.sym("p", len(names))
    args, at = {state: x}, 0
    for i, name in enumerate(controls):
        if function.numel_in(name) != 1:
            raise ParameterError("control", name, "must be a scalar input")
        args[name] = u[i]
    for name in parameters:
        n = function.numel_in(name)
        args[name], at = p[at : at + n], at + n
    args.update({name: float(value) for name, value in fixed.items()})
    out = function.call(args)
    model = ca.Function(
        f"{function.name()}_xup",
        [x, u, p],
        [out[derivative], *(out[n] for n in outputs)],
        ["x", "u", "p"],
        ["xdot", *outputs],
    )
    return model, tuple(names)
