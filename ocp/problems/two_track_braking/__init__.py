"""The two-track vehicle's minimum-distance stop (``tmeasy braking --vehicle two-track``).

Entry :func:`solve_vehicle_braking` (:mod:`.solve`) with
:class:`VehicleBrakingProblem` (:mod:`.problem`, with the scaled model); the
NLP (:mod:`.nlp`), its starts (:mod:`.starts`), the IDAS replay
(:mod:`.replay`), the result :class:`VehicleBrakingResult` (:mod:`.result`),
the plot (:mod:`.plotting`) and the command line (:mod:`.cli`, run by
``tmeasy braking --vehicle two-track``).  The same stop written as a core
problem, a step of its move onto the core: :mod:`.on_core`.

What it takes from other packages
---------------------------------
No other problem (``tmeasy braking --vehicle two-track`` comes to it from
:mod:`ocp.problems.braking.cli` through the entry point ``two-track`` of the
group ``tmeasy.braking_vehicles``, which names :mod:`.cli`).

- :mod:`ocp.core`: the vehicle's parameters, scaled model, start and solver
  settings (:mod:`ocp.core.two_track`, which the lane change uses too), the
  Radau collocation of one interval and the mesh
  (:mod:`ocp.core.transcription`), the NLP's layout and the structured
  derivatives (:mod:`ocp.core.structured`), the slip bound
  (:data:`~ocp.core.slip.SIGMA_MAX`), the speed range, the per-solve limits
  and the budget (:mod:`ocp.core.limits`), the tire's peak at a load
  (:mod:`ocp.core.tire`), the transcription's and the solver's options and
  :data:`~ocp.core.options.MAX_NODES` (:mod:`ocp.core.options`), the IPOPT
  settings and statuses (:mod:`ocp.core.solve`), the BLAS threads;
- :mod:`ocp.verify`: the vehicle's IDAS interval
  (:mod:`ocp.verify.two_track`) and the replay's settings
  (:mod:`ocp.verify.replay`);
- :mod:`ocp.drive`: the search over starts and meshes
  (:mod:`ocp.drive.search`) and the margin over the baseline
  (:data:`~ocp.drive.driver.BASELINE_TOLERANCE`).
"""

from .problem import VehicleBrakingProblem
from .result import VehicleBrakingResult
from .solve import solve_vehicle_braking

__all__ = ["VehicleBrakingProblem", "VehicleBrakingResult", "solve_vehicle_braking"]
