"""The inputs of a global sensitivity study: names, ranges and distributions.

An input is any value of the chosen tire or car by name (``vN``, ``cx``,
``m``, ... and, once the tire has it, the road friction ``mu``), an option of
the hill maneuver (``alpha_deg``, ``TBmax``, ...), an option of the braking
problem (``v0``, ``slope_deg``, ``braking_TBmax``, ``rate``) or an input of
an output plug-in (:mod:`studies.gsa.outputs`).  Names are checked against
the fields known at run time, so a field added to the tire becomes an input
without a change here.

Each input has a distribution of SALib's vocabulary:

- ``unif`` on ``[low, high]``; the default is +-20 % around the chosen value;
- ``norm`` with ``mean`` and ``sd``.

The default ranges never break the rules of the tire's characteristic
(:meth:`tmeasy_sym.params.parameters.TireParameters._check_characteristic`):
``FS <= FM``, ``sM < sS`` and, without Chrono's repair, ``dF0*sM >= 2*FM``.
Each rule bounds one side of each range it involves (FS's upper end against
FM's lower end; sM's upper end against sS's lower end; dF0's and sM's lower
ends against FM's upper end), so every side keeps its 20 % unless a rule
binds it, and the sides a rule binds are shrunk together, by the same
fraction, to the largest that keeps the rule at every corner of the box (less
a relative 1e-6 for rounding) -- :func:`studies.gsa.rules.fit_to_rules`.  The box is then the
largest of this shape, and every point of it is a valid tire: the paper's
tire (FxS = 3100 N, FxM = 3200 N, dFx0 = 1e5 N, sxM = 0.1) samples FxS in
[2480, 3149] N, FxM in [3149, 3662] N, dFx0 in [85600, 120000] N and sxM in
[0.0856, 0.12], rather than +-1.6 % around each (the largest box centred on
the set).  The inputs stay the tire's own values, so the indices are those of
dFx0, FxS, ... as named (sampling ratios such as FS/FM instead would rename
the inputs and take DGSM's exact gradients away).  For a tire with values at
2*FzN the rules are fitted at FzN and at 2*FzN; the loads between, and that
tire's other rules (e.g. ``rD_weight``'s lambda in [0, 1]), are not, so its
default design may still be refused: give ``--ranges``.  A range given in
the ``--ranges`` file is the user's and is not changed; a design with an
invalid sample is refused before any solve
(:func:`studies.gsa.study.check_samples`).

A TOML file gives them per name::

    [inputs.vN]
    bounds = [0.04, 0.06]      # uniform on [0.04, 0.06]
    [inputs.cx]
    spread = 0.1               # uniform, +-10 % around the chosen value
    [inputs.m]
    distribution = "norm"
    mean = 400.0
    sd = 20.0
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tmeasy_sym.errors import ParameterError, ParameterFileError
from tmeasy_sym.files import read_text_file
from tmeasy_sym.params.layout import model_layout
from tmeasy_sym.params.parameters import QuarterCarParameters, TireParameters

from .rules import fit_to_rules

#: Options of the hill maneuver (keywords of tmeasy_sym.sim.hill.hill_scenario).
HILL_INPUTS = ("alpha_deg", "TD", "TBmax", "drive_start", "brake_start", "release", "end")
#: Options of the braking problem and the BrakingProblem fields they set.
BRAKING_INPUTS = {"v0": "v0", "slope_deg": "slope_deg", "braking_TBmax": "TBmax", "rate": "rate"}
#: The default spread of a range around the chosen value.
DEFAULT_SPREAD = 0.2
#: Model values left out of the default inputs: a constant of nature, and values no output uses.
NOT_DEFAULT = (
    "g",
    # the bore torque's values: no hill or braking output depends on them
    *("c_psi", "d_psi", "patch_width", "patch_length"),
)
_KEYS = {"bounds", "spread", "distribution", "mean", "sd"}


@dataclass(frozen=True, slots=True, kw_only=True)
class Input:
    """One input: its name, SALib distribution and the distribution's numbers.

    Attributes
    ----------
    name : str
    dist : str
        ``"unif"`` (``bounds = (low, high)``) or ``"norm"`` (``bounds = (mean, sd)``).
    bounds : tuple of float
        As SALib's problem ``bounds`` of this distribution.
    """

    name: str
    dist: str
    bounds: tuple[float, float]

    def __post_init__(self) -> None:
        a, b = (float(v) for v in self.bounds)
        object.__setattr__(self, "bounds", (a, b))
        if not (math.isfinite(a) and math.isfinite(b)):
            raise ParameterError(self.name, self.bounds, "the range must be finite numbers")
        if self.dist == "unif" and not a < b:
            raise ParameterError(self.name, self.bounds, "bounds must be [low, high], low < high")
        if self.dist == "norm" and not b > 0:
            raise ParameterError(self.name, self.bounds, "the standard deviation must be > 0")
        if self.dist not in ("unif", "norm"):
            raise ParameterError(self.name, self.dist, "distribution must be 'unif' or 'norm'")

    @property
    def poincare(self) -> float:
        """The Poincare constant C of the distribution (Sobol' & Kucherenko 2009).

        ``Var_i(f) <= C * E[(df/dx_i)^2]``: (b - a)^2/pi^2 for the uniform
        distribution, sd^2 for the normal one.
        """
        a, b = self.bounds
        return (b - a) ** 2 / math.pi**2 if self.dist == "unif" else b**2


@dataclass(frozen=True, slots=True, kw_only=True)
class InputSpace:
    """The inputs of a study, in order."""

    inputs: tuple[Input, ...]

    def __post_init__(self) -> None:
        names = [i.name for i in self.inputs]
        if not names:
            raise ParameterError("--params", names, "a study needs at least one input")
        if len(set(names)) != len(names):
            raise ParameterError("--params", names, "an input is given twice")

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(i.name for i in self.inputs)

    def problem(self) -> dict:
        """SALib's problem dict (names, bounds, dists)."""
        return {
            "num_vars": len(self.inputs),
            "names": list(self.names),
            "bounds": [list(i.bounds) for i in self.inputs],
            "dists": [i.dist for i in self.inputs],
        }

    def as_dict(self) -> dict:
        """JSON-able {name: {"dist": ..., "bounds": [...]}}."""
        return {i.name: {"dist": i.dist, "bounds": list(i.bounds)} for i in self.inputs}


def numeric_fields(obj) -> dict[str, float]:
    """The number fields of a parameters dataclass and their values.

    A field that may hold a number but is None in this set (e.g. an optional
    value that defaults to another) is an input too, with the value NaN: it
    needs explicit bounds.
    """
    out = {}
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            out[f.name] = float(value)
        elif value is None and "float" in str(f.type):
            out[f.name] = math.nan
    return out


def chosen_values(tire, car, hill: Mapping, braking: Mapping, plugins=()) -> dict[str, float]:
    """Every name an input may take, with its value in the chosen set."""
    from studies.braking import DEFAULT_PROBLEM
    from tmeasy_sym.sim.hill import hill_scenario

    scenario = hill_scenario(**hill)
    hill_values = {
        "alpha_deg": scenario.alpha_deg,
        "TD": scenario.phases[1].TD,
        "TBmax": scenario.phases[2].TBmax,
    }
    times = np.cumsum([p.duration for p in scenario.phases])
    hill_values.update(zip(("drive_start", "brake_start", "release", "end"), times, strict=True))
    problem = {**_problem_defaults(), **DEFAULT_PROBLEM, **braking}
    brake_values = {
        k: math.nan if problem[v] is None else problem[v] for k, v in BRAKING_INPUTS.items()
    }
    values = {**numeric_fields(tire), **numeric_fields(car), **hill_values, **brake_values}
    for plugin in plugins:
        values.update({n: math.nan for n in plugin.inputs})
    return {k: float(v) for k, v in values.items()}


def _problem_defaults() -> dict:
    from ocp.problems.braking.problem import BrakingProblem

    return {
        f.name: f.default
        for f in dataclasses.fields(BrakingProblem)
        if f.default is not dataclasses.MISSING
    }


def default_names(tire) -> tuple[str, ...]:
    """The default inputs: every model value of the tire and the car except g."""
    return tuple(n for n in model_layout(tire).names if n not in NOT_DEFAULT)


def build_space(
    names: Sequence[str] | None,
    chosen: Mapping[str, float],
    *,
    ranges: Mapping[str, Mapping] | None = None,
    defaults: Mapping[str, tuple[float, float]] | None = None,
    spread: float = DEFAULT_SPREAD,
    default_inputs: Sequence[str] = (),
    tire=None,
) -> InputSpace:
    """The input space of ``names`` (or of the ``ranges`` file, or the defaults).

    Parameters
    ----------
    names : sequence of str or None
        The inputs; None takes the names of ``ranges``, else ``default_inputs``
        (leaving out those whose chosen value is 0: +-20 % of 0 is no range).
    chosen : mapping
        Name -> value in the chosen set (:func:`chosen_values`); the known names.
    ranges : mapping, optional
        Name -> TOML table (see the module docstring).
    defaults : mapping, optional
        Name -> uniform bounds of plug-in inputs.
    spread : float
        Relative half-width of the default ranges.
    tire : TireParameters, optional
        The chosen tire: the default ranges of its characteristic values are
        fitted to its rules (:func:`studies.gsa.rules.fit_to_rules`).
    """
    ranges = dict(ranges or {})
    defaults = dict(defaults or {})
    explicit = names is not None
    if names is None:
        names = list(ranges) or [n for n in default_inputs if chosen.get(n, 0.0) != 0.0]
    for name in [*names, *ranges]:
        if name not in chosen:
            known = ", ".join(sorted(chosen))
            raise ParameterError("--params", name, f"is not a known input; known: {known}")
    if explicit:
        extra = sorted(set(ranges) - set(names))
        if extra:
            raise ParameterError("--ranges", extra, "names ranges of inputs not in --params")
    inputs, fitted = [], set()
    for name in names:
        table = ranges.get(name)
        if table is None and name in defaults:
            table = {"bounds": list(defaults[name])}
        fitted.update({name} if table is None else ())
        inputs.append(_input(name, chosen[name], table or {"spread": spread}))
    if tire is not None:
        bounds = fit_to_rules({i.name: i for i in inputs}, fitted, chosen, tire, spread)
        inputs = [
            dataclasses.replace(i, bounds=bounds[i.name]) if i.name in fitted else i
            for i in inputs
        ]
    return InputSpace(inputs=tuple(inputs))


def _input(name: str, value: float, table: Mapping) -> Input:
    unknown = set(table) - _KEYS
    if unknown:
        raise ParameterFileError(f"{name}: unknown keys {sorted(unknown)}; known: {sorted(_KEYS)}")
    dist = table.get("distribution", "unif")
    if dist == "norm":
        if set(table) - {"distribution", "mean", "sd"} or not {"mean", "sd"} <= set(table):
            raise ParameterFileError(f"{name}: a normal distribution takes exactly mean and sd")
        return Input(name=name, dist="norm", bounds=(table["mean"], table["sd"]))
    if dist != "unif":
        raise ParameterError(name, dist, "distribution must be 'unif' or 'norm'")
    if "bounds" in table and "spread" in table:
        raise ParameterFileError(f"{name}: give bounds or spread, not both")
    if "bounds" in table:
        bounds = table["bounds"]
        if not isinstance(bounds, (list, tuple)) or len(bounds) != 2:
            raise ParameterError(name, bounds, "bounds must be [low, high]")
        return Input(name=name, dist="unif", bounds=tuple(bounds))
    spread = float(table.get("spread", DEFAULT_SPREAD))
    if not 0 < spread < 1:
        raise ParameterError(name, spread, "spread must lie in (0, 1)")
    if not math.isfinite(value) or value == 0.0:
        raise ParameterError(
            name, value, "a relative range around this value is empty; give bounds"
        )
    lo, hi = sorted((value * (1 - spread), value * (1 + spread)))
    return Input(name=name, dist="unif", bounds=(lo, hi))


def read_ranges(path: str | Path) -> dict[str, dict]:
    """The ``[inputs.NAME]`` tables of a TOML file.

    Raises
    ------
    ParameterFileError
        The file is missing, a folder, not UTF-8 text, larger than
        :data:`tmeasy_sym.files.MAX_INPUT_BYTES`, not TOML, or has other
        top-level keys.
    """
    path = Path(path)
    text = read_text_file(path, "ranges file")  # missing, a folder, binary, too large
    try:
        data = tomllib.loads(text)
    except RecursionError:
        raise ParameterFileError(f"{path}: not a ranges file: nested too deeply") from None
    except ValueError as err:  # TOMLDecodeError, an integer of more than 4300 digits
        raise ParameterFileError(f"{path}: not a valid TOML file: {err}") from None
    if set(data) != {"inputs"} or not isinstance(data["inputs"], dict):
        raise ParameterFileError(f"{path}: expected only [inputs.NAME] tables, got {sorted(data)}")
    for name, table in data["inputs"].items():
        if not isinstance(table, dict):
            raise ParameterFileError(f"{path}: inputs.{name} must be a table")
    return data["inputs"]


def split_point(values: Mapping[str, float], tire, car, hill, braking, plugin_inputs=()):
    """Apply one sample: ``(tire, car, hill options, braking options, plugin values)``.

    Raises
    ------
    ParameterError
        The sample makes an invalid tire or car (a rule of their validation).
    """
    tire_names = set(TireParameters.field_names())
    car_names = set(QuarterCarParameters.field_names())
    kw = {"tire": {}, "car": {}, "hill": dict(hill), "braking": dict(braking), "plugin": {}}
    for name, value in values.items():
        if name in plugin_inputs:
            kw["plugin"][name] = value
        elif name in tire_names:
            kw["tire"][name] = value
        elif name in car_names:
            kw["car"][name] = value
        elif name in HILL_INPUTS:
            kw["hill"][name] = value
        else:
            kw["braking"][BRAKING_INPUTS[name]] = value
    tire = dataclasses.replace(tire, **kw["tire"]) if kw["tire"] else tire
    car = dataclasses.replace(car, **kw["car"]) if kw["car"] else car
    return tire, car, kw["hill"], kw["braking"], kw["plugin"]
