"""What repeated runs of one drive share in a process: results of pure functions of the matrices.

The cases of a sweep run one after the other in each worker, and much of their set-up does not
change between them: the stiffness and mass matrices (the creep enters the damping only), hence
the modes the exact propagator works in and a condensed model's master modes, and for a sweep
over the fault phase alone even the regime matrices and their transition matrices. Each cached
value is a deterministic function of the arrays it is keyed by (a SHA-1 of their bytes, shapes
and dtypes), so a hit gives what recomputing would, bit for bit. `ENABLED = False` (or the block
`disabled()`) recomputes everything, as a run did before; the benchmark's unshared sweep row
uses it.
"""
from __future__ import annotations

import hashlib
import threading
from collections import OrderedDict
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TypeVar

import numpy as np

ENABLED = True
MAX_ENTRIES = 4  # per kind: a sweep's drive has two regime flows; a full-model flow holds some 15 MB
_STORE: dict[str, OrderedDict] = {}
_LOCK = threading.Lock()
T = TypeVar("T")


def digest(*items) -> bytes:
    """A key for arrays and plain values (SHA-1 of bytes, shape and dtype of each array, repr of the rest)."""
    h = hashlib.sha1()
    for x in items:
        if isinstance(x, np.ndarray):
            a = np.ascontiguousarray(x)
            h.update(repr((a.shape, a.dtype.str)).encode())
            h.update(a.reshape(-1).view(np.uint8))  # hashed in place, not copied
        else:
            h.update(repr(x).encode())
        h.update(b"\0")
    return h.digest()


def cached(kind: str, key: bytes, compute: Callable[[], T]) -> T:
    """The value stored under (kind, key), else ``compute()`` stored (at most MAX_ENTRIES per kind)."""
    if not ENABLED:
        return compute()
    with _LOCK:  # a worker may run cases in threads (Dask with --nthreads > 1)
        store = _STORE.setdefault(kind, OrderedDict())
        if key in store:
            store.move_to_end(key)
            return store[key]
    value = compute()  # outside the lock: two threads may compute the same value, both right
    with _LOCK:
        store[key] = value
        while len(store) > MAX_ENTRIES:
            store.popitem(last=False)
    return value


def lookup(kind: str, key: bytes) -> object | None:
    """The value stored under (kind, key), or None (nothing stored, or the cache off)."""
    if not ENABLED:
        return None
    with _LOCK:
        return _STORE.get(kind, {}).get(key)


def clear() -> None:
    with _LOCK:
        _STORE.clear()


@contextmanager
def disabled() -> Iterator[None]:
    """Recompute everything inside the block (and store nothing)."""
    global ENABLED
    old, ENABLED = ENABLED, False
    try:
        yield
    finally:
        ENABLED = old
