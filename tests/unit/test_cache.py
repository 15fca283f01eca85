"""The bounded, thread-safe cache policy (tmeasy_sym.cache)."""

from __future__ import annotations

import threading
import time

import pytest

from tmeasy_sym import cache as cache_module
from tmeasy_sym.cache import (
    DEFAULT_SIZE,
    cache_info,
    cached,
    call_lock,
    clear_caches,
    keyed_cache,
)
from tmeasy_sym.errors import ParameterError


def _counting(maxsize=None):
    calls = []

    @cached(maxsize=maxsize)
    def build(a, b=0):
        calls.append((a, b))
        return object()

    return build, calls


def test_hit_returns_the_same_object_and_builds_once():
    build, calls = _counting()
    first = build(1)
    assert build(1) is first
    assert calls == [(1, 0)]
    assert build(1, b=2) is not first  # keyword options are part of the key
    assert build.info().hits == 1 and build.info().misses == 2


def test_least_recently_used_entry_is_dropped_beyond_maxsize():
    build, calls = _counting(maxsize=2)
    a, _ = build(1), build(2)
    assert build(1) is a  # 1 is now the most recent, 2 the least
    build(3)
    assert len(build) == 2
    assert build(1) is a
    build(2)  # was dropped: built again
    assert calls == [(1, 0), (2, 0), (3, 0), (2, 0)]


def test_default_size_and_registry():
    build, _ = _counting()
    assert build.maxsize == DEFAULT_SIZE == 16  # the documented default (no env var in tests)
    for k in range(DEFAULT_SIZE + 5):
        build(k)
    names = {info.name: info for info in cache_info()}
    info = names[build.name]
    assert (info.size, info.maxsize) == (DEFAULT_SIZE, DEFAULT_SIZE)
    # every former module-level cache of the library is registered
    import ocp.problems.braking.baselines
    import ocp.problems.braking.replay
    import ocp.problems.braking.solve  # noqa: F401
    import tmeasy_sym.road.contact
    import tmeasy_sym.sim.simulation  # noqa: F401

    registered = {info.name for info in cache_info()}
    assert {
        "tmeasy_sym.sim.simulation.car_phase_integrator",
        "tmeasy_sym.road.contact.contact_function",
        "ocp.problems.braking.solve._SOLVERS",
        "ocp.problems.braking.baselines._SLIP_LAWS",
        "ocp.problems.braking.baselines._LOOPS",
        "ocp.problems.braking.replay._INTEGRATORS",
        "ocp.problems.braking.problem._ROLLING",
    } <= registered


def test_clear_caches_empties_every_cache():
    build, calls = _counting()
    keyed = keyed_cache("test.keyed")
    build(1)
    keyed["k"] = 1
    clear_caches()
    assert len(build) == 0 and "k" not in keyed
    build(1)
    assert calls == [(1, 0), (1, 0)]


def test_keyed_cache_builds_each_key_once():
    keyed = keyed_cache("test.keyed_once", maxsize=3)
    made = []
    assert keyed.get("a", lambda: made.append("a") or "A") == "A"
    assert keyed.get("a", lambda: made.append("again") or "B") == "A"
    assert keyed["a"] == "A" and made == ["a"]
    with pytest.raises(KeyError):
        keyed["missing"]


def test_concurrent_misses_build_once():
    calls = []

    @cached(maxsize=4)
    def slow(key):
        calls.append(key)
        time.sleep(0.05)
        return [key]

    results = []
    threads = [threading.Thread(target=lambda: results.append(slow("x"))) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert calls == ["x"]
    assert all(r is results[0] for r in results)


def test_failed_build_is_not_cached():
    attempts = []

    @cached(maxsize=2)
    def flaky(key):
        attempts.append(key)
        if len(attempts) == 1:
            raise RuntimeError("first build fails")
        return key

    with pytest.raises(RuntimeError):
        flaky(1)
    assert flaky(1) == 1 and attempts == [1, 1]


def test_call_lock_is_one_reentrant_lock_per_object():
    class Thing:
        pass

    a, b = Thing(), Thing()
    assert call_lock(a) is call_lock(a)
    assert call_lock(a) is not call_lock(b)
    with call_lock(a), call_lock(a):  # re-entrant: nested use does not deadlock
        pass


def test_bad_sizes_are_refused(monkeypatch):
    with pytest.raises(ParameterError, match="maxsize"):
        cached(maxsize=0)(lambda: None)
    monkeypatch.setenv("TMEASY_CACHE_SIZE", "0")
    with pytest.raises(ParameterError, match="TMEASY_CACHE_SIZE"):
        cache_module._default_size()
    monkeypatch.setenv("TMEASY_CACHE_SIZE", "5")
    assert cache_module._default_size() == 5
