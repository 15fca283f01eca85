"""The kernel cache: compiled C libraries, verified before loading, compiled once.

Every compiled kernel of the package (the batch loops of
:mod:`tmeasy_sym.codegen.batch`, the RODAS integrator of
:mod:`tmeasy_sym.codegen.variable_step`, the OCP's interval blocks, the fit's
row Functions of :mod:`tmeasy_sym.fit.kernels`) is one
entry of the cache folder (:func:`kernel_cache_dir`), named by the kernel and
the SHA-256 of its C source and the compiler command:

- ``NAME-HASH.so``, the library;
- ``NAME-HASH.so.sha256``, the SHA-256 of the library's bytes and its file
  name (``sha256sum``'s format), written after the library is in place.  A
  library is loaded only when its bytes match it: one whose digest is
  missing or does not match (garbled, truncated, another kernel's library)
  or that does not load is removed with its digest and compiled again,
  once; if that fails too, :class:`KernelBuildError`;
- ``.NAME-HASH.so.lock``: the entry's lock (``fcntl.flock``).  A process
  that finds no verified entry takes it (waiting up to :data:`LOCK_TIMEOUT`
  seconds, then :class:`KernelBuildError`), looks again and compiles only
  if the entry is still missing, so concurrent first runs compile once.

The compiler runs in a build folder ``.build-XXXX``, locked through the file
``.build-XXXX.lock`` while it is in use, in a process group of its own with a
watchdog: a small process of that group that reads a pipe from this process
and kills the group when the pipe closes, so the compiler (and the ``cc1``
of the ``cc`` driver) dies with this process however it ends, SIGKILL
included; an exception or Ctrl-C here kills the group at once.  Each compile
first removes the build folders of killed runs (a lock file that can be
taken is stale; a folder without one is removed after
:data:`UNLOCKED_BUILD_AGE` seconds).

Every compile says so first, in one note (:func:`tmeasy_sym.notes.compiling`:
what it compiles, the size of its C source, seconds or minutes, and the
folder), and its time in a second note after it; so does a wait for another
process's compile.  A warm cache compiles nothing and notes nothing.  The rule
is every compile, not an estimate of the long ones: a compile happens once per
machine and kernel, and on a loaded machine even the smallest kernel can take
seconds.

Each kernel has its level (-O2 for most, -O3 for the SoA batch loops, -O0
for sources of 1 MB or more); ``$TMEASY_KERNEL_LEVEL`` (:data:`LEVEL_ENV`,
one of :data:`LEVELS`) compiles every kernel at that level instead
(:func:`kernel_level`), for example O0 for the shortest compiles where
speed does not matter (the test suite sets it: it checks values, not
speed), O3 for the fastest code.  The level is part of an entry's name.

A caller that can do without a kernel catches :class:`KernelBuildError` and
says so with :func:`fallback_note`: one :class:`KernelFallbackWarning` per
fault and process (a cache folder that cannot be written is one fault,
however many kernels it stops).
"""

from __future__ import annotations

import contextlib
import ctypes
import hashlib
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TypeVar

try:
    import fcntl
except ImportError:  # not POSIX: no locks, the compiler runs as a plain child
    fcntl = None

from ..cache import keyed_cache
from ..errors import ParameterError, TMeasyError
from ..notes import compiling, duration_text, note, size_text
from . import compiler as _compiler

#: Environment variable naming the kernel cache folder.
CACHE_ENV = "TMEASY_KERNEL_CACHE"
FLAGS = (*_compiler.C_FLAGS, "-fPIC", "-shared")
#: The optimization levels a kernel may be compiled at (``load_compiled(level=...)``).
LEVELS = ("O0", "O1", "O2", "O3")
#: Environment variable naming the level of every kernel, in place of each one's own.
LEVEL_ENV = "TMEASY_KERNEL_LEVEL"


def kernel_level(level: str = "O2") -> str:
    """The level a kernel of level ``level`` is compiled at: ``$TMEASY_KERNEL_LEVEL``
    (one of :data:`LEVELS`) where it is set and not empty, else ``level``.

    Raises
    ------
    ParameterError
        ``$TMEASY_KERNEL_LEVEL`` is not one of :data:`LEVELS`.
    """
    value = os.environ.get(LEVEL_ENV, "")
    if not value:
        return level
    if value not in LEVELS:
        raise ParameterError(LEVEL_ENV, value, f"must be one of {', '.join(LEVELS)}")
    return value


