"""Caches that live exactly as long as the object they are computed from.

A ``WeakKeyDictionary`` keyed by a grid leaks when the cached value holds the grid (a
checker keeps its grid): the value keeps the key alive, so the entry never goes, and
every painted map left its checkers and their native fcl objects behind. Stored in the
key object's own ``__dict__`` instead, the cache and its values form at most a cycle
with the key, which the garbage collector frees together with it.

It lives in ``maps``, the lowest core room, so that the static fields can be kept on
their grid; every other room may import it from there.
"""

from __future__ import annotations

_ATTR = "_owned_cache"


def owned_cache(obj) -> dict:
    """The cache dict that belongs to ``obj`` (created on first use). Writes to the instance
    ``__dict__`` directly, so it works on frozen dataclasses, whose fields stay untouched."""
    cache = obj.__dict__.get(_ATTR)
    if cache is None:
        cache = obj.__dict__.setdefault(_ATTR, {})
    return cache
