"""The two-track vehicle's minimum-distance stop (``tmeasy braking --vehicle two-track``).

Entry :func:`solve_vehicle_braking` (:mod:`.solve`) with
:class:`VehicleBrakingProblem` (:mod:`.problem`, with the scaled model); the
NLP (:mod:`.nlp`), its starts (:mod:`.starts`), the IDAS replay
(:mod:`.replay`), the result :class:`VehicleBrakingResult` (:mod:`.result`),
the plot (:mod:`.plotting`) and the command line (:mod:`.cli`, run by
``tmeasy braking --vehicle two-track``).

What it takes from other packages
---------------------------------
- :mod:`ocp.problems.braking`, the quarter car's stop: its Radau
  collocation of one interval, mesh and layout
  (:mod:`ocp.problems.braking.transcription`), the slip variable
  (:mod:`ocp.problems.braking.states`), the speed range and the tire's peak
  (:mod:`ocp.problems.braking.problem`), the transcription's options and
  :data:`~ocp.core.options.MAX_NODES`
  (:mod:`ocp.core.options`), the IPOPT settings and status
  (:mod:`ocp.problems.braking.solve`), the replay's integrator settings
  (:mod:`ocp.problems.braking.replay`) and the margin over the baseline
  (:data:`~ocp.problems.braking.robust.BASELINE_TOLERANCE`);
- :mod:`ocp.core`: the solver's options, the per-solve limits and the
  budget, the structured derivatives, the BLAS threads;
- :mod:`ocp.drive`: the search over starts and meshes
  (:mod:`ocp.drive.search`).

The lane change (:mod:`ocp.problems.lane_change`) is built on its scaled
model, NLP, replay and solver settings.
"""

from .problem import VehicleBrakingProblem
from .result import VehicleBrakingResult
from .solve import solve_vehicle_braking

__all__ = ["VehicleBrakingProblem", "VehicleBrakingResult", "solve_vehicle_braking"]
