"""``setnmpc.cache.Cache``: keyed, least-recently-used, owner-checked, counted, thread-safe."""

import threading

import pytest

import setnmpc as sn
from setnmpc.cache import Cache, cache_stats


class _Owner:
    pass


def test_it_builds_once_per_key_and_counts():
    cache: Cache[int] = Cache("test squares", maxsize=4)
    calls = []

    def square(k):
        return lambda: calls.append(k) or k * k

    assert [cache.get_or_build(k, square(k)) for k in (1, 2, 1, 1, 2)] == [1, 4, 1, 1, 4]
    assert calls == [1, 2]
    info = cache.info()
    assert (info.hits, info.misses, info.size, info.maxsize) == (3, 2, 2, 4)
    assert info in cache_stats()          # the only cache of its name
    cache.clear()
    assert (len(cache), cache.hits, cache.misses) == (0, 0, 0)


def test_the_least_recently_used_entry_is_dropped():
    cache: Cache[str] = Cache("test lru", maxsize=2)
    cache.put("a", "A")
    cache.put("b", "B")
    assert cache.get("a") == (True, "A")          # "a" is now the most recent
    cache.put("c", "C")                           # drops "b"
    assert cache.get("b") == (False, None)
    assert cache.get("a") == (True, "A") and cache.get("c") == (True, "C")
    assert len(cache) == 2


def test_an_entry_of_another_owner_is_a_miss():
    cache: Cache[str] = Cache("test owner", maxsize=2)
    first, second = _Owner(), _Owner()
    cache.put(7, "first's", owner=first)
    assert cache.get(7, owner=first) == (True, "first's")
    assert cache.get(7, owner=second) == (False, None)    # same key, not the same object
    assert cache.get_or_build(7, lambda: "second's", owner=second) == "second's"
    assert cache.get(7, owner=first) == (False, None)


def test_none_is_a_value_like_any_other():
    cache: Cache[None] = Cache("test none", maxsize=2)
    calls = []
    for _ in range(3):
        assert cache.get_or_build("k", lambda: calls.append(1)) is None
    assert calls == [1]


def test_threads_share_it_without_losing_counts():
    cache: Cache[int] = Cache("test threads", maxsize=8)
    barrier = threading.Barrier(8)

    def work():
        barrier.wait()
        for i in range(2000):
            cache.get_or_build(i % 16, lambda i=i: i % 16)

    threads = [threading.Thread(target=work) for _ in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert cache.hits + cache.misses == 8 * 2000
    assert len(cache) == 8
    assert all(cache.get(k)[1] in (None, k) for k in range(16))


def test_bad_arguments_raise_typed_errors():
    with pytest.raises(sn.InvalidInputError) as err:
        Cache("x", maxsize=0)
    assert err.value.argument == "maxsize"
    with pytest.raises(sn.InvalidTypeError) as err:
        Cache(3, maxsize=2)
    assert err.value.argument == "name"


def test_the_library_caches_report_their_use():
    from formulations.scenarios import paper_scenario
    sc = paper_scenario()
    for _ in range(2):
        sn.predict(sc.initial_set, sc.model, sc.inputs[0], sc.noise_cov, sc.bias_set)
        sc.model.step_batch(sc.initial_set.center, sc.inputs[0])
    names = {info.name for info in cache_stats() if info.hits}
    assert {"enclosing prediction functions", "model maps per batch size",
            "kernel maps per batch size"} <= names
