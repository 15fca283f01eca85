"""Outputs written atomically, and output paths checked before any computation.

A CSV, JSON, PNG or report is first written to a temporary file in the
folder of its destination, flushed to disk and then renamed over the
destination (``os.replace``, atomic on POSIX and Windows), so a reader sees
either the old file or the complete new one, never a file cut mid-row.  A
folder of outputs (the generated C code, a study) is filled as a temporary
sibling folder and then swapped in.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO

from .errors import ParameterError


def _fsync_folder(folder: Path) -> None:
    """Make a rename in ``folder`` durable (where the platform allows it)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:  # e.g. Windows: folders cannot be opened
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _set_mode(temp: str | Path, target: Path, default: int) -> None:
    """Give ``temp`` the mode of ``target`` or, for a new one, ``default`` less the umask.

    ``tempfile`` creates private files (0600) and folders (0700); an output
    should get the permissions an ordinary ``open`` or ``mkdir`` would give.
    """
    try:
        mode = target.stat().st_mode & 0o7777 if target.exists() else default & ~_umask()
        os.chmod(temp, mode)
    except OSError:  # e.g. a file system without permissions
        pass


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike, mode: str = "w", **open_options) -> Iterator[IO]:
    """Open a temporary file beside ``path``; rename it to ``path`` on success.

    Parameters
    ----------
    path : path
        The destination.  Its folder must exist.
    mode : {"w", "wb"}
        Text or binary.
    **open_options
        Passed to :func:`open` (``newline``, ``encoding``, ...).

    Yields
    ------
    file object
        The open temporary file.  If the block raises, the temporary file is
        removed and ``path`` is left as it was.
    """
    if mode not in ("w", "wb"):
        raise ParameterError("mode", mode, "must be 'w' or 'wb'")
    if "b" not in mode:
        open_options.setdefault("encoding", "utf-8")
    with atomic_path(path) as temp, open(temp, mode, **open_options) as handle:
        yield handle
        handle.flush()
        os.fsync(handle.fileno())


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """A temporary file name beside ``path`` (same suffix), renamed to ``path`` on success.

    For writers that take a file name rather than a file object, such as
    matplotlib's ``savefig`` (which chooses the format from the suffix).
    """
    target = Path(path)
    fd, temp = tempfile.mkstemp(
        prefix=f".{target.stem}.", suffix=target.suffix or ".tmp", dir=target.parent
    )
    os.close(fd)
    try:
        _set_mode(temp, target, 0o666)
        yield Path(temp)
        os.replace(temp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(temp)
        raise
    _fsync_folder(target.parent)


@contextlib.contextmanager
def atomic_folder(path: str | os.PathLike) -> Iterator[Path]:
    """Fill a temporary sibling folder; on success it replaces ``path``.

    Files already in ``path`` are copied into the temporary folder first, so
    the result holds the old files that were not rewritten plus the new ones.
    If the block raises, the temporary folder is removed and ``path`` keeps
    its old content.

    Yields
    ------
    Path
        The temporary folder to write into.
    """
    target = Path(path)
    parent = target.parent
    temp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".tmp", dir=parent))
    try:
        _set_mode(temp, target, 0o777)
        if target.is_dir():
            shutil.copytree(target, temp, dirs_exist_ok=True, symlinks=True)
        yield temp
        _swap(temp, target)
    except BaseException:
        shutil.rmtree(temp, ignore_errors=True)
        raise
    _fsync_folder(parent)


def _swap(temp: Path, target: Path) -> None:
    """Put folder ``temp`` in the place of ``target`` (which may not exist)."""
    if not target.exists():
        os.replace(temp, target)
        return
    old = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".old", dir=target.parent))
    os.rmdir(old)
    os.replace(target, old)
    try:
        os.replace(temp, target)
    except BaseException:
        os.replace(old, target)
        raise
    shutil.rmtree(old, ignore_errors=True)


def check_output_path(option: str, path: str | os.PathLike, *, folder: bool = False) -> Path:
    """Check that ``path`` can be written, before any computation.

    Parameters
    ----------
    option : str
        The command-line option or argument that names the path (``"--csv"``).
    path : path
        A file to write, or (``folder=True``) a folder to create or fill.
    folder : bool
        ``path`` is a folder of outputs.

    Returns
    -------
    Path
        ``path`` as a Path.

    Raises
    ------
    ParameterError
        The folder that would hold the output does not exist or is not
        writable, the file is a folder, or the folder is a file.
    """
    target = Path(path)
    if str(path) == "" or target.name in ("", ".", ".."):
        raise ParameterError(option, str(path), "must name a file" if not folder else "bad name")
    if folder and target.exists() and not target.is_dir():
        raise ParameterError(option, str(path), "is a file, not a folder")
    if not folder and target.is_dir():
        raise ParameterError(option, str(path), "is a folder, not a file")
    parent = target.parent
    if parent.exists() and not parent.is_dir():
        raise ParameterError(option, str(path), f"{str(parent)!r} is a file, not a folder")
    if not parent.is_dir():
        raise ParameterError(option, str(path), f"folder {str(parent)!r} does not exist")
    # Writing a file or swapping a folder creates a temporary name in the
    # parent: try exactly that (os.access says yes to root on any folder).
    try:
        fd, probe = tempfile.mkstemp(prefix=".tmeasy-probe.", dir=parent)
    except OSError:
        raise ParameterError(
            option, str(path), f"folder {str(parent)!r} is not writable"
        ) from None
    os.close(fd)
    os.unlink(probe)
    if target.exists() and not os.access(target, os.W_OK):
        raise ParameterError(option, str(path), "is not writable")
    return target


def read_text_file(path: str | os.PathLike, what: str = "file") -> str:
    """The UTF-8 text of an input file, or a one-line :class:`ParameterFileError`.

    Parameters
    ----------
    path : path
        The file to read.
    what : str
        What the file is, for the message (``"tire file"``).

    Raises
    ------
    ParameterFileError
        The file does not exist, is a folder, cannot be read or is not text.
    """
    from .errors import ParameterFileError

    file = Path(path)
    if not file.exists():
        raise ParameterFileError(f"{path!s}: {what} not found")
    if file.is_dir():
        raise ParameterFileError(f"{path!s}: is a folder, not a {what}")
    try:
        return file.read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise ParameterFileError(
            f"{path!s}: not a text {what} (byte {err.start} is not UTF-8)"
        ) from None
    except OSError as err:
        raise ParameterFileError(f"{path!s}: cannot read the {what}: {err.strerror}") from None
