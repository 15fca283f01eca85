"""The one owner of the parameter vectors' layout.

The symbolic model takes every number of the tire and the car as entries of
vectors (``p_tire``, ``p_car``, and concatenations of them with problem
values).  A :class:`ParameterLayout` is the only place that knows which
position holds which name: it packs objects or mappings into a vector,
unpacks a vector (NumPy, CasADi SX/MX/DM) into a dict by name, and slices a
concatenated vector by group.

:class:`TireStructure` (what fixes the symbolic form of a tire) and the
values classes (:class:`ParameterValues`, :class:`TireValues`: numbers or
CasADi expressions by name) live here too, since they are built from it.
"""

from __future__ import annotations

import functools
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from ..errors import ParameterError
from .parameters import QuarterCarParameters, TireParameters, check_convention

#: Fields of TireParameters that are not model values (labels, options, validation).
NON_MODEL_FIELDS = (
    *("name", "source", "shape", "repair", "eps_v", "eps_s", "Fz_min", "Fz_max"),
    "assumed",  # bore-torque block: the names of assumed values, not a value
)

#: ... and the convention of the equations (docs/model/chrono.md), an option too.
NON_MODEL_FIELDS = (*NON_MODEL_FIELDS, "convention")


@dataclass(frozen=True, slots=True)
class ParameterLayout:
    """Names of the entries of a parameter vector, in vector order, in groups.

    Attributes
    ----------
    names : tuple of str
        Entry names in vector order (unique).
    groups : tuple of (str, int, int)
        (group name, start, stop) of each group; one group ``"p"`` over all
        entries when none is given.
    """

    names: tuple[str, ...]
    groups: tuple[tuple[str, int, int], ...] = ()

    def __post_init__(self) -> None:
        names = tuple(self.names)
        object.__setattr__(self, "names", names)
        seen: set[str] = set()
        for name in names:
            if not isinstance(name, str) or name in seen:
                raise ParameterError("names", name, "must be distinct strings")
            seen.add(name)
        if not self.groups:
            object.__setattr__(self, "groups", (("p", 0, len(names)),))
        stops = [0] + [stop for _, _, stop in self.groups]
        if [start for _, start, _ in self.groups] != stops[:-1] or stops[-1] != len(names):
            raise ParameterError("groups", self.groups, "must cover the names in order")

    @classmethod
    def group(cls, group: str, names) -> ParameterLayout:
        """A layout of one group named ``group``."""
        names = tuple(names)
        return cls(names, ((group, 0, len(names)),))

    @classmethod
    def of_fields(cls, parameters_class: type, group: str = "car") -> ParameterLayout:
        """The fields of a parameters dataclass in declaration order, as one group."""
        return cls.group(group, (f.name for f in fields(parameters_class)))

    @classmethod
    def concat(cls, *layouts: ParameterLayout) -> ParameterLayout:
        """The layouts one after the other, keeping their groups.

        Raises
        ------
        ParameterError
            A name or a group name occurs in two layouts.
        """
        names: list[str] = []
        groups: list[tuple[str, int, int]] = []
        for layout in layouts:
            offset = len(names)
            names.extend(layout.names)
            groups.extend((g, a + offset, b + offset) for g, a, b in layout.groups)
        group_names = [g for g, _, _ in groups]
        if len(set(group_names)) != len(group_names):
            raise ParameterError("groups", group_names, "group names must be distinct")
        return cls(tuple(names), tuple(groups))

    @property
    def size(self) -> int:
        """Number of entries."""
        return len(self.names)

    @property
    def group_names(self) -> tuple[str, ...]:
        """The groups' names in vector order."""
        return tuple(g for g, _, _ in self.groups)

    def index(self, name: str) -> int:
        """Position of ``name``; ParameterError listing the names if unknown."""
        try:
            return self.names.index(name)
        except ValueError:
            raise ParameterError(
                "name", name, f"is not in the layout; known: {', '.join(self.names)}"
            ) from None

    def slice(self, group: str) -> slice:
        """The positions of ``group`` as a slice."""
        for g, start, stop in self.groups:
            if g == group:
                return slice(start, stop)
        known = ", ".join(self.group_names)
        raise ParameterError("group", group, f"is not a group; known: {known}")

    def part(self, vector, group: str):
        """The entries of ``group`` of ``vector`` (NumPy or CasADi)."""
        return vector[self.slice(group)]

    def sub(self, group: str) -> ParameterLayout:
        """The layout of one group."""
        return ParameterLayout.group(group, self.names[self.slice(group)])

    def pack(self, *sources: Any, **by_group: Any) -> np.ndarray:
        """A float vector of the values by name from mappings or objects.

        Each name is looked up in the sources in turn: a key of a mapping
        or an attribute of an object.  A source given by group name
        (``layout.pack(tire=tire, car=car)``) serves only that group's names
        and is asked first.

        Raises
        ------
        ParameterError
            A name is found in none of the sources, or a group is unknown.
        """
        out = np.empty(self.size)
        for group in by_group:
            self.slice(group)  # unknown group -> ParameterError
        for group, start, stop in self.groups:
            chain = ((by_group[group],) if group in by_group else ()) + sources
            if len(chain) == 1 and not isinstance(chain[0], Mapping):
                # One object (the usual tire=tire, car=car): attributes read
                # in one pass; a missing one falls through to the loop below,
                # which names it.
                source, names = chain[0], self.names[start:stop]
                try:
                    out[start:stop] = [float(getattr(source, name)) for name in names]
                    continue
                except AttributeError:
                    pass
            for i in range(start, stop):
                out[i] = float(_lookup(self.names[i], chain))
        return out

    def unpack(self, vector) -> dict[str, Any]:
        """Name -> entry of ``vector`` (NumPy array, list, CasADi SX/MX/DM).

        Raises
        ------
        ParameterError
            The vector's length is not :attr:`size`.
        """
        n = _length(vector)
        if n != self.size:
            raise ParameterError("vector", f"length {n}", f"must have length {self.size}")
        return {name: vector[i] for i, name in enumerate(self.names)}


