"""The outputs of a global sensitivity study and how a worker evaluates them.

Outputs come in groups that one solve gives together:

- ``hill``: the hill maneuver's outputs of :data:`studies.hill_outputs.OUTPUT_UNITS`
  (``creep_velocity_mm_s``, ``oscillation_frequency_hz``, ``stop_position_m``,
  ``hold_force_N_at_90s``, ...) through :func:`studies.batch.hill_batch`; their
  exact gradients (for DGSM) are IDAS forward sensitivities;
- ``braking``: ``stopping_distance_m``, the optimum of :func:`ocp.solve_braking`;
  for DGSM :func:`studies.braking.braking_sensitivities` gives the distance of
  the penalty-free NLP and its post-optimal gradient (-lam_p, the envelope
  theorem), with no finite differences;
- plug-ins: any object with ``name``, ``outputs``, ``inputs``, ``bounds``
  (name -> (low, high)), ``gradients`` (bool) and
  ``__call__(values, gradient) -> {output: (value, {input: d/dinput} or None)}``,
  e.g. :class:`studies.gsa.analytic.Ishigami`.

Every sample gives one record per output: ``status`` (``ok``, ``failed``,
``invalid`` for a sample whose values the model refuses, ``undefined`` for
an output that does not exist there, e.g. no oscillation), ``value``,
``gradient`` (list along the study's inputs, or None), ``attempts`` and the
solver's ``message``.  A failed solve is tried again from another guess
before it is recorded as failed.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from studies.hill_outputs import OUTPUT_UNITS as HILL_UNITS
from tmeasy_sym.errors import ParameterError, TMeasyError

from .inputs import BRAKING_INPUTS, HILL_INPUTS, split_point

#: Output name -> unit of the built-in outputs.
UNITS = {**HILL_UNITS, "stopping_distance_m": "m"}
#: The hill maneuver's output step of the retry (a finer grid: other event guesses) [s].
RETRY_OUTPUT_STEP = 0.001
#: IPOPT's barrier start and iteration limit of the last braking attempt.
LAST_MU_INIT, LAST_MAX_ITER = 0.1, 1000


def record(status, value=None, gradient=None, attempts=1, message="") -> dict:
    """One output's record of one sample (JSON-able)."""
    ok = status == "ok"
    return {
        "status": status,
        "value": float(value) if ok else None,
        "gradient": None if gradient is None or not ok else [float(g) for g in gradient],
        "attempts": int(attempts),
        "message": str(message)[:500],
    }


def group_of(output: str, plugins=()) -> str:
    """The evaluation group of an output name (``hill``, ``braking`` or a plug-in's name)."""
    for plugin in plugins:
        if output in plugin.outputs:
            return plugin.name
    if output == "stopping_distance_m":
        return "braking"
    if output in HILL_UNITS:
        return "hill"
    raise KeyError(output)


def exact_gradient_names(group: str, tire, plugins=()) -> tuple[str, ...]:
    """The inputs of which a group has exact derivatives."""
    from studies.options import model_names

    for plugin in plugins:
        if plugin.name == group:
            return tuple(plugin.inputs) if plugin.gradients else ()
    names = model_names(tire)
    if group == "braking":
        return (*names, *BRAKING_INPUTS)
    return names


def evaluate_group(group, context, points, outputs, names, gradient) -> list[dict]:
    """Records ``{output: record}`` of each point (a dict name -> value) of a batch."""
    if group == "hill":
        return _hill(context, points, outputs, names, gradient)
    if group == "braking":
        return _braking(context, points, names, gradient)
    plugin = next(p for p in context["plugins"] if p.name == group)
    return [_plugin(plugin, point, outputs, names, gradient) for point in points]


def _split(context, point):
    return split_point(
        point,
        context["tire"],
        context["car"],
        context["hill"],
        context["braking"],
        {n for p in context["plugins"] for n in p.inputs},
    )


def _hill(context, points, outputs, names, gradient):
    """The hill outputs: one hill_batch per scenario; per point on a failure."""
    from studies.batch import hill_batch
    from tmeasy_sym.sim.hill import hill_scenario

    wrt = tuple(names) if gradient else ()
    out: list[dict | None] = [None] * len(points)
    groups: dict[tuple, list[int]] = {}
    cases = []
    for i, point in enumerate(points):
        try:
            tire, car, hill, _, _ = _split(context, point)
        except TMeasyError as err:
            out[i] = {k: record("invalid", message=err) for k in outputs}
            cases.append(None)
            continue
        cases.append((tire, car))
        groups.setdefault(tuple(sorted(hill.items())), []).append(i)
    for key, members in groups.items():
        scenario = hill_scenario(**dict(key))
        try:
            results = hill_batch(
                [cases[i] for i in members],
                scenario=scenario,
                parameters=wrt,
                options=_options(context),
                progress=False,
            )
            for i, res in zip(members, results, strict=True):
                out[i] = _hill_records(res, outputs, attempts=1)
        except (TMeasyError, ArithmeticError, RuntimeError):  # find which point failed
            for i in members:
                out[i] = _hill_alone(cases[i], dict(key), outputs, wrt, _options(context))
    return out


def _options(context):
    from studies.options import SensitivityOptions

    return SensitivityOptions(method=context.get("hill_method", "auto"))


