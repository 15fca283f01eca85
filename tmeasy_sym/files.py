"""Outputs written atomically and safely, and output paths checked before any computation.

A CSV, JSON, PNG or report is first written to a temporary file in the
folder of its destination, flushed to disk and then renamed over the
destination (``os.replace``, atomic on POSIX and Windows), so a reader sees
either the old file or the complete new one, never a file cut mid-row.  A
folder of outputs (the generated C code, a study) is filled as a temporary
sibling folder and then swapped in.

What an output path names decides what is written:

- a regular file (or nothing yet) is replaced atomically, keeping its mode; a
  new file gets the mode an ordinary ``open`` gives (0666 less the umask);
- a symbolic link is followed: the file it names is replaced, the link stays;
- a character or block device or a FIFO is written to directly (``/dev/null``
  stays a device);
- a folder, a socket, or a name longer than the file system allows is refused
  by :func:`check_output_path`, before any computation.

Inside :func:`output_transaction` (the command line opens one around every
command) the renames wait until the block ends: the outputs of one run are
put in place together after the computation, all of them or, if the run
fails or is interrupted, none.  Every temporary file or folder is locked
(``flock``) while its run lives; one left by a killed run is removed by the
next write into that folder (:func:`clean_stale`).
"""

from __future__ import annotations

import contextlib
import contextvars
import errno
import os
import shutil
import stat
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

from .errors import ParameterError, ParameterFileError, TMeasyError

try:  # POSIX: temporaries are locked while their run lives
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None

#: Input files (tires, roads, ranges, vehicles) larger than this are refused.
MAX_INPUT_BYTES = 10 * 1024 * 1024
#: Every temporary file or folder of an output carries this in its name.
TEMP_TAG = ".tmeasy-part"
#: Longest stem of the output kept in a temporary's name (so it always fits).
_STEM_KEPT = 48


class OutputError(TMeasyError, OSError):
    """An output could not be written (a full disk, a device that refuses the
    bytes); the message names the path.  The command line exits with 1."""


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
        if target.exists() and not is_special(target):
            mode = target.stat().st_mode & 0o7777
        else:
            mode = default & ~_umask()
        os.chmod(temp, mode)
    except OSError:  # e.g. a file system without permissions
        pass


def is_special(path: str | os.PathLike) -> bool:
    """Whether ``path`` (links followed) is a character or block device or a FIFO."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return False
    return stat.S_ISCHR(mode) or stat.S_ISBLK(mode) or stat.S_ISFIFO(mode)


def output_target(path: str | os.PathLike) -> Path:
    """The file an output at ``path`` really writes: symbolic links followed.

    A link (at any level, dangling or not) is resolved, so that writing
    replaces the file it names and the link itself stays.
    """
    target = Path(path)
    return Path(os.path.realpath(target)) if _has_link(target) else target


def _has_link(path: Path) -> bool:
    return os.path.realpath(path) != os.path.abspath(path)


# -- temporaries: locked while their run lives, removed when it is gone ------


def _lock(fd: int) -> bool:
    """Take ``fd``'s exclusive lock without waiting; False if another holds it."""
    if fcntl is None:  # pragma: no cover
        return True
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as err:
        if err.errno in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
            return False
        return True  # a file system without locks: treat as ours
    return True


@dataclass(eq=False)
class _Temp:
    """A temporary file or folder of one output, locked by this process."""

    path: Path
    target: Path
    fd: int = field(default=-1)
    folder: bool = False

    def release(self) -> None:
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1

    def discard(self) -> None:
        if self.folder:
            shutil.rmtree(self.path, ignore_errors=True)
        else:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(self.path)
        self.release()


def _new_temp(target: Path, *, folder: bool = False, tag: str = TEMP_TAG) -> _Temp:
    """A locked temporary beside ``target`` (its suffix last, for matplotlib)."""
    prefix = f".{(target.name if folder else target.stem)[:_STEM_KEPT]}."
    suffix = tag if folder else f"{tag}{target.suffix[:16]}"
    if folder:
        path = tempfile.mkdtemp(prefix=prefix, suffix=suffix, dir=target.parent)
    else:
        fd, path = tempfile.mkstemp(prefix=prefix, suffix=suffix, dir=target.parent)
        os.close(fd)
    temp = _Temp(Path(path), target, folder=folder)
    try:
        temp.fd = os.open(path, os.O_RDONLY)
        _lock(temp.fd)
    except OSError:
        temp.fd = -1
    return temp


