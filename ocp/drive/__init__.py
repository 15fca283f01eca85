"""The driver of problems: starts, meshes, baselines, time budget, the attempts.

One search over starts and meshes (:mod:`ocp.drive.search`:
:func:`try_starts`, :func:`search_meshes`) with the hooks of a
:class:`StartSearch`.  :func:`drive` runs it on a core problem
(:mod:`ocp.core`), solving and replaying it itself; a problem with its own
NLP and solver (the braking problems) gives its own hooks.
"""

from .driver import BASELINE, BASELINE_TOLERANCE, NOT_ADEQUATE, Attempt, DriveResult, drive
from .search import BudgetSpent, StartSearch, search_meshes, try_starts

__all__ = [
    "BASELINE",
    "BASELINE_TOLERANCE",
    "NOT_ADEQUATE",
    "Attempt",
    "BudgetSpent",
    "DriveResult",
    "StartSearch",
    "drive",
    "search_meshes",
    "try_starts",
]
