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
from tmeasy_sym.params.checks import require_finite


def model_function(
    function: ca.Function,
    *,
    state: str,
    derivative: str,
    controls: Sequence[str] | Mapping[str, Sequence[str | float]],
    parameters: Mapping[str, Sequence[str]],
    fixed: Mapping[str, float] | None = None,
    outputs: Sequence[str] = (),
    algebraic: str | None = None,
    residual: str | None = None,
) -> tuple[ca.Function, tuple[str, ...]]:
    """``(model, parameter_names)``: ``function`` as ``(x, u, p) -> (xdot, outputs...)``.

    With ``algebraic`` and ``residual`` (a DAE, such as
    :func:`tmeasy_sym.two_track_function`'s ``z`` and ``alg``) the model is
    ``(x, z, u, p) -> (xdot, alg, outputs...)``, for a problem with
    algebraic states (:class:`ocp.core.problem.OptimalControlProblem`).

    Parameters
    ----------
    function : casadi.Function
        The model, with named inputs and outputs.
    state : str
        The input that is the state vector x.
    derivative : str
        The output that is dx/dt.
    controls : sequence of str, or mapping of input name -> entries
        Scalar inputs that are the controls u, in order; or inputs of any
        size with each entry a control's name or a number it is held at
        (``{"u": ["delta", 0.0, 0.0, 0.0, 0.0, "TB_fl", "TB_fr", "TB_rl",
        "TB_rr"]}``: the two-track vehicle steered and braked, no drive
        torque); u holds the named entries in order.
    parameters : mapping of input name -> entry names
        Inputs that make up p, in order, with a name for each entry
        (``{"alpha": ["alpha"], "p_tire": tm.parameter_names(tire), ...}``).
    fixed : mapping of input name -> number
        Inputs held at a number (``{"TB": 0.0}``: no brake torque).
    outputs : sequence of str
        Further outputs to keep (``"Fx"``, ``"sxN"``).
    algebraic, residual : str, optional
        The input that is the vector of algebraic states z and the output
        that is their residual (both or neither).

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
    if (algebraic is None) != (residual is None):
        rule = "algebraic and residual go together (a DAE's z input and alg output)"
        raise ParameterError("algebraic", algebraic, rule)
    entries_of = _control_entries(function, controls)
    mapped = [state, *([algebraic] if algebraic else []), *entries_of, *parameters, *fixed]
    for name in mapped:
        if name not in names_in:
            raise ParameterError("model input", name, f"must be one of {names_in}")
    if len(set(mapped)) != len(mapped):
        raise ParameterError("model inputs", mapped, "each input must be mapped once")
    missing = [n for n in names_in if n not in mapped]
    if missing:
        raise ParameterError("model inputs", missing, "must be mapped (state, controls, ...)")
    for name in (derivative, *([residual] if residual else []), *outputs):
        if name not in function.name_out():
            raise ParameterError("model output", name, f"must be one of {function.name_out()}")
    x = ca.SX.sym("x", function.numel_in(state))
    control_names = [e for entries in entries_of.values() for e in entries if isinstance(e, str)]
    if len(set(control_names)) != len(control_names):
        raise ParameterError("controls", control_names, "control names must be distinct")
    u = ca.SX.sym("u", len(control_names))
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
    i = 0
    for name, entries in entries_of.items():
        column = []
        for entry in entries:
            if isinstance(entry, str):
                column.append(u[i])
                i += 1
            else:
                column.append(float(entry))
        args[name] = ca.vertcat(*column)
    for name in parameters:
        n = function.numel_in(name)
        args[name], at = p[at : at + n], at + n
    args.update({name: float(value) for name, value in fixed.items()})
    if algebraic is None:
        out = function.call(args)
        model = ca.Function(
            f"{function.name()}_xup",
            [x, u, p],
            [out[derivative], *(out[n] for n in outputs)],
            ["x", "u", "p"],
            ["xdot", *outputs],
        )
        return model, tuple(names)
    z = ca.SX.sym("z", function.numel_in(algebraic))
    args[algebraic] = z
    out = function.call(args)
    if out[residual].numel() != z.numel():
        rule = f"must have one entry per algebraic state ({z.numel()})"
        raise ParameterError("model output", residual, rule)
    model = ca.Function(
        f"{function.name()}_xzup",
        [x, z, u, p],
        [out[derivative], out[residual], *(out[n] for n in outputs)],
        ["x", "z", "u", "p"],
        ["xdot", "alg", *outputs],
    )
    return model, tuple(names)


def _control_entries(function: ca.Function, controls) -> dict[str, tuple]:
    """Control input name -> its entries (a control's name, or a number it is held at)."""
    if isinstance(controls, Mapping):
        out = {}
        for name, entries in controls.items():
            entries = tuple(entries)
            if name in function.name_in() and len(entries) != function.numel_in(name):
                rule = f"must give its {function.numel_in(name)} entries (a name or a number)"
                raise ParameterError(f"controls[{name!r}]", len(entries), rule)
            for entry in entries:
                if isinstance(entry, str):
                    continue
                if isinstance(entry, bool) or not isinstance(entry, (int, float)):
                    rule = "each entry is a control's name or a number"
                    raise ParameterError(f"controls[{name!r}]", entry, rule)
                require_finite(f"controls[{name!r}]", entry)
            out[name] = entries
        return out
    for name in controls:
        if name in function.name_in() and function.numel_in(name) != 1:
            rule = "must be a scalar input (name a vector input's entries in a mapping)"
            raise ParameterError("control", name, rule)
    return {name: (name,) for name in controls}