def clean_stale(folder: str | os.PathLike) -> list[Path]:
    """Remove the temporaries in ``folder`` that no live run holds (a killed run's).

    Returns the paths removed.  A temporary whose lock another process holds
    is left alone; anything that cannot be removed is left too.
    """
    removed = []
    try:
        names = [n for n in os.listdir(folder) if n.startswith(".") and TEMP_TAG in n]
    except OSError:
        return removed
    for name in names:
        path = Path(folder) / name
        try:
            fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
        except OSError:
            continue
        try:
            if not _lock(fd):
                continue  # a live run's
            if path.is_dir():
                shutil.rmtree(path)
            else:
                os.unlink(path)
            removed.append(path)
        except OSError:
            pass
        finally:
            os.close(fd)
    return removed


# -- putting a temporary in place -----------------------------------------------


def _write_through(temp: Path, target: Path) -> None:
    """Copy ``temp``'s bytes into the device or FIFO ``target`` (not replaced)."""
    fd = os.open(target, os.O_WRONLY)
    try:
        with open(temp, "rb") as source:
            while chunk := source.read(1 << 20):
                view = memoryview(chunk)
                while view:
                    view = view[os.write(fd, view) :]
    finally:
        os.close(fd)


def _put(temp: _Temp) -> None:
    """Put ``temp`` in the place of its target (see the module docstring)."""
    target = temp.target
    try:
        if temp.folder:
            _swap(temp.path, target)
        elif is_special(target):
            _write_through(temp.path, target)
            os.unlink(temp.path)
        else:
            os.replace(temp.path, target)
    except OSError as err:
        temp.discard()
        raise OutputError(f"{target}: cannot be written: {err.strerror or err}") from None
    temp.release()
    _fsync_folder(target.parent)


class _Transaction:
    """The outputs of one run, put in place together when it ends (:func:`output_transaction`)."""

    def __init__(self) -> None:
        self.temps: list[_Temp] = []

    def discard(self) -> None:
        for temp in self.temps:
            temp.discard()
        self.temps.clear()

    def commit(self) -> None:
        """Put every output in place: regular files and folders first, then devices.

        If one fails, the files already put back are restored (their old
        content, or removed where there was none) and the rest discarded.
        """
        temps = sorted(self.temps, key=lambda t: is_special(t.target))
        self.temps = []
        done: list[tuple[_Temp, Path | None]] = []
        try:
            for k, temp in enumerate(temps):
                backup = _backup(temp)
                try:
                    _put(temp)
                except BaseException:
                    if backup is not None:
                        os.unlink(backup)
                    raise
                done.append((temp, backup))
                temps[k] = None
        except BaseException:
            for temp in temps:
                if temp is not None:
                    temp.discard()
            for temp, backup in reversed(done):
                _restore(temp, backup)
            raise
        for _temp, backup in done:
            if backup is not None:
                with contextlib.suppress(OSError):
                    os.unlink(backup)


def _backup(temp: _Temp) -> Path | None:
    """A hard link to the regular file ``temp`` replaces, to restore it with."""
    target = temp.target
    if temp.folder or not target.is_file() or is_special(target):
        return None
    link = _new_temp(target, tag=".tmeasy-part-old")
    link.discard()
    try:
        os.link(target, link.path)
    except OSError:  # a file system without hard links: no way back
        return None
    return link.path


def _restore(temp: _Temp, backup: Path | None) -> None:
    with contextlib.suppress(OSError):
        if backup is not None:
            os.replace(backup, temp.target)
        elif not temp.folder and not is_special(temp.target):
            os.unlink(temp.target)


_TRANSACTION: contextvars.ContextVar[_Transaction | None] = contextvars.ContextVar(
    "tmeasy_output_transaction", default=None
)


@contextlib.contextmanager
def output_transaction() -> Iterator[None]:
    """Hold back the outputs written in the block; put them in place together at its end.

    Inside the block, :func:`atomic_write` and :func:`atomic_path` leave their
    temporary files (locked, see :func:`clean_stale`) instead of renaming
    them.  When the block ends normally every output is put in place, one
    right after the other; when it raises (an error, ``KeyboardInterrupt``)
    every temporary is removed and no output is touched.  Folders
    (:func:`atomic_folder`) are swapped in at once, as a run may go on to work
    in them.  Nested blocks join the outer one.
    """
    if _TRANSACTION.get() is not None:
        yield
        return
    transaction = _Transaction()
    token = _TRANSACTION.set(transaction)
    try:
        yield
    except BaseException:
        transaction.discard()
        raise
    finally:
        _TRANSACTION.reset(token)
    transaction.commit()


