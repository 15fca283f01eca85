"""The installed version of tmeasy-sym, for the package's face and the files it writes."""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version


def library_version() -> str:
    """The installed version of tmeasy-sym ("0+unknown" from an uninstalled tree)."""
    try:
        return version("tmeasy-sym")
    except PackageNotFoundError:  # running from a source tree that is not installed
        return "0+unknown"
