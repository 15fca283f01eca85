"""One bounded, thread-safe cache policy for every built Function, integrator and solver.

Building a CasADi Function, an IDAS integrator or an IPOPT solver costs
milliseconds to seconds and, for a solver, tens of MB; so they are built once
per *structure* (:class:`~tmeasy_sym.model.combined.TireStructure` and the
options that change the symbolic form) and reused.  Every such cache in the
project is made with :func:`cached`:

- least recently used entries are dropped beyond ``maxsize`` (default
  :data:`DEFAULT_SIZE`, 16 structures; the environment variable
  ``TMEASY_CACHE_SIZE`` sets another default when the package is imported);
- lookup and insertion happen under a lock, and each key is built by one
  thread while the others wait for it (no duplicate 30 MB solvers);
- :func:`clear_caches` empties all of them, :func:`cache_info` reports each
  one's size and bound.

Keys are the arguments themselves, so they must be hashable: structures,
frozen option dataclasses, ints, floats, strings and tuples.

Thread safety of the *use* of a cached object is a second matter.  Plain
CasADi Functions may be called from several threads at once; IDAS
integrators and IPOPT solvers may not (one shared integrator called from 4
threads fails or crashes the process).  Hold :func:`call_lock` of such an
object while calling it::

    with call_lock(integrator):
        out = integrator(x0=x0, p=p)
"""

from __future__ import annotations

import functools
import os
import threading
import weakref
from collections import OrderedDict
from collections.abc import Callable, Hashable
from dataclasses import dataclass
from typing import Any

from .errors import ParameterError


def _default_size() -> int:
    raw = os.environ.get("TMEASY_CACHE_SIZE")
    if raw is None:
        return 16
    try:
        size = int(raw)
    except ValueError:
        raise ParameterError("TMEASY_CACHE_SIZE", raw, "must be a positive integer") from None
    if size < 1:
        raise ParameterError("TMEASY_CACHE_SIZE", raw, "must be a positive integer")
    return size


#: Entries per cache unless a cache says otherwise (``TMEASY_CACHE_SIZE`` or 16).
DEFAULT_SIZE = _default_size()


@dataclass(frozen=True, slots=True, kw_only=True)
class CacheInfo:
    """State of one cache.

    Attributes
    ----------
    name : str
        ``module.function`` of the cached builder.
    size, maxsize : int
        Entries held and the bound.
    hits, misses : int
        Lookups answered from the cache and builds, since the last clear.
    """

    name: str
    size: int
    maxsize: int
    hits: int
    misses: int


class BoundedCache:
    """A least-recently-used cache of the results of ``build`` (see :func:`cached`)."""

    def __init__(
        self, build: Callable[..., Any] | None, maxsize: int, name: str | None = None
    ) -> None:
        if not (isinstance(maxsize, int) and maxsize >= 1):
            raise ParameterError("maxsize", maxsize, "must be an integer >= 1")
        self.build = build
        self.maxsize = maxsize
        self.name = name or f"{build.__module__}.{build.__qualname__}"
        self._data: OrderedDict[Hashable, Any] = OrderedDict()
        self._lock = threading.Lock()
        self._building: dict[Hashable, threading.Lock] = {}
        self._hits = self._misses = 0
        if build is not None:
            functools.update_wrapper(self, build)

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        key = (args, tuple(sorted(kwargs.items()))) if kwargs else args
        return self.get(key, lambda: self.build(*args, **kwargs))

    def __len__(self) -> int:
        with self._lock:
            return len(self._data)

    def __contains__(self, key: Hashable) -> bool:
        with self._lock:
            return key in self._data

    def __getitem__(self, key: Hashable) -> Any:
        found, value = self._lookup(key)
        if not found:
            raise KeyError(key)
        return value

    def __setitem__(self, key: Hashable, value: Any) -> None:
        with self._lock:
            self._misses += 1
            self._insert(key, value)

    def _insert(self, key: Hashable, value: Any) -> None:
        self._data[key] = value
        self._data.move_to_end(key)
        while len(self._data) > self.maxsize:
            self._data.popitem(last=False)

    def get(self, key: Hashable, build: Callable[[], Any]) -> Any:
        """The entry of ``key``, made with ``build()`` if it is not held."""
        found, value = self._lookup(key)
        if found:
            return value
        with self._lock:
            key_lock = self._building.setdefault(key, threading.Lock())
        with key_lock:  # one thread builds a key; the others wait and then find it
            found, value = self._lookup(key, count=False)
            if found:
                return value
            try:
                value = build()
            except BaseException:
                with self._lock:
                    self._building.pop(key, None)
                raise
            with self._lock:  # insert before the key lock goes: no second build meanwhile
                self._misses += 1
                self._insert(key, value)
                self._building.pop(key, None)
        return value

    def _lookup(self, key: Hashable, count: bool = True) -> tuple[bool, Any]:
        with self._lock:
            if key in self._data:
                self._data.move_to_end(key)
                if count:
                    self._hits += 1
                return True, self._data[key]
        return False, None

    def clear(self) -> None:
        """Drop every entry and reset the counters."""
        with self._lock:
            self._data.clear()
            self._hits = self._misses = 0

    def info(self) -> CacheInfo:
        """Size, bound and counters of this cache."""
        with self._lock:
            return CacheInfo(
                name=self.name,
                size=len(self._data),
                maxsize=self.maxsize,
                hits=self._hits,
                misses=self._misses,
            )


