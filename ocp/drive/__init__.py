"""The driver of core problems: starts, meshes, baselines, time budget (:func:`drive`)."""

from .driver import BASELINE, NOT_ADEQUATE, Attempt, DriveResult, drive

__all__ = ["BASELINE", "NOT_ADEQUATE", "Attempt", "DriveResult", "drive"]
