"""Output paths of the commands: checked before any computation, written atomically.

Commands of other packages (``ocp``, ``studies``) use the same helpers:
:func:`check_output_path` for an option of their own, :func:`saved_figure`
to save a matplotlib figure atomically.  :func:`check_outputs` (called by
``tmeasy`` before every command) checks the common options ``--csv`` and
``--plot`` (files; a plot's suffix must be a figure format) and ``--out`` (a
folder, or a file for a command that sets ``out_is_file=True``), and refuses
two outputs on one path and an output that is one of the run's input files
(:data:`INPUT_OPTIONS`).
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

from ..errors import ParameterError
from ..files import atomic_path, check_output_path, same_file

#: Options naming an output file or folder: argparse dest -> (option, is a folder).
OUTPUT_OPTIONS = {"csv": ("--csv", False), "plot": ("--plot", False), "out": ("--out", True)}
#: Options that may name an input file: argparse dest -> option.  ``--road``
#: names one as ``points:FILE``, ``--plugin`` as the module ``MODULE:NAME``.
INPUT_OPTIONS = {
    "tire": "--tire",
    "vehicle": "--vehicle",
    "road": "--road",
    "ranges": "--ranges",
    "plugin": "--plugin",
    "tir": "--tir",
    "csv_in": "--csv",
}


def check_outputs(args) -> None:
    """Check every output option of ``args`` that is set (see the module docstring).

    Raises
    ------
    ParameterError
        One names an output that cannot be written (missing or unwritable
        folder, a folder where a file is wanted, a plot that is no figure
        format, ...), two name one file, or one names an input of the run.
    """
    outputs: list[tuple[str, Path]] = []
    for dest, (option, folder) in OUTPUT_OPTIONS.items():
        value = getattr(args, dest, None)
        if not value:
            continue
        folder = folder and not getattr(args, f"{dest}_is_file", False)
        target = check_output_path(option, value, folder=folder, plot=dest == "plot")
        for other, other_target in outputs:
            if same_file(target, other_target):
                raise ParameterError(option, value, f"names the same file as {other}")
        outputs.append((option, target))
    inputs = list(input_files(args))
    for option, target in outputs:
        for input_option, path in inputs:
            if same_file(target, path):
                raise ParameterError(
                    option, str(target), f"is an input of this run ({input_option}): refused"
                )


def input_files(args):
    """``(option, path)`` of every existing input file that ``args`` names."""
    for dest, option in INPUT_OPTIONS.items():
        values = getattr(args, dest, None)
        if not values:
            continue
        for value in values if isinstance(values, list) else [values]:
            path = _input_path(dest, str(value))
            if path is not None and os.path.exists(path):
                yield option, path


def _input_path(dest: str, value: str) -> str | None:
    if dest == "road":
        kind, _, rest = value.partition(":")
        return rest if kind == "points" and rest else None
    if dest == "plugin":
        module = value.partition(":")[0]
        try:
            spec = importlib.util.find_spec(module) if module else None
        except (ImportError, ValueError):
            return None
        return spec.origin if spec is not None and spec.has_location else None
    return value


def saved_figure(path):
    """Context manager: a temporary name (same suffix) to save a figure to, put in
    place as ``path`` when the block succeeds (:func:`tmeasy_sym.files.atomic_path`)."""
    return atomic_path(path)


__all__ = [
    "INPUT_OPTIONS",
    "OUTPUT_OPTIONS",
    "check_output_path",
    "check_outputs",
    "input_files",
    "saved_figure",
]
