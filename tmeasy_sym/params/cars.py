"""Load a built-in car by name."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ..errors import ParameterError
from .sets import paper_quarter_car
from .sets.rill_hirschberg_2009_vertical import car


def _paper_vertical() -> Any:
    return car()


#: Built-in cars by name: the paper's rigid quarter car and its vertical variant.
BUILTIN_CARS: dict[str, Callable[[], Any]] = {
    "paper": paper_quarter_car,
    "paper-vertical": _paper_vertical,
}


def load_car(name: str):
    """A built-in car by name.

    Parameters
    ----------
    name : str
        ``"paper"``: the paper's quarter car (m = 400 kg, Theta = 1.2 kg m^2,
        r = 0.3 m, :class:`~tmeasy_sym.params.parameters.QuarterCarParameters`);
        ``"paper-vertical"``: the same car with chassis heave and wheel travel
        (:class:`~tmeasy_sym.model.vertical_car.VerticalCarParameters`).

    Raises
    ------
    ParameterError
        An unknown name; the message lists the known ones.
    """
    if name not in BUILTIN_CARS:
        raise ParameterError(
            "car", name, f"is not a built-in car; known: {', '.join(BUILTIN_CARS)}"
        )
    return BUILTIN_CARS[name]()
