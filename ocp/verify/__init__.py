"""Checks of a core solution against its own model: the IDAS replay and the defects.

:func:`replay` (one tolerance, any :class:`ocp.core.OptimalControlProblem`).
"""

from .replay import MESH_TOLERANCE, TOLERANCE, Replay, replay

__all__ = ["MESH_TOLERANCE", "TOLERANCE", "Replay", "replay"]