@contextlib.contextmanager
def atomic_write(
    path: str | os.PathLike, mode: str = "w", *, immediate: bool = False, **open_options
) -> Iterator[IO]:
    """Open a temporary file beside ``path``; it becomes ``path`` on success.

    Parameters
    ----------
    path : path
        The destination (see the module docstring for links and devices).
        Its folder must exist.
    mode : {"w", "wb"}
        Text or binary.
    immediate : bool
        Put the file in place when the block ends even inside
        :func:`output_transaction` (for state a run must keep if it is
        interrupted later, such as a study's finished batches).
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
    with atomic_path(path, immediate=immediate) as temp, open(temp, mode, **open_options) as out:
        yield out
        out.flush()
        os.fsync(out.fileno())


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, immediate: bool = False) -> Iterator[Path]:
    """A temporary file name beside ``path`` (same suffix), put in place on success.

    For writers that take a file name rather than a file object, such as
    matplotlib's ``savefig`` (which chooses the format from the suffix).
    ``immediate`` as in :func:`atomic_write`.
    """
    target = output_target(path)
    clean_stale(target.parent)
    temp = _new_temp(target)
    try:
        _set_mode(temp.path, target, 0o666)
        yield temp.path
    except BaseException:
        temp.discard()
        raise
    transaction = _TRANSACTION.get()
    if transaction is not None and not immediate and not _in_open_folder(target):
        transaction.temps.append(temp)
    else:
        _put(temp)


#: The temporary folders of the :func:`atomic_folder` blocks open in this context.
_OPEN_FOLDERS: contextvars.ContextVar[tuple[Path, ...]] = contextvars.ContextVar(
    "tmeasy_open_folders", default=()
)


def _in_open_folder(target: Path) -> bool:
    """Whether ``target`` lies in the temporary folder of an open :func:`atomic_folder`
    (which is put in place as a whole: its files go in at once)."""
    return any(target.is_relative_to(folder) for folder in _OPEN_FOLDERS.get())


@contextlib.contextmanager
def atomic_folder(path: str | os.PathLike) -> Iterator[Path]:
    """Fill a temporary sibling folder; on success it replaces ``path``.

    Files already in ``path`` are copied into the temporary folder first, so
    the result holds the old files that were not rewritten plus the new ones.
    If the block raises, the temporary folder is removed and ``path`` keeps
    its old content.  Files written into the temporary folder go in at once,
    also inside :func:`output_transaction`: the folder is the unit.

    Yields
    ------
    Path
        The temporary folder to write into.
    """
    target = output_target(path)
    clean_stale(target.parent)
    temp = _new_temp(target, folder=True)
    try:
        _set_mode(temp.path, target, 0o777)
        if target.is_dir():
            shutil.copytree(target, temp.path, dirs_exist_ok=True, symlinks=True)
        token = _OPEN_FOLDERS.set((*_OPEN_FOLDERS.get(), output_target(temp.path)))
        try:
            yield temp.path
        finally:
            _OPEN_FOLDERS.reset(token)
    except BaseException:
        temp.discard()
        raise
    _put(temp)


def _swap(temp: Path, target: Path) -> None:
    """Put folder ``temp`` in the place of ``target`` (which may not exist)."""
    if not target.exists():
        os.replace(temp, target)
        return
    old = _new_temp(target, folder=True, tag=".tmeasy-part-old")
    os.rmdir(old.path)
    try:
        os.replace(target, old.path)
        try:
            os.replace(temp, target)
        except BaseException:
            os.replace(old.path, target)
            raise
    finally:
        old.release()
    shutil.rmtree(old.path, ignore_errors=True)


# -- checks before the computation ----------------------------------------------


def plot_formats() -> tuple[str, ...]:
    """The file suffixes matplotlib can save a figure as (``png``, ``pdf``, ``svg``, ...)."""
    from matplotlib.backend_bases import FigureCanvasBase

    return tuple(sorted(FigureCanvasBase.get_supported_filetypes()))


def _name_max(folder: Path) -> int:
    try:
        return os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError, AttributeError):
        return 255


def check_output_path(
    option: str, path: str | os.PathLike, *, folder: bool = False, plot: bool = False
) -> Path:
    """Check that ``path`` can be written, before any computation.

    Parameters
    ----------
    option : str
        The command-line option or argument that names the path (``"--csv"``).
    path : path
        A file to write, or (``folder=True``) a folder to create or fill.
    folder : bool
        ``path`` is a folder of outputs.
    plot : bool
        ``path`` is a figure: its suffix must be a format matplotlib writes.

    Returns
    -------
    Path
        The path that will be written: ``path`` with symbolic links followed
        (:func:`output_target`).

    Raises
    ------
    ParameterError
        The name is empty or too long, the folder that would hold the output
        does not exist or is not writable, the file is a folder or a socket,
        the folder is a file, or a figure's suffix is not a format.
    """
    raw = Path(path)
    if str(path) == "" or raw.name in ("", ".", ".."):
        raise ParameterError(option, str(path), "must name a file" if not folder else "bad name")
    target = output_target(raw)
    limit = _name_max(target.parent if os.path.isdir(target.parent) else Path("."))
    if len(os.fsencode(target.name)) > limit:
        raise ParameterError(
            option, str(path), f"the file name is longer than the file system's {limit} bytes"
        )
    if folder and target.exists() and not target.is_dir():
        raise ParameterError(option, str(path), "is a file, not a folder")
    if not folder:
        _check_file_kind(option, path, target)
    parent = target.parent
    if parent.exists() and not parent.is_dir():
        raise ParameterError(option, str(path), f"{str(parent)!r} is a file, not a folder")
    if not parent.is_dir():
        raise ParameterError(option, str(path), f"folder {str(parent)!r} does not exist")
    _check_writable(option, path, target)
    if plot:
        formats = plot_formats()
        if target.suffix[1:].lower() not in formats:
            raise ParameterError(
                option, str(path), f"the suffix must name a figure format ({', '.join(formats)})"
            )
    return target


def _check_file_kind(option: str, path, target: Path) -> None:
    if target.is_dir():
        raise ParameterError(option, str(path), "is a folder, not a file")
    if target.exists() and not (target.is_file() or is_special(target)):
        raise ParameterError(option, str(path), "is neither a file, a device nor a FIFO")


def _check_writable(option: str, path, target: Path) -> None:
    """Try what writing does: a temporary in the folder (os.access says yes to root)."""
    parent = target.parent
    if not is_special(target):
        try:
            fd, probe = tempfile.mkstemp(prefix=f".probe{TEMP_TAG}", dir=parent)
        except OSError:
            raise ParameterError(
                option, str(path), f"folder {str(parent)!r} is not writable"
            ) from None
        os.close(fd)
        os.unlink(probe)
    if target.exists() and not os.access(target, os.W_OK):
        raise ParameterError(option, str(path), "is not writable")


def same_file(a: str | os.PathLike, b: str | os.PathLike) -> bool:
    """Whether two paths name one file (links followed; hard links too)."""
    if os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def read_text_file(
    path: str | os.PathLike, what: str = "file", *, limit: int = MAX_INPUT_BYTES
) -> str:
    """The UTF-8 text of an input file, or a one-line :class:`ParameterFileError`.

    Parameters
    ----------
    path : path
        The file to read (a FIFO or a device is read up to the limit).
    what : str
        What the file is, for the message (``"tire file"``).
    limit : int
        Most bytes read (:data:`MAX_INPUT_BYTES`); a longer file is refused.

    Raises
    ------
    ParameterFileError
        The file does not exist, is a folder, cannot be read, is larger than
        ``limit`` or is not text.
    """
    file = Path(path)
    if not file.exists():
        raise ParameterFileError(f"{path!s}: {what} not found")
    if file.is_dir():
        raise ParameterFileError(f"{path!s}: is a folder, not a {what}")
    try:
        if file.is_file() and file.stat().st_size > limit:
            raise ParameterFileError(
                f"{path!s}: the {what} is {file.stat().st_size} bytes, more than the"
                f" limit of {limit} bytes"
            )
        with open(file, "rb") as handle:
            data = handle.read(limit + 1)
    except OSError as err:
        raise ParameterFileError(f"{path!s}: cannot read the {what}: {err.strerror}") from None
    if len(data) > limit:
        raise ParameterFileError(f"{path!s}: the {what} is more than {limit} bytes")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ParameterFileError(
            f"{path!s}: not a text {what} (byte {err.start} is not UTF-8)"
        ) from None
    return text.replace("\r\n", "\n").replace("\r", "\n")  # as open() in text mode reads