def _hill_alone(case, hill, outputs, wrt, options):
    """One point alone; failing, once more from the events of a finer output grid."""
    from studies.batch import hill_batch
    from tmeasy_sym.sim.hill import hill_scenario

    message = ""
    for attempt, step in enumerate((None, RETRY_OUTPUT_STEP), start=1):
        opts = dict(hill) if step is None else {**hill, "output_step": step}
        try:
            scenario = hill_scenario(**opts)
            res = hill_batch(
                [case], scenario=scenario, parameters=wrt, options=options, progress=False
            )
            return _hill_records(res[0], outputs, attempts=attempt)
        except (TMeasyError, ArithmeticError, RuntimeError) as err:
            message = str(err)
    return {k: record("failed", attempts=2, message=message) for k in outputs}


def _hill_records(res, outputs, attempts) -> dict:
    recs = {}
    for k in outputs:
        value = res.values[k]
        grad = res.derivatives.get(k) if res.derivatives else None
        if grad is not None and len(grad) == 0:
            grad = None
        bad = not math.isfinite(value) or (grad is not None and not np.all(np.isfinite(grad)))
        if bad:
            recs[k] = record("undefined", attempts=attempts, message=f"{k} is not finite here")
        else:
            recs[k] = record("ok", value, grad, attempts)
    return recs


def _braking(context, points, names, gradient):
    """The stopping distance of each point, warm-started from the batch's last optimum."""
    previous = None
    out = []
    for point in points:
        try:
            tire, car, _, braking, _ = _split(context, point)
            from studies.braking import braking_problem

            problem = braking_problem(**braking)
        except TMeasyError as err:
            out.append({"stopping_distance_m": record("invalid", message=err)})
            continue
        rec, previous = _braking_point(problem, tire, car, names, gradient, previous)
        out.append({"stopping_distance_m": rec})
    return out


def _braking_point(problem, tire, car, names, gradient, previous):
    """Warm start, the ocp's own guess, the linear guess, then IPOPT's default mu_init.

    The last start keeps the ocp's guess but begins IPOPT's barrier at its
    default 0.1 instead of the ocp's 1e-5 (:class:`ocp.core.options.SolverOptions`):
    on the samples of the study of all values where the first three stopped
    at the iteration limit, it converged in 120 to 280 iterations.
    """
    from ocp.core.options import SolverOptions, TranscriptionOptions

    default = SolverOptions(throw=False)
    barrier = SolverOptions(throw=False, mu_init=LAST_MU_INIT, max_iter=LAST_MAX_ITER)
    starts = [
        ("warm", previous, default),
        ("slip_controller", None, default),
        ("linear", None, default),
        ("slip_controller", None, barrier),
    ]
    if previous is None:
        starts = starts[1:]
    message = ""
    for attempt, (guess, initial, options) in enumerate(starts, start=1):
        transcription = TranscriptionOptions(guess="linear") if guess == "linear" else None
        if guess == "warm" and not gradient:
            # the optimum's vector fits only its own mesh: solve on that mesh
            initial, nodes = initial
            transcription = TranscriptionOptions(nodes=nodes)
        try:
            if gradient:
                case = (problem, tire, car, options)
                return _braking_gradient(*case, names, transcription, initial, attempt)
            from ocp import solve_braking

            res = solve_braking(
                problem,
                tire=tire,
                car=car,
                transcription=transcription,
                solver=options,
                initial=initial,
            )
            if res.success and math.isfinite(res.stopping_distance_m):
                warm = (res.stats["w"], res.nodes)
                return record("ok", res.stopping_distance_m, None, attempt), warm
            message = res.message
        except ParameterError as err:  # e.g. a tire that cannot stop the car
            return record("invalid", attempts=attempt, message=err), previous
        except TMeasyError as err:
            message = str(err)
    return record("failed", attempts=len(starts), message=message), None


def _braking_gradient(problem, tire, car, options, names, transcription, initial, attempt):
    from studies.braking import braking_sensitivities

    nlp = [BRAKING_INPUTS.get(n, n) for n in names]
    nlp = ["alpha" if n == "slope_deg" else n for n in nlp]
    res = braking_sensitivities(
        tire=tire,
        car=car,
        problem=problem,
        parameters=nlp,
        transcription=transcription,
        solver=dataclasses.replace(options, throw=True),
        initial=initial,
    )
    out = res.outputs["stopping_distance_m"]
    grad = [out.derivatives[n] * (math.pi / 180 if n == "alpha" else 1.0) for n in nlp]
    return record("ok", out.value, grad, attempt), res.stats["solution"]


def _plugin(plugin, point, outputs, names, gradient) -> dict:
    try:
        result = plugin({n: point[n] for n in plugin.inputs if n in point}, gradient)
    except (TMeasyError, ArithmeticError, ValueError) as err:
        return {k: record("failed", message=err) for k in outputs}
    recs = {}
    for k in outputs:
        value, grad = result[k]
        vector = [grad[n] for n in names] if gradient else None
        recs[k] = record("ok", value, vector) if math.isfinite(value) else record("undefined")
    return recs


def check_outputs(outputs: Sequence[str], plugins=()) -> tuple[str, ...]:
    """The output names, each known (built-in or of a plug-in) and given once."""
    outputs = tuple(outputs)
    if not outputs:
        raise ParameterError("--outputs", outputs, "name at least one output")
    known = [*UNITS, *(o for p in plugins for o in p.outputs)]
    for name in outputs:
        if name not in known:
            raise ParameterError("--outputs", name, f"is not an output; known: {', '.join(known)}")
    if len(set(outputs)) != len(outputs):
        raise ParameterError("--outputs", outputs, "an output is given twice")
    return outputs


__all__ = ["HILL_INPUTS", "UNITS", "check_outputs", "evaluate_group", "group_of", "record"]
