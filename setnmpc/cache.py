"""One cache for compiled functions and kernels: keyed, bounded (LRU), thread-safe, counted.

Building a CasADi function, a mapped version of one or a planner's compiled kernel
costs milliseconds to seconds; evaluating it costs microseconds. Every such object
is therefore built once per key and process and kept in a :class:`Cache`::

    _NODES = Cache("prediction nodes", maxsize=32)
    node = _NODES.get_or_build((id(model), m, weight), build, owner=model)

Keys built from ``id(obj)`` pass ``owner=obj``: an entry is a hit only while its
owner is the very same object (a freed object's id may be reused by a new one).
:func:`cache_stats` lists the hits and misses of every named cache, for
benchmarks to print.
"""

from __future__ import annotations

import threading
import weakref
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Generic, NamedTuple, TypeVar

from .errors import InvalidTypeError
from .validation import as_int

__all__ = ["BackgroundCompileWarning", "Cache", "CacheInfo", "cache_stats"]

V = TypeVar("V")

_REGISTRY: weakref.WeakSet[Cache] = weakref.WeakSet()


class BackgroundCompileWarning(UserWarning):
    """A compiled kernel takes a while to build: it builds in the background meanwhile.

    Issued once per process by the planners' kernel cache
    (``solvers.planning._kernel_cache``) when a C compilation outlasts its short
    wait; the plans run on the interpreted kernel (same results, slower) until the
    build is done. ``SETNMPC_COMPILE=0`` or ``kernel="interpreted"`` turns
    compilation off; ``warnings.simplefilter("ignore", BackgroundCompileWarning)``
    silences it.
    """


class CacheInfo(NamedTuple):
    """The counters of one :class:`Cache`."""

    name: str
    """What the cache holds."""
    hits: int
    """Look-ups that found a live entry."""
    misses: int
    """Look-ups that did not (each one built, or will build, the value)."""
    size: int
    """Entries held now."""
    maxsize: int
    """Entries held at most; the least recently used is dropped beyond it."""


class Cache(Generic[V]):
    """A keyed, bounded, thread-safe least-recently-used cache with hit/miss counters.

    Parameters
    ----------
    name : str
        What the cache holds (shown by :func:`cache_stats`).
    maxsize : int
        How many entries it keeps (``≥ 1``); beyond that the least recently used
        entry is dropped.

    Raises
    ------
    TypeError
        If ``name`` is not a str or ``maxsize`` not an integer.
    ValueError
        If ``maxsize < 1``.

    Notes
    -----
    One lock guards the table; :meth:`get_or_build` builds outside it, so a slow
    build does not block look-ups of other keys (two threads missing the same key
    at once may both build; the later one is kept, and both values are valid).
    """

    def __init__(self, name: str, maxsize: int) -> None:
        if not isinstance(name, str):
            raise InvalidTypeError(f"name must be a str, got {type(name).__name__}",
                                   argument="name")
        self.name = name
        self.maxsize = as_int(maxsize, "maxsize", minimum=1)
        self.hits = 0
        self.misses = 0
        self._items: OrderedDict[Hashable, tuple[object, V]] = OrderedDict()
        self._lock = threading.Lock()
        _REGISTRY.add(self)

    def __len__(self) -> int:
        return len(self._items)

    def get(self, key: Hashable, owner: object = None) -> tuple[bool, V | None]:
        """Look ``key`` up: ``(True, value)`` on a hit, ``(False, None)`` on a miss.

        Parameters
        ----------
        key : hashable
            The key.
        owner : object, optional
            The object the key was made from (``id(owner)``); a stored entry of
            another owner is a miss.

        Returns
        -------
        tuple
            ``(hit, value)``.
        """
        with self._lock:
            item = self._items.get(key)
            if item is not None and item[0] is owner:
                self._items.move_to_end(key)
                self.hits += 1
                return True, item[1]
            self.misses += 1
            return False, None

    def put(self, key: Hashable, value: V, owner: object = None) -> None:
        """Store ``value`` under ``key`` (for ``owner``), dropping the oldest beyond ``maxsize``.

        Parameters
        ----------
        key : hashable
            The key.
        value : object
            What to keep.
        owner : object, optional
            As in :meth:`get`.
        """
        with self._lock:
            self._items[key] = (owner, value)
            self._items.move_to_end(key)
            while len(self._items) > self.maxsize:
                self._items.popitem(last=False)

    def get_or_build(self, key: Hashable, build: Callable[[], V], owner: object = None) -> V:
        """The value under ``key``, built by ``build()`` and stored on a miss.

        Parameters
        ----------
        key : hashable
            The key.
        build : callable
            ``build() -> value``, called outside the lock on a miss.
        owner : object, optional
            As in :meth:`get`.

        Returns
        -------
        object
            The cached or newly built value (``None`` is a value like any other).
        """
        hit, value = self.get(key, owner)
        if hit:
            return value  # type: ignore[return-value]  # a hit holds a V
        built = build()
        self.put(key, built, owner)
        return built

    def clear(self) -> None:
        """Drop every entry and reset the counters."""
        with self._lock:
            self._items.clear()
            self.hits = self.misses = 0

    def info(self) -> CacheInfo:
        """The counters now.

        Returns
        -------
        CacheInfo
        """
        with self._lock:
            return CacheInfo(self.name, self.hits, self.misses, len(self._items), self.maxsize)


def cache_stats() -> list[CacheInfo]:
    """The counters of every live :class:`Cache`, summed per name, sorted by name.

    Returns
    -------
    list of CacheInfo
        One entry per name: per-object caches of one kind (the maps of every
        model's compiled function, say) are added up (``hits``, ``misses``,
        ``size``); ``maxsize`` is that of one of them.
    """
    total: dict[str, CacheInfo] = {}
    for info in (c.info() for c in list(_REGISTRY)):
        seen = total.get(info.name)
        total[info.name] = info if seen is None else CacheInfo(
            info.name, seen.hits + info.hits, seen.misses + info.misses,
            seen.size + info.size, info.maxsize)
    return [total[name] for name in sorted(total)]
