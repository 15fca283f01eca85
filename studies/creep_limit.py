"""The largest vN that keeps the held car's creep under a limit.

The creep per minute on the hill is 60 s times the mean creep velocity
between 10 s and 90 s (:mod:`studies.hill_outputs`).  Newton's method on
vN uses its forward-sensitivity derivative d(creep)/d(vN) and starts at the
closed form of the creep balance, creep = 60*vN*s* (:mod:`studies.analytic`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from tmeasy_sym.errors import ParameterError, SimulationError
from tmeasy_sym.sim.hill import hill_scenario

from .analytic import hold_prediction
from .hill_sensitivity import hill_sensitivities


@dataclass(frozen=True, slots=True, kw_only=True)
class CreepLimit:
    """The vN at which the simulated creep equals the limit.

    Attributes
    ----------
    limit_mm_per_min : float
        The creep limit [mm/min].
    vN : float
        Largest vN [m/s] with creep <= limit (creep increases with vN).
    closed_form_vN : float
        limit/(60 s/min * 1000 mm/m * s*) [m/s] from the creep balance.
    creep_mm_per_min : float
        Simulated creep at ``vN`` [mm/min].
    iterations : int
        Newton iterations.
    """

    limit_mm_per_min: float
    vN: float
    closed_form_vN: float
    creep_mm_per_min: float
    iterations: int


def creep_limit(
    tire, car, *, limit_mm_per_min: float = 1.0, scenario=None, rtol: float = 1e-8
) -> CreepLimit:
    """Solve creep(vN) = limit for vN by Newton's method with forward sensitivities.

    Parameters
    ----------
    tire, car : parameters (vN of ``tire`` is replaced)
    limit_mm_per_min : float
        Creep limit [mm/min], > 0.
    scenario : Scenario, optional
        The hill maneuver (default :func:`tmeasy_sym.sim.hill.hill_scenario`).
    rtol : float
        Relative tolerance on the creep.
    """
    if not (math.isfinite(limit_mm_per_min) and limit_mm_per_min > 0):
        raise ParameterError("limit_mm_per_min", limit_mm_per_min, "must be a finite number > 0")
    alpha = (scenario or hill_scenario()).alpha_deg
    slip = hold_prediction(tire, car, alpha_deg=alpha).creep_slip
    vN = closed = limit_mm_per_min / (60.0 * 1000.0 * slip)
    for iteration in range(1, 11):
        trial = dataclasses.replace(tire, vN=vN)
        result = hill_sensitivities(
            tire=trial, car=car, scenario=scenario, parameters=("vN",), linearized=False
        )
        creep = 60.0 * result.value("creep_velocity_mm_s")
        slope = 60.0 * result.derivative("creep_velocity_mm_s", "vN")
        if abs(creep - limit_mm_per_min) <= rtol * limit_mm_per_min:
            return CreepLimit(
                limit_mm_per_min=limit_mm_per_min,
                vN=vN,
                closed_form_vN=closed,
                creep_mm_per_min=creep,
                iterations=iteration,
            )
        vN = vN - (creep - limit_mm_per_min) / slope
        if not vN > 0:
            raise SimulationError(f"the creep-limit iteration left vN > 0: vN = {vN:g} m/s")
    raise SimulationError(f"the creep-limit iteration did not converge: creep {creep:g} mm/min")
