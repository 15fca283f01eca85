"""The driver of problems: starts, meshes, baselines, time budget, the attempts.

:func:`drive` solves a core problem (:mod:`ocp.core`) itself; a problem with
its own NLP and solver runs the same search through the hooks of a
:class:`StartSearch` (:func:`search_meshes`, :func:`try_starts`;
:mod:`ocp.drive.search`).
"""

from .driver import BASELINE, NOT_ADEQUATE, Attempt, DriveResult, drive
from .search import BudgetSpent, StartSearch, search_meshes, try_starts

__all__ = [
    "BASELINE",
    "NOT_ADEQUATE",
    "Attempt",
    "BudgetSpent",
    "DriveResult",
    "StartSearch",
    "drive",
    "search_meshes",
    "try_starts",
]
