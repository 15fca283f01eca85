"""A study's definition (:class:`Study`) and its checked construction (:func:`make_study`)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from studies.options import METHODS
from tmeasy_sym.errors import ParameterError, TMeasyError
from tmeasy_sym.params.checks import require_count

from .inputs import build_space, chosen_values, default_names, split_point
from .methods import check_design, sample, sample_count
from .outputs import check_outputs, exact_gradient_names, group_of


@dataclass(frozen=True, kw_only=True)
class Study:
    """What a study computes; everything a worker needs (pickled to it).

    Attributes
    ----------
    method : str
        ``morris``, ``sobol`` or ``dgsm``.
    space : InputSpace
    outputs : tuple of str
    n : int
        Morris trajectories, or base samples of Sobol and DGSM.
    seed : int
    tire, car : parameters of the chosen set
    hill : dict
        Options of the hill maneuver (``hill_scenario`` keywords).
    braking : dict
        Fields of the braking problem.
    plugins : tuple
        Output plug-ins (:mod:`studies.gsa.outputs`).
    batch_size : int
        Samples per task.
    hill_method : str
        What integrates the hill's samples
        (:attr:`studies.options.SensitivityOptions.method`): ``"auto"``, the
        compiled RODAS where it builds, or ``"idas"``.
    """

    method: str
    space: object
    outputs: tuple[str, ...]
    n: int
    seed: int = 0
    tire: object = None
    car: object = None
    hill: dict = field(default_factory=dict)
    braking: dict = field(default_factory=dict)
    plugins: tuple = ()
    batch_size: int = 8
    hill_method: str = "auto"

    @property
    def samples(self) -> int:
        return sample_count(self.method, len(self.space.inputs), self.n)

    def design(self) -> np.ndarray:
        """The samples (samples, inputs), from the seed."""
        return sample(self.method, self.space, self.n, self.seed)

    def batches(self) -> list[range]:
        """The sample ids of each batch."""
        size = self.batch_size
        return [range(s, min(s + size, self.samples)) for s in range(0, self.samples, size)]

    def manifest(self) -> dict:
        """The study's definition as stored in ``study.json`` (JSON-able)."""
        from dataclasses import asdict

        from tmeasy_sym.sim.results import jsonable

        return jsonable(
            {
                "method": self.method,
                # a list: the order of the inputs is the order of the design's columns
                "inputs": [[i.name, i.dist, list(i.bounds)] for i in self.space.inputs],
                "outputs": list(self.outputs),
                "n": self.n,
                "samples": self.samples,
                "seed": self.seed,
                "batch_size": self.batch_size,
                "hill_method": self.hill_method,
                "tire": asdict(self.tire) if self.tire is not None else None,
                "car": asdict(self.car) if self.car is not None else None,
                "hill": self.hill,
                "braking": self.braking,
                "plugins": [repr(p) for p in self.plugins],
            }
        )


#: Largest seed of a design (NumPy's legacy seeds, which SALib uses, are 32 bit).
MAX_SEED = 2**32 - 1
#: What an output plug-in has: attribute -> what it must be.
PLUGIN_ATTRIBUTES = {
    "name": "a string",
    "inputs": "a sequence of names",
    "outputs": "a sequence of names",
    "bounds": "a mapping of input names to (low, high)",
    "gradients": "a bool",
}


def check_plugin(plugin, field: str = "plugin", value=None) -> None:
    """Refuse an object that is not an output plug-in, naming what it lacks.

    A plug-in is callable as ``plugin(values, gradient)`` and has the
    attributes of :data:`PLUGIN_ATTRIBUTES`.

    Raises
    ------
    ParameterError
        Field ``field`` (``plugin``) with ``value`` (the object's type): the first
        attribute the object lacks or has wrong.
    """
    what = f"{type(plugin).__name__} object" if value is None else value
    for attr, kind in PLUGIN_ATTRIBUTES.items():
        value = getattr(plugin, attr, None)
        good = {
            "name": isinstance(value, str),
            "inputs": _names(value),
            "outputs": _names(value),
            "bounds": isinstance(value, Mapping),
            "gradients": isinstance(value, bool),
        }[attr]
        if not good:
            raise ParameterError(
                field, what, f"is not an output plug-in: its {attr!r} must be {kind}"
            )
    if not callable(plugin):
        rule = "is not an output plug-in: it must be callable as plugin(values, gradient)"
        raise ParameterError(field, what, rule)


