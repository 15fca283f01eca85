"""A tqdm progress bar that can be switched off (and is off when tqdm is missing)."""

from __future__ import annotations

import contextlib
import sys


class _Silent:
    def update(self, n: int = 1) -> None:
        """Do nothing."""


@contextlib.contextmanager
def progress_bar(total: int, description: str, enabled: bool = True):
    """A ``tqdm`` bar on stderr over ``total`` steps, or a silent stand-in.

    Parameters
    ----------
    total : int
        Number of steps.
    description : str
        Label of the bar.
    enabled : bool
        False gives the silent stand-in (for tests and ``--json``).
    """
    if not enabled:
        yield _Silent()
        return
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is a dependency of the studies
        yield _Silent()
        return
    with tqdm(total=total, desc=description, file=sys.stderr, leave=False) as bar:
        yield bar
