"""Minimum-distance braking of the quarter car to stand-still (``tmeasy braking``).

Entry :func:`solve_braking` (:mod:`.robust`: the baselines, the starts, the
mesh refinement and the replay; the low-level solve of one mesh from one
start is :func:`.solve.solve_mesh`); problem data :class:`BrakingProblem`
(:mod:`.problem`); the transcription's options :class:`TranscriptionOptions`
(:mod:`.options`); the baselines in :mod:`.baselines`; the ``tmeasy
braking`` command in :mod:`.cli`.  :class:`BrakingSolver` (:mod:`.solve`)
is the built NLP of one tire structure; its results carry the NLP solution
with its multipliers (:class:`NlpSolution`, :mod:`.result`), which the
post-optimal sensitivities of :mod:`studies.braking` use.

Not yet on the core's transcription
-----------------------------------
This problem still builds and solves its own structured Radau NLP
(:mod:`.transcription`, :mod:`.scaling`, :mod:`.states`, :mod:`.solve`)
rather than :class:`ocp.core.Transcription` and :class:`ocp.core.CoreSolver`;
moving it onto them is open.

What it takes from other packages
---------------------------------
- :mod:`ocp.core`: the solver's options (:mod:`ocp.core.options`), the
  per-solve limits and the search's budget (:mod:`ocp.core.limits`), the
  structured derivatives (:mod:`ocp.core.structured`), the BLAS threads
  (:mod:`ocp.core.blas`) and the slip variable's change of variables
  (:mod:`ocp.core.slip`, which :mod:`.states` bounds);
- :mod:`ocp.drive`: the search over starts and meshes
  (:mod:`ocp.drive.search`);
- :mod:`ocp.problems.two_track_braking`: only its command line, which
  ``tmeasy braking --vehicle two-track`` hands over to
  (:mod:`ocp.problems.two_track_braking.cli`, imported when run).

What other packages take from it: the two-track stop
(:mod:`ocp.problems.two_track_braking`) and the lane change
(:mod:`ocp.problems.lane_change`) reuse its Radau transcription
(:mod:`.transcription`), slip variable (:mod:`.states`), speed range
(:mod:`.problem`), IPOPT settings (:mod:`.solve`) and
:data:`~.options.MAX_NODES`; the closed loop (:mod:`ocp.control`) its
problem data, road, baselines and the open-loop optimum (:func:`solve_braking`).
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