def flags(level: str = "O2") -> tuple[str, ...]:
    """The flags of a kernel compiled at optimization ``level`` (:data:`FLAGS` at "O2")."""
    if level not in LEVELS:
        raise ValueError(f"level {level!r}: must be one of {', '.join(LEVELS)}")
    if level == "O2":
        return FLAGS
    return (*_compiler.optimization_flags(level), "-fPIC", "-shared")


OPENMP_FLAG = "-fopenmp"
#: Seconds a process waits for another one that compiles the same kernel.
LOCK_TIMEOUT = 900.0
#: Seconds after which a build folder without a lock file (of an earlier version) is stale.
UNLOCKED_BUILD_AGE = 3600.0
_POLL = 0.05
#: What a library that does not load raises: ctypes (OSError, a missing symbol's
#: AttributeError), casadi.external (RuntimeError).
_LOAD_ERRORS = (OSError, AttributeError, RuntimeError)
_NOTES = keyed_cache("kernel cache notes")
_T = TypeVar("_T")

#: The watchdog: runs the compiler (argv[2:]) in its own process group and kills
#: the group when the pipe argv[1] from the parent closes (the parent is gone).
_WATCHDOG = """\
import os, signal, subprocess, sys, threading
def watch(pipe):
    while os.read(pipe, 1):
        pass
    os.killpg(0, signal.SIGKILL)
threading.Thread(target=watch, args=(int(sys.argv[1]),), daemon=True).start()
try:
    code = subprocess.call(sys.argv[2:])
except OSError as err:
    print(err, file=sys.stderr)
    code = 127
sys.exit(code)
"""


class KernelBuildError(TMeasyError, RuntimeError):
    """A kernel could not be compiled, cached or loaded; the message says why.

    ``fault`` names what failed, ``("folder", path)`` or ``("entry", path)``:
    :func:`fallback_note` notes each fault once.
    """

    def __init__(self, message: str, fault: object = None) -> None:
        super().__init__(message)
        self.fault = message if fault is None else fault


class KernelFallbackWarning(UserWarning):
    """A compiled kernel is not available: its work runs uncompiled."""


def kernel_cache_dir() -> Path:
    """Folder of the compiled kernels: ``$TMEASY_KERNEL_CACHE``, else
    ``$XDG_CACHE_HOME/tmeasy-sym/kernels`` (``~/.cache`` without XDG)."""
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "tmeasy-sym" / "kernels"


def entry_path(name: str, source: str, compiler: str, level: str = "O2") -> Path:
    """The library of C ``source`` built by ``compiler`` at ``level`` (in the cache folder;
    at ``$TMEASY_KERNEL_LEVEL`` where it is set: :func:`kernel_level`)."""
    level = kernel_level(level)
    digest = hashlib.sha256("\0".join([source, compiler, *flags(level)]).encode()).hexdigest()
    return kernel_cache_dir() / f"{name}-{digest[:24]}.so"


def digest_path(path: Path) -> Path:
    """The digest file of the library ``path``."""
    return path.with_name(path.name + ".sha256")


def _sha256(path: Path) -> str:
    with open(path, "rb") as file:
        return hashlib.file_digest(file, "sha256").hexdigest()


def verified(path: Path) -> bool:
    """Whether the library ``path`` has its digest beside it and its bytes match it."""
    try:
        recorded = digest_path(path).read_text().split()
        return recorded == [_sha256(path), path.name]
    except OSError:
        return False


def fallback_note(err: KernelBuildError, instead: str) -> None:
    """Warn that a kernel is not used (:class:`KernelFallbackWarning`), once per fault.

    ``instead`` says what runs in its place; a cache folder that cannot be
    written stops every kernel, so its note says so instead.
    """
    folder = isinstance(err.fault, tuple) and err.fault[0] == "folder"
    text = f"running without compiled kernels: {err}" if folder else f"{instead}: {err}"
    _NOTES.get(err.fault, lambda: warnings.warn(text, KernelFallbackWarning, stacklevel=4))