def _lookup(name: str, sources) -> Any:
    for source in sources:
        if isinstance(source, Mapping):
            if name in source:
                return source[name]
        elif hasattr(source, name):
            return getattr(source, name)
    raise ParameterError(name, None, "is given by none of the sources to pack")


def _length(vector) -> int:
    shape = getattr(vector, "shape", None)
    if shape is not None and len(shape) == 2:  # CasADi matrices and 2-D arrays
        if min(shape) > 1:
            raise ParameterError("vector", f"shape {shape}", "must be a vector")
        return int(shape[0] * shape[1])
    return len(vector)


@dataclass(frozen=True, slots=True)
class TireStructure:
    """What fixes the symbolic form of the tire model, without its values.

    Two tires with equal structures give the same CasADi expressions up to
    the values in the parameter vector, so Functions, integrators and
    solvers are cached by structure.

    Attributes
    ----------
    names : tuple of str
        The model values, in vector order (:attr:`layout`).
    lateral, load_dependent : bool
        Whether lateral data and values at 2*FzN are given.
    shape, repair : str
        Options of the characteristic.
    eps_v, eps_s : float
        Smoothing widths (:mod:`tmeasy_sym.laws.smooth`).
    convention : str
        ``"paper"`` (the default) or ``"chrono8"``: the places where Project
        Chrono 8's ``ChTMeasyTire`` differs from the paper (docs/model/chrono.md).
    """

    names: tuple[str, ...]
    lateral: bool
    load_dependent: bool
    shape: str
    repair: str
    eps_v: float
    eps_s: float
    convention: str = "paper"

    def __post_init__(self) -> None:
        check_convention(self.convention)

    @classmethod
    def of(cls, tire: TireParameters | TireStructure) -> TireStructure:
        """The structure of a tire (a structure is returned as it is)."""
        if isinstance(tire, TireStructure):
            return tire
        return cls(
            names=tuple(n for n in _model_fields(type(tire)) if getattr(tire, n) is not None),
            lateral=tire.has_axis("y"),
            load_dependent=tire.load_dependent,
            shape=tire.shape,
            repair=tire.repair,
            eps_v=tire.eps_v,
            eps_s=tire.eps_s,
            convention=tire.convention,
        )

    @property
    def layout(self) -> ParameterLayout:
        """The layout of ``p_tire``: one group ``"tire"``."""
        return _tire_group(self.names)

    def has_axis(self, axis: str) -> bool:
        """True for ``"x"``, and for ``"y"`` when lateral data are given."""
        return axis == "x" or self.lateral

    @property
    def chrono8(self) -> bool:
        """True under Project Chrono 8's convention."""
        return self.convention == "chrono8"

    @property
    def transition(self) -> str:
        """The shape the model uses: the tire's, or Chrono's ``"parabolic"`` under chrono8."""
        return "parabolic" if self.chrono8 else self.shape


