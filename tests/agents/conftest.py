"""Fixtures shared by the agent tests."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
import torch as th


@pytest.fixture(autouse=True)
def _one_torch_thread() -> Iterator[None]:
    """Small models on a shared 2-core machine: a second intra-op thread only spin-waits (about 9x slower)."""
    previous = th.get_num_threads()
    th.set_num_threads(1)
    yield
    th.set_num_threads(previous)
