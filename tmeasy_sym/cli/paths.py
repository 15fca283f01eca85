"""Output paths of the commands: checked before any computation, written atomically.

Commands of other packages (``ocp``, ``studies``) use the same helpers:
:func:`check_output_path` for an option of their own, :func:`saved_figure`
to save a matplotlib figure atomically.  :func:`check_outputs` (called by
``tmeasy`` before every command) checks the common options ``--csv`` and
``--plot`` (files) and ``--out`` (a folder).
"""

from __future__ import annotations

from ..files import atomic_path, check_output_path

#: Options naming an output file or folder: argparse dest -> (option, is a folder).
OUTPUT_OPTIONS = {"csv": ("--csv", False), "plot": ("--plot", False), "out": ("--out", True)}


def check_outputs(args) -> None:
    """Check every output option of ``args`` that is set (see :data:`OUTPUT_OPTIONS`).

    Raises
    ------
    ParameterError
        One names an output that cannot be written (missing or unwritable
        folder, a folder where a file is wanted, ...).
    """
    for dest, (option, folder) in OUTPUT_OPTIONS.items():
        value = getattr(args, dest, None)
        if value:
            check_output_path(option, value, folder=folder)


def saved_figure(path):
    """Context manager: a temporary name (same suffix) to save a figure to, renamed to
    ``path`` when the block succeeds (:func:`tmeasy_sym.files.atomic_path`)."""
    return atomic_path(path)


__all__ = ["OUTPUT_OPTIONS", "check_output_path", "check_outputs", "saved_figure"]