@functools.cache
def _model_fields(cls: type) -> tuple[str, ...]:
    """The fields of a tire parameters class that may be model values, in order."""
    return tuple(f.name for f in fields(cls) if f.name not in NON_MODEL_FIELDS)


def tire_layout(tire: TireParameters | TireStructure) -> ParameterLayout:
    """Layout of the tire vector ``p_tire`` (group ``"tire"``)."""
    return TireStructure.of(tire).layout


@functools.lru_cache(maxsize=64)
def _tire_group(names: tuple[str, ...]) -> ParameterLayout:
    return ParameterLayout.group("tire", names)


@functools.lru_cache(maxsize=64)
def car_layout(car_class: type = QuarterCarParameters) -> ParameterLayout:
    """Layout of the car vector ``p_car`` (group ``"car"``) of a car parameters class."""
    return ParameterLayout.of_fields(car_class, "car")


def model_layout(
    tire: TireParameters | TireStructure, car_class: type = QuarterCarParameters
) -> ParameterLayout:
    """Layout of ``p_model = (p_tire, p_car)``: groups ``"tire"`` and ``"car"``."""
    return ParameterLayout.concat(tire_layout(tire), car_layout(car_class))


@dataclass(frozen=True, slots=True)
class ParameterValues(Mapping):
    """Model values as numbers or CasADi expressions, by name.

    A read-only mapping name -> value; the model's equations read it as
    ``cv["m"]`` whether the values are floats or symbols.

    Attributes
    ----------
    values : dict
        Name -> float or CasADi expression.
    name : str
        A label for messages ("" when built from a vector).
    """

    values: dict[str, Any]
    name: str = ""

    def __getitem__(self, key: str) -> Any:
        return self.values[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self.values)

    def __len__(self) -> int:
        return len(self.values)

    @classmethod
    def numeric(cls, obj: Any) -> ParameterValues:
        """All fields of a parameters dataclass ``obj`` as its floats."""
        return cls({n: getattr(obj, n) for n in ParameterLayout.of_fields(type(obj)).names})

    @classmethod
    def from_vector(cls, layout: ParameterLayout, p) -> ParameterValues:
        """Values taken from a vector ordered as ``layout``."""
        return cls(layout.unpack(p))


@dataclass(frozen=True, slots=True)
class TireValues(ParameterValues):
    """A tire's model values as numbers or CasADi expressions.

    Attributes
    ----------
    values : dict
        Field name -> float or CasADi expression, for every model value.
    name : str
        The tire's label, for messages ("" when built from a structure).
    structure : TireStructure
        Options and structure of the tire.
    """

    structure: TireStructure = field(kw_only=True)

    @classmethod
    def numeric(cls, tire: TireParameters) -> TireValues:
        """All values as the floats of ``tire``."""
        structure = TireStructure.of(tire)
        values = {n: getattr(tire, n) for n in structure.names}
        return cls(values, tire.name, structure=structure)

    @classmethod
    def from_vector(cls, tire: TireParameters | TireStructure, p) -> TireValues:
        """Values taken from a vector ordered as :func:`tire_layout` of ``tire``."""
        structure = TireStructure.of(tire)
        return cls(structure.layout.unpack(p), getattr(tire, "name", ""), structure=structure)