def load_compiled(
    name: str,
    source: str,
    load: Callable[[Path], _T],
    compiler: str | None = None,
    *,
    what: str | None = None,
    level: str = "O2",
) -> _T:
    """``load(path)`` of the library of C ``source``, compiled once into the cache.

    ``what`` names the kernel in the notes of a compile (default ``kernel
    NAME``); ``level`` is the optimization level (:data:`LEVELS`; part of the
    entry's name, so each level has its own entry), unless
    ``$TMEASY_KERNEL_LEVEL`` names another (:func:`kernel_level`).

    The library is verified before ``load`` sees it (see the module
    docstring); one that fails the check, or whose ``load`` raises OSError,
    AttributeError or RuntimeError, is compiled again once (and then loaded
    through a private copy, since this process's loader holds the bad one
    under the entry's name).

    Raises
    ------
    ParameterError
        No C compiler is found (field ``CC``), or ``$TMEASY_KERNEL_LEVEL`` is
        not a level.
    KernelBuildError
        The compiler failed, the cache folder cannot be written, another
        process held the entry's lock for :data:`LOCK_TIMEOUT` s, or the
        library does not load after a rebuild.
    """
    compiler = _compiler.required_compiler(compiler)
    level = kernel_level(level)
    path = entry_path(name, source, compiler, level)
    what = what or f"kernel {name}"
    failure, rebuilt = None, False
    while True:
        if failure is not None or not verified(path):
            if rebuilt:
                message = f"kernel {path} does not load after a rebuild: {failure}"
                raise KernelBuildError(message, ("entry", str(path))) from failure
            rebuilt = _rebuild(path, source, compiler, failure is not None, what, level)
        try:
            if failure is None:
                return load(path)
            # The dynamic loader keeps what this process loaded under a file name
            # (the bad library): the rebuilt one is loaded through a name of its own.
            with _private_copy(path) as copy:
                return load(copy)
        except _LOAD_ERRORS as err:
            failure = err


@contextlib.contextmanager
def _private_copy(path: Path) -> Iterator[Path]:
    """A copy of the library ``path`` under a new name beside it, removed after use
    (a loaded library stays mapped)."""
    fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=".so")
    try:
        with os.fdopen(fd, "wb") as out, open(path, "rb") as source:
            shutil.copyfileobj(source, out)
        yield Path(name)
    finally:
        Path(name).unlink(missing_ok=True)


def compiled_library_path(
    name: str, source: str, compiler: str | None = None, *, what: str | None = None
) -> Path:
    """The verified library of C ``source`` (:func:`load_compiled`), not loaded."""
    return load_compiled(name, source, lambda path: path, compiler, what=what)


def compiled_library(
    name: str,
    source: str,
    compiler: str | None = None,
    symbols: tuple[str, ...] = (),
    *,
    what: str | None = None,
) -> ctypes.CDLL:
    """The library of C ``source`` (:func:`load_compiled`), loaded with ctypes.

    ``symbols`` must be in it (else it is compiled again, once).
    """

    def load(path: Path) -> ctypes.CDLL:
        library = ctypes.CDLL(str(path))
        for symbol in symbols:
            getattr(library, symbol)
        return library

    return load_compiled(name, source, load, compiler, what=what)


def _rebuild(
    path: Path, source: str, compiler: str, force: bool, what: str, level: str = "O2"
) -> bool:
    """Compile the entry ``path`` under its lock, with its notes; False when (not
    ``force``) another process has built it meanwhile."""
    folder = path.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with _locked(path.with_name(f".{path.name}.lock"), what):
            if not force and verified(path):
                return False
            damaged = force or path.exists() or digest_path(path).exists()
            for stale in (digest_path(path), path):
                stale.unlink(missing_ok=True)
            size = len(source.encode())
            speed = 6.0 if level == "O0" else 1.0  # -O0 compiles about 6x faster than -O2
            detail = f"{size_text(size)} of C at -{level}, {duration_text(size / speed)}"
            if damaged:
                detail += "; the cached library was damaged or did not load"
            else:
                detail += f"; once per machine, into {folder}"
            with compiling(what, detail):
                _compile(source, compiler, path, level)
            return True
    except OSError as err:
        message = (
            f"the kernel cache folder {folder} cannot be written ({err});"
            f" set ${CACHE_ENV} to a writable folder"
        )
        raise KernelBuildError(message, ("folder", str(folder))) from err


@contextlib.contextmanager
def _locked(lock: Path, what: str) -> Iterator[None]:
    """Hold the flock of the file ``lock`` (waiting up to :data:`LOCK_TIMEOUT` s, with
    a note before and after a wait)."""
    fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
    try:
        started = time.monotonic()
        waited = False
        while not _try_lock(fd):
            if not waited:
                note(f"waiting for another process that compiles {what} (lock {lock})")
                waited = True
            if time.monotonic() >= started + LOCK_TIMEOUT:
                message = f"{what}: another process has held {lock} for {LOCK_TIMEOUT:g} s"
                raise KernelBuildError(message, ("entry", str(lock)))
            time.sleep(_POLL)
        if waited:
            note(f"waited {time.monotonic() - started:.1f} s for {what}")
        yield
    finally:
        os.close(fd)  # releases the lock


