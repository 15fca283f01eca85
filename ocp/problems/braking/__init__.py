"""Minimum-distance braking of the quarter car to stand-still (``tmeasy braking``).

Entry :func:`solve_braking` (:mod:`.robust`: the baselines, the starts, the
mesh refinement and the replay; the low-level solve of one mesh from one
start is :func:`.solve.solve_mesh`); problem data :class:`BrakingProblem`
(:mod:`.problem`); the transcription's options :class:`TranscriptionOptions`
(:mod:`ocp.core.options`); the baselines in :mod:`.baselines`; the ``tmeasy
braking`` command in :mod:`.cli`.  :class:`BrakingSolver` (:mod:`.solve`)
is the built NLP of one tire structure; its results carry the NLP solution
with its multipliers (:class:`NlpSolution`, :mod:`.result`), which the
post-optimal sensitivities of :mod:`studies.braking` use.

Not yet on the core's transcription
-----------------------------------
This problem still builds and solves its own structured Radau NLP
(:mod:`.transcription`, :mod:`.scaling`, :mod:`.solve`)
rather than :class:`ocp.core.Transcription` and :class:`ocp.core.CoreSolver`;
moving it onto them is open.

What it takes from other packages
---------------------------------
- :mod:`ocp.core`: the solver's and the transcription's options and
  :data:`~ocp.core.options.MAX_NODES` (:mod:`ocp.core.options`), the
  IPOPT settings and statuses (:func:`ocp.core.solve.nlp_and_options`,
  :data:`~ocp.core.solve.SOLVED`), the mesh and the Radau interval
  (:mod:`ocp.core.transcription`), the NLP's layout and the structured
  derivatives (:mod:`ocp.core.structured`), the per-solve limits, the
  search's budget and the speed range (:mod:`ocp.core.limits`), the BLAS
  threads (:mod:`ocp.core.blas`), the slip variable's change of variables
  and its bound :data:`~ocp.core.slip.SIGMA_MAX` (:mod:`ocp.core.slip`) and
  the tire's peak at a load (:mod:`ocp.core.tire`);
- :mod:`ocp.verify`: the replay's settings (:mod:`ocp.verify.replay`:
  ``MESH_TOLERANCE``, ``IDAS_OPTIONS``, ``SUBSTEPS``, ``END``);
- :mod:`ocp.drive`: the search over starts and meshes
  (:mod:`ocp.drive.search`) and the margin over the baselines
  (:data:`ocp.drive.driver.BASELINE_TOLERANCE`);
- no other problem: ``tmeasy braking --vehicle two-track`` finds the
  two-track stop's command line (:mod:`ocp.problems.two_track_braking.cli`)
  through the entry point group ``tmeasy.braking_vehicles``.

What other packages take from it: no other problem; the closed loop
(:mod:`ocp.control`) its problem data, road, baselines and the open-loop
optimum (:func:`solve_braking`).
"""

from .problem import BrakingProblem
from .result import BrakingResult, NlpSolution
from .robust import solve_braking
from .solve import BrakingSolver

__all__ = [
    "BrakingProblem",
    "BrakingResult",
    "BrakingSolver",
    "NlpSolution",
    "solve_braking",
]
