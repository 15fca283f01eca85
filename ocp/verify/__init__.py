"""Checks of a core solution against its own model: the IDAS replay and the defects.

:func:`replay` (one tolerance, any :class:`ocp.core.OptimalControlProblem`; with
:class:`Tracking` one loop closed around the plan).
"""

from .replay import MESH_TOLERANCE, TOLERANCE, Replay, Tracking, replay

__all__ = ["MESH_TOLERANCE", "TOLERANCE", "Replay", "Tracking", "replay"]