def _try_lock(fd: int) -> bool:
    if fcntl is None:
        return True
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    return True


def _compile(source: str, compiler: str, target: Path, level: str = "O2") -> None:
    """Compile ``source`` into ``target``, then write its digest; OpenMP where the
    compiler has it."""
    clean_stale_builds(target.parent)
    with _build_folder(target.parent) as build:
        c_file, library = build / "kernel.c", build / target.name
        c_file.write_text(source)
        errors = ""
        for extra in ((OPENMP_FLAG,), ()):
            command = [compiler, *flags(level), *extra, "-o", str(library), str(c_file), "-lm"]
            done = run_compiler(command, build)
            if done.returncode == 0:
                digest = _sha256(library)
                os.replace(library, target)
                (build / "digest").write_text(f"{digest}  {target.name}\n")
                os.replace(build / "digest", digest_path(target))
                return
            errors = done.stderr.strip()
    if len(errors) > 2000:
        errors = errors[:2000] + " ..."
    raise KernelBuildError(
        f"compiling kernel {target.name} failed: {errors}", ("entry", str(target))
    )


@contextlib.contextmanager
def _build_folder(folder: Path) -> Iterator[Path]:
    """A new folder ``.build-XXXX`` in ``folder``, locked through ``.build-XXXX.lock``
    (made and locked first) until it is removed."""
    while True:
        fd, name = tempfile.mkstemp(dir=folder, prefix=".build-", suffix=".lock")
        if fcntl is not None:
            fcntl.flock(fd, fcntl.LOCK_EX)
        if os.fstat(fd).st_nlink:
            break
        os.close(fd)  # a cleaner removed the new file before it was locked: another one
    lock = Path(name)
    build = lock.with_suffix("")
    try:
        build.mkdir()
        yield build
    finally:
        shutil.rmtree(build, ignore_errors=True)
        lock.unlink(missing_ok=True)
        os.close(fd)


def clean_stale_builds(folder: Path) -> None:
    """Remove the build folders of killed runs from ``folder``; never one in use."""
    now = time.time()
    for entry in folder.glob(".build-*"):
        with contextlib.suppress(OSError):
            if entry.suffix == ".lock":
                _clean_locked(entry)
            elif (
                entry.is_dir()
                and not entry.with_name(entry.name + ".lock").exists()
                and now - entry.stat().st_mtime > UNLOCKED_BUILD_AGE
            ):
                shutil.rmtree(entry, ignore_errors=True)


def _clean_locked(lock: Path) -> None:
    """Remove the build folder of ``lock`` and the lock, if no live build holds it."""
    fd = os.open(lock, os.O_RDWR | os.O_CLOEXEC)
    try:
        if fcntl is None or not _try_lock(fd) or not os.fstat(fd).st_nlink:
            return  # in use, or removed by another cleaner meanwhile
        shutil.rmtree(lock.with_suffix(""), ignore_errors=True)
        lock.unlink(missing_ok=True)
    finally:
        os.close(fd)


def run_compiler(command: list[str], cwd: Path) -> subprocess.CompletedProcess:
    """Run ``command`` in ``cwd``, in a process group that dies with this process.

    The group holds the watchdog (:data:`_WATCHDOG`) and the command; the
    group is killed when this process ends (the watchdog's pipe closes) and
    on any exception here (KeyboardInterrupt included).  Returns the
    completed process (stderr as text).
    """
    if fcntl is None or not sys.executable:  # no process groups: a plain child
        return subprocess.run(command, cwd=cwd, capture_output=True, text=True, errors="replace")
    read_end, write_end = os.pipe()
    try:
        process = subprocess.Popen(
            [sys.executable, "-I", "-S", "-c", _WATCHDOG, str(read_end), *command],
            cwd=cwd,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            errors="replace",
            pass_fds=(read_end,),
            start_new_session=True,
        )
    except BaseException:
        os.close(write_end)
        raise
    finally:
        os.close(read_end)
    try:
        out, err = process.communicate()
    except BaseException:  # an exception or Ctrl-C here: the compiler goes too
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(process.pid, signal.SIGKILL)
        process.wait()
        raise
    finally:
        os.close(write_end)
    return subprocess.CompletedProcess(command, process.returncode, out, err)
