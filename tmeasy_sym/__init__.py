"""tmeasy-sym: the TMeasy tire model as a symbolic CasADi model.

The public face: one import gives the loaders, the simulation, the hill
maneuver, the named CasADi Functions and the parameter layout::

    import tmeasy_sym as tm

    tire, car = tm.load_tire("paper"), tm.load_car("paper")
    result = tm.simulate(tm.hill_scenario(), tire=tire, car=car)
    summary = tm.hill_summary(result, car)
    F = tm.quarter_car_function(tire)          # (state, TD, TBmax, alpha, p_tire, p_car)
    Fx, Fy = tm.steady_forces(sx, sy, Fz, tire=tire)     # NumPy arrays of any length
    tm.parameter_names(tire)                   # the order of p_tire
    tm.parameter_names(car)                    # the order of p_car

The names are imported on first use (module ``__getattr__``), so
``import tmeasy_sym`` stays cheap and loads CasADi only when needed.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from .version import library_version

__version__ = library_version()

#: Public name -> module that defines it.
_FACE = {
    "load_tire": "tmeasy_sym.params.tires",
    "load_car": "tmeasy_sym.params.cars",
    "paper_tire": "tmeasy_sym.params.sets",
    "paper_quarter_car": "tmeasy_sym.params.sets",
    "TireParameters": "tmeasy_sym.params.parameters",
    "QuarterCarParameters": "tmeasy_sym.params.parameters",
    "ParameterLayout": "tmeasy_sym.params.layout",
    "simulate": "tmeasy_sym.sim.simulation",
    "SimulationResult": "tmeasy_sym.sim.results",
    "Scenario": "tmeasy_sym.sim.scenario",
    "Phase": "tmeasy_sym.sim.scenario",
    "IntegratorOptions": "tmeasy_sym.sim.scenario",
    "hill_scenario": "tmeasy_sym.sim.hill",
    "hill_summary": "tmeasy_sym.sim.hill",
    "check_holdable": "tmeasy_sym.sim.hill",
    "hold_linearization": "tmeasy_sym.sim.hill",
    "hill_figure": "tmeasy_sym.sim.plotting",
    "plot_hill": "tmeasy_sym.sim.plotting",
    "tire_function": "tmeasy_sym.model.functions",
    "tire_moment_function": "tmeasy_sym.model.functions",
    "tire_full_function": "tmeasy_sym.model.functions",
    "steady_force_function": "tmeasy_sym.model.functions",
    "steady_forces": "tmeasy_sym.model.batch",
    "tire_forces": "tmeasy_sym.model.batch",
    "quarter_car_function": "tmeasy_sym.model.functions",
    "quarter_car_torque_function": "tmeasy_sym.model.functions",
    "tire_vector": "tmeasy_sym.model.functions",
    "car_vector": "tmeasy_sym.model.functions",
    "clear_caches": "tmeasy_sym.cache",
    "force": "tmeasy_sym.model.characteristic",
    "builtin_sets": "tmeasy_sym.params.tires",
    "characteristic_curves": "tmeasy_sym.cli.forces",
    "cache_info": "tmeasy_sym.cache",
    "FrictionProfile": "tmeasy_sym.road.friction",
    "TMeasyError": "tmeasy_sym.errors",
    "ParameterError": "tmeasy_sym.errors",
    "ParameterFileError": "tmeasy_sym.errors",
    "SimulationError": "tmeasy_sym.errors",
    "SolverError": "tmeasy_sym.errors",
    # the bore torque and parking (docs/model/bore.md)
    "bore_function": "tmeasy_sym.model.bore",
    "simulate_parking": "tmeasy_sym.sim.parking",
    "ParkingScenario": "tmeasy_sym.sim.parking",
    "parking_figure": "tmeasy_sym.sim.parking_plot",
    "load_vehicle": "tmeasy_sym.params.vehicles",
    # the engineer's guess from a tire size (docs/model/guess.md)
    "guess_tire": "tmeasy_sym.params.guess",
    # the Magic Formula from .tir files (docs/model/magic_formula.md)
    "read_tir": "tmeasy_sym.params.io_tir",
    "mf_forces": "tmeasy_sym.model.magic_formula",
    "mf_function": "tmeasy_sym.model.magic_formula",
    # fitting TMeasy to a .tir file or measurements (docs/model/fit.md)
    "fit_tire": "tmeasy_sym.fit",
    "FitResult": "tmeasy_sym.fit",
    "TwoTrackParameters": "tmeasy_sym.params.vehicles",
    "vehicle_vector": "tmeasy_sym.params.vehicles",
    "two_track_function": "tmeasy_sym.model.vehicle_functions",
    "simulate_vehicle": "tmeasy_sym.sim.vehicle_simulation",
    "VehicleScenario": "tmeasy_sym.sim.vehicle_simulation",
    "VehiclePhase": "tmeasy_sym.sim.vehicle_simulation",
    "VehicleResult": "tmeasy_sym.sim.vehicle_simulation",
    "vehicle_maneuver": "tmeasy_sym.sim.vehicle_maneuvers",
    "run_vehicle_maneuver": "tmeasy_sym.sim.vehicle_maneuvers",
}

__all__ = [
    "FitResult",
    "FrictionProfile",
    "IntegratorOptions",
    "ParameterError",
    "ParameterFileError",
    "ParameterLayout",
    "ParkingScenario",
    "Phase",
    "QuarterCarParameters",
    "Scenario",
    "SimulationError",
    "SimulationResult",
    "SolverError",
    "TMeasyError",
    "TireParameters",
    "TwoTrackParameters",
    "VehiclePhase",
    "VehicleResult",
    "VehicleScenario",
    "__version__",
    "bore_function",
    "builtin_sets",
    "cache_info",
    "car_vector",
    "characteristic_curves",
    "check_holdable",
    "clear_caches",
    "fit_tire",
    "force",
    "guess_tire",
    "hill_figure",
    "hill_scenario",
    "hill_summary",
    "hold_linearization",
    "load_car",
    "load_tire",
    "load_vehicle",
    "mf_forces",
    "mf_function",
    "paper_quarter_car",
    "paper_tire",
    "parameter_names",
    "parking_figure",
    "plot_hill",
    "quarter_car_function",
    "quarter_car_torque_function",
    "read_tir",
    "run_vehicle_maneuver",
    "simulate",
    "simulate_parking",
    "simulate_vehicle",
    "steady_force_function",
    "steady_forces",
    "tire_forces",
    "tire_full_function",
    "tire_function",
    "tire_moment_function",
    "tire_vector",
    "two_track_function",
    "vehicle_maneuver",
    "vehicle_vector",
]


def parameter_names(parameters) -> tuple[str, ...]:
    """The order of a parameter vector of the Functions: ``p_tire`` or ``p_car``.

    Parameters
    ----------
    parameters : TireParameters, a car (QuarterCarParameters or its class) or a vehicle
        A tire: its structure decides which values are entries (``None``
        fields are not), the order of :func:`tire_vector`.  A car (an
        instance or the class): the order of :func:`car_vector` (for the
        quarter car ``("m", "Theta", "r", "g", "dN")``).  A two-track
        vehicle (:func:`load_vehicle`, or its class): the order of
        :func:`vehicle_vector`, the two-track Functions' ``p_vehicle``.

    Returns
    -------
    tuple of str
        The names of the vector's entries, in order.
    """
    from dataclasses import is_dataclass

    from .params.layout import TireStructure, car_layout, tire_layout
    from .params.parameters import TireParameters
    from .params.vehicles import TwoTrackParameters, vehicle_layout

    if isinstance(parameters, (TireParameters, TireStructure)):
        return tire_layout(parameters).names
    car_class = parameters if isinstance(parameters, type) else type(parameters)
    if car_class is TwoTrackParameters:  # its vector leaves out the name, source and tire
        return vehicle_layout().names
    if not is_dataclass(car_class):
        from .errors import ParameterError

        rule = "must be a TireParameters, a car parameters object or its class"
        raise ParameterError("parameters", type(parameters).__name__, rule)
    return car_layout(car_class).names


def __getattr__(name: str) -> Any:
    module = _FACE.get(name)
    if module is None:
        raise AttributeError(f"module 'tmeasy_sym' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})


if TYPE_CHECKING:  # static analysers and IDEs see the face eagerly
    from .errors import (
        ParameterError,
        ParameterFileError,
        SimulationError,
        SolverError,
        TMeasyError,
    )
    from .fit import FitResult, fit_tire
    from .model.batch import steady_forces, tire_forces
    from .model.functions import (
        car_vector,
        quarter_car_function,
        quarter_car_torque_function,
        steady_force_function,
        tire_full_function,
        tire_function,
        tire_moment_function,
        tire_vector,
    )
    from .model.magic_formula import mf_forces, mf_function
    from .model.vehicle_functions import two_track_function
    from .params.cars import load_car
    from .params.io_tir import read_tir
    from .params.layout import ParameterLayout
    from .params.parameters import QuarterCarParameters, TireParameters
    from .params.sets import paper_quarter_car, paper_tire
    from .params.tires import load_tire
    from .params.vehicles import TwoTrackParameters, load_vehicle, vehicle_vector
    from .sim.hill import check_holdable, hill_scenario, hill_summary, hold_linearization
    from .sim.plotting import hill_figure, plot_hill
    from .sim.results import SimulationResult
    from .sim.scenario import IntegratorOptions, Phase, Scenario
    from .sim.simulation import simulate
    from .sim.vehicle_maneuvers import run_vehicle_maneuver, vehicle_maneuver
    from .sim.vehicle_simulation import (
        VehiclePhase,
        VehicleResult,
        VehicleScenario,
        simulate_vehicle,
    )
