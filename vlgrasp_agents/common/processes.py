"""Child processes that share 2 CPU cores politely: one thread in every native pool, spawn, not fork.

Why: numpy's OpenBLAS and torch's OpenMP start one thread per core in every process, and their idle
threads spin-wait, stealing the core another process needs. The pools read their thread count when the
child imports numpy and torch, so it is set in the environment while the child starts. ``spawn`` because
PyBullet and torch are not fork-safe once initialised.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Iterator
from contextlib import contextmanager
from multiprocessing.context import SpawnContext

#: Thread-count variables of the native thread pools, set to 1 for the children.
SINGLE_THREAD_ENV = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def spawn_context() -> SpawnContext:
    return multiprocessing.get_context("spawn")


@contextmanager
def single_threaded_children() -> Iterator[None]:
    """Within the block, started children read one thread per native pool; the parent's values return."""
    saved = {key: os.environ.get(key) for key in SINGLE_THREAD_ENV}
    os.environ.update(dict.fromkeys(SINGLE_THREAD_ENV, "1"))
    try:
        yield
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
