"""The largest vN that keeps the held car's creep under a limit.

The creep on the hill is the mean creep velocity between 10 s and 90 s
[mm/s] (:mod:`studies.hill_outputs`), the unit of creep in every output of
the package.  Newton's method on vN uses its forward-sensitivity derivative
d(creep)/d(vN) and starts at the closed form of the creep balance, creep =
1000 mm/m * vN * s* (:mod:`studies.analytic`).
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
    limit_mm_s : float
        The creep limit [mm/s].
    vN : float
        Largest vN [m/s] with creep <= limit (creep increases with vN).
    closed_form_vN : float
        limit/(1000 mm/m * s*) [m/s] from the creep balance.
    creep_mm_s : float
        Simulated creep velocity at ``vN`` [mm/s].
    iterations : int
        Newton iterations.
    """

    limit_mm_s: float
    vN: float
    closed_form_vN: float
    creep_mm_s: float
    iterations: int


def creep_limit(
    tire, car, *, limit_mm_s: float = 1.0 / 60.0, scenario=None, rtol: float = 1e-8
) -> CreepLimit:
    """Solve creep(vN) = limit for vN by Newton's method with forward sensitivities.

    Parameters
    ----------
    tire, car : parameters (vN of ``tire`` is replaced)
    limit_mm_s : float
        Creep limit [mm/s], > 0 (default 1/60 mm/s: 1 mm per minute).
    scenario : Scenario, optional
        The hill maneuver (default :func:`tmeasy_sym.sim.hill.hill_scenario`).
    rtol : float
        Relative tolerance on the creep.
    """
    if not (math.isfinite(limit_mm_s) and limit_mm_s > 0):
        raise ParameterError("limit_mm_s", limit_mm_s, "must be a finite number > 0")
    alpha = (scenario or hill_scenario()).alpha_deg
    slip = hold_prediction(tire, car, alpha_deg=alpha).creep_slip
    vN = closed = limit_mm_s / (1000.0 * slip)
    for iteration in range(1, 11):
        trial = dataclasses.replace(tire, vN=vN)
        result = hill_sensitivities(
            tire=trial, car=car, scenario=scenario, parameters=("vN",), linearized=False
        )
        creep = result.value("creep_velocity_mm_s")
        slope = result.derivative("creep_velocity_mm_s", "vN")
        if abs(creep - limit_mm_s) <= rtol * limit_mm_s:
            return CreepLimit(
                limit_mm_s=limit_mm_s,
                vN=vN,
                closed_form_vN=closed,
                creep_mm_s=creep,
                iterations=iteration,
            )
        vN = vN - (creep - limit_mm_s) / slope
        if not vN > 0:
            raise SimulationError(f"the creep-limit iteration left vN > 0: vN = {vN:g} m/s")
    raise SimulationError(f"the creep-limit iteration did not converge: creep {creep:g} mm/s")