def _names(value) -> bool:
    return (
        isinstance(value, Sequence)
        and not isinstance(value, str)
        and all(isinstance(v, str) for v in value)
    )


def make_study(
    *,
    method: str,
    outputs: Sequence[str],
    tire,
    car,
    params: Sequence[str] | None = None,
    ranges: Mapping[str, Mapping] | None = None,
    n: int | None = None,
    seed: int = 0,
    hill: Mapping | None = None,
    braking: Mapping | None = None,
    plugins: Sequence = (),
    batch_size: int = 8,
    hill_method: str = "auto",
) -> Study:
    """A checked :class:`Study`; every user error is a ParameterError naming it.

    Parameters
    ----------
    method : str
        ``morris``, ``sobol`` or ``dgsm``.
    outputs : sequence of str
        Output names (:data:`studies.gsa.outputs.UNITS` or a plug-in's).
    tire, car : the chosen set
    params : sequence of str, optional
        The inputs (default: those of ``ranges``, else every model value but g,
        or a plug-in's inputs when only plug-in outputs are asked for).
    ranges : mapping, optional
        ``[inputs.NAME]`` tables (:func:`studies.gsa.inputs.read_ranges`).  An
        input without one has the default range, +-20 % around the chosen
        value, with the sides that the tire's rules (FS <= FM, sM < sS,
        dF0*sM >= 2*FM) bind shrunk to keep them (:mod:`studies.gsa.inputs`).
    n : int, optional
        Morris trajectories (default 10) or base samples (default 64).
    seed : int
        Seed of the design, a whole number in [0, :data:`MAX_SEED`].
    hill, braking : mapping, optional
        Hill maneuver options and braking problem fields of the chosen set.
    plugins : sequence
        Output plug-ins.
    batch_size : int
        Samples per task (part of the study: it fixes the warm starts).
    hill_method : str
        ``"auto"`` (default) or ``"idas"``: what integrates the hill's samples
        (:attr:`studies.options.SensitivityOptions.method`; the forward
        sensitivities of DGSM are IDAS's under either).
    """
    hill, braking, plugins = dict(hill or {}), dict(braking or {}), tuple(plugins)
    seed = require_count("seed", seed, 0, MAX_SEED)
    for plugin in plugins:
        check_plugin(plugin)
    outputs = check_outputs(outputs, plugins)
    groups = {group_of(o, plugins) for o in outputs}
    chosen = chosen_values(tire, car, hill, braking, plugins)
    defaults = {k: v for p in plugins for k, v in p.bounds.items()}
    plugin_only = groups <= {p.name for p in plugins}
    default_inputs = [n for p in plugins for n in p.inputs] if plugin_only else default_names(tire)
    space = build_space(
        params,
        chosen,
        ranges=ranges,
        defaults=defaults,
        default_inputs=default_inputs,
        tire=tire,
    )
    n = n if n is not None else (10 if method == "morris" else 64)
    check_design(method, space, n)
    if not isinstance(batch_size, int) or batch_size < 1:
        raise ParameterError("batch_size", batch_size, "must be an integer >= 1")
    if hill_method not in METHODS:
        raise ParameterError("hill_method", hill_method, f"must be one of {METHODS}")
    if method == "dgsm":
        for group in groups:
            exact = exact_gradient_names(group, tire, plugins)
            missing = [n for n in space.names if n not in exact]
            if missing:
                raise ParameterError(
                    "--params",
                    missing,
                    f"DGSM needs exact derivatives and the {group} outputs have none in these",
                )
    study = Study(
        method=method,
        space=space,
        outputs=outputs,
        n=n,
        seed=seed,
        tire=tire,
        car=car,
        hill=hill,
        braking=braking,
        plugins=plugins,
        batch_size=batch_size,
        hill_method=hill_method,
    )
    check_samples(study, study.design())
    return study


def check_samples(study: Study, X: np.ndarray) -> None:
    """Refuse a design whose samples make invalid tires or cars (nothing is clamped)."""
    plugin_inputs = {n for p in study.plugins for n in p.inputs}
    if set(study.space.names) <= plugin_inputs:
        return
    broken, first = 0, None
    for x in X:
        point = dict(zip(study.space.names, map(float, x), strict=True))
        try:
            split_point(point, study.tire, study.car, study.hill, study.braking, plugin_inputs)
        except TMeasyError as err:
            broken += 1
            first = first or err
    if broken:
        raise ParameterError(
            "--ranges",
            f"{broken} of {len(X)} samples",
            f"make invalid parameters, e.g. {first}; narrow or move the ranges",
        )