_REGISTRY: list[BoundedCache] = []
_REGISTRY_LOCK = threading.Lock()


def cached(maxsize: int | None = None) -> Callable[[Callable[..., Any]], BoundedCache]:
    """Decorator: cache a builder's results by its (hashable) arguments, LRU-bounded.

    Parameters
    ----------
    maxsize : int, optional
        Entries kept (default :data:`DEFAULT_SIZE`).

    Returns
    -------
    A decorator giving a :class:`BoundedCache`, registered for
    :func:`clear_caches` and :func:`cache_info`.
    """

    def decorate(build: Callable[..., Any]) -> BoundedCache:
        cache = BoundedCache(build, DEFAULT_SIZE if maxsize is None else maxsize)
        with _REGISTRY_LOCK:
            _REGISTRY.append(cache)
        return cache

    return decorate


def keyed_cache(name: str, maxsize: int | None = None) -> BoundedCache:
    """A registered cache filled explicitly: ``cache.get(key, build)``.

    It also reads like a dict (``key in cache``, ``cache[key]``,
    ``cache[key] = value``), so a hand-kept dictionary becomes bounded by
    changing one line; :meth:`BoundedCache.get` builds each key only once.

    For builders whose arguments are not all part of the key (the key is the
    structure, the builder needs the full parameters).
    """
    cache = BoundedCache(None, DEFAULT_SIZE if maxsize is None else maxsize, name)
    with _REGISTRY_LOCK:
        _REGISTRY.append(cache)
    return cache


def clear_caches() -> None:
    """Empty every cache made with :func:`cached` (Functions, integrators, solvers)."""
    with _REGISTRY_LOCK:
        caches = list(_REGISTRY)
    for cache in caches:
        cache.clear()


def cache_info() -> list[CacheInfo]:
    """Size, bound and counters of every registered cache."""
    with _REGISTRY_LOCK:
        caches = list(_REGISTRY)
    return [cache.info() for cache in caches]


_CALL_LOCKS: weakref.WeakKeyDictionary[Any, threading.RLock] = weakref.WeakKeyDictionary()
_CALL_LOCKS_LOCK = threading.Lock()


def call_lock(obj: Any) -> threading.RLock:
    """The lock to hold while calling ``obj`` (an integrator or solver) from any thread.

    One re-entrant lock per object, kept as long as the object lives, whether
    or not a cache still holds it.  ``obj`` must support weak references (CasADi
    Functions do).
    """
    with _CALL_LOCKS_LOCK:
        lock = _CALL_LOCKS.get(obj)
        if lock is None:
            lock = _CALL_LOCKS[obj] = threading.RLock()
        return lock
