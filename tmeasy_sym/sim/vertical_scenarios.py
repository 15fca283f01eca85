"""Built-in maneuvers of the vertical quarter car, and what to read from them.

- ``hill-bump``: the paper's Fig. 5 program (:func:`~tmeasy_sym.sim.hill.hill_scenario`)
  on the 15 degree hill with a 2 cm, 0.5 m bump at x = 26 m (horizontal),
  which the car crosses at about 10 m/s while it slides with the wheel
  locked;
- ``step``: rolling freely at 5 m/s over a 5 cm step at x = 2 m;
- ``jump``: rolling freely at 15 m/s over a 5 cm, 0.5 m bump at x = 3 m: the
  wheel leaves the road and lands again.

Positions on the road are horizontal x [m] (the road's coordinates); the
car's x runs along its base slope.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..params.sets.rill_hirschberg_2009 import ALPHA_DEG
from ..road.surfaces import Bump, Plane, Road, Step
from .hill import hill_scenario
from .results import SimulationResult
from .scenario import Phase, Scenario


@dataclass(frozen=True, slots=True, kw_only=True)
class VerticalManeuver:
    """A scenario (torque program, initial state), its road and the start mode.

    Attributes
    ----------
    name : str
    scenario : Scenario
    road : Road
    rolling_start : bool
        The wheel starts rolling freely (Omega0 = v0/rD).
    """

    name: str
    scenario: Scenario
    road: Road
    rolling_start: bool = False


def hill_bump(
    *, height: float = 0.02, length: float = 0.5, position: float = 26.0, **hill_options
) -> VerticalManeuver:
    """Fig. 5 on the hill with a bump (height, length, position in m)."""
    alpha = hill_options.pop("alpha_deg", ALPHA_DEG)
    road = Plane(slope_deg=alpha) + Bump(height_m=height, length=length, position=position)
    return VerticalManeuver(
        name="hill-bump", scenario=hill_scenario(alpha_deg=alpha, **hill_options), road=road
    )


def _rolling(name: str, road: Road, speed: float, duration: float) -> VerticalManeuver:
    scenario = Scenario(
        name=name,
        alpha_deg=0.0,
        phases=(Phase(label="roll", duration=duration),),
        v0=speed,
        output_step=5e-4,
    )
    return VerticalManeuver(name=name, scenario=scenario, road=road, rolling_start=True)


def step(
    *, height: float = 0.05, position: float = 2.0, speed: float = 5.0, duration: float = 1.5
) -> VerticalManeuver:
    """Rolling over a step (height [m] at position [m], speed [m/s], duration [s])."""
    return _rolling("step", Plane() + Step(height_m=height, position=position), speed, duration)


def jump(
    *,
    height: float = 0.05,
    length: float = 0.5,
    position: float = 3.0,
    speed: float = 15.0,
    duration: float = 0.6,
) -> VerticalManeuver:
    """Rolling fast over a bump, so that the wheel lifts off (units as above)."""
    road = Plane() + Bump(height_m=height, length=length, position=position)
    return _rolling("jump", road, speed, duration)


MANEUVERS = {"hill-bump": hill_bump, "step": step, "jump": jump}


def maneuver(name: str, **options) -> VerticalManeuver:
    """A built-in maneuver by name, with keyword options of its function."""
    if name not in MANEUVERS:
        raise ParameterError("maneuver", name, f"must be one of {', '.join(MANEUVERS)}")
    return MANEUVERS[name](**options)


def airborne_summary(result: SimulationResult, *, landing_window: float = 0.1) -> dict:
    """Lift-off figures: time without load, and the load when landing.

    The wheel counts as in the air where Fz = 0 exactly (the no-tension
    restriction is exactly 0 for tension).  That begins a little before the
    tire leaves the road: unloading fast, its damper would pull.  Times are
    resolved to the output grid.

    Returns
    -------
    dict with ``airborne_s`` (total time with Fz = 0), ``flights`` (number of
    intervals), ``liftoff_s`` and ``landing_s`` (first flight), ``peak_Fz_N``
    (overall), ``peak_Fz_landing_N`` (within ``landing_window`` s after the
    first landing), ``min_Fz_N`` and ``finite`` (no NaN or inf in any output).
    """
    t, Fz = result.t, result.outputs["Fz [N]"]
    finite = bool(all(np.all(np.isfinite(v)) for v in result.outputs.values()))
    air = Fz <= 0.0
    edges = np.diff(air.astype(int))
    starts, ends = np.nonzero(edges == 1)[0] + 1, np.nonzero(edges == -1)[0] + 1
    summary = {
        "airborne_s": float(np.sum(np.diff(t)[air[:-1]])),
        "flights": int(starts.size),
        "liftoff_s": float("nan"),
        "landing_s": float("nan"),
        "peak_Fz_N": float(np.max(Fz)),
        "peak_Fz_landing_N": float("nan"),
        "min_Fz_N": float(np.min(Fz)),
        "finite": finite,
    }
    if starts.size and ends.size and ends[-1] > starts[0]:
        first_end = ends[ends > starts[0]][0]
        land = t[first_end]
        window = (t >= land) & (t <= land + landing_window)
        summary.update(
            liftoff_s=float(t[starts[0]]),
            landing_s=float(land),
            peak_Fz_landing_N=float(np.max(Fz[window])),
        )
    return summary
