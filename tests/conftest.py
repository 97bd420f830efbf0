"""Fixtures shared by every test folder: one Ray of 2 CPUs for the tests marked cluster."""

from __future__ import annotations

from collections.abc import Iterator
from types import ModuleType

import pytest


@pytest.fixture(scope="session")
def local_ray() -> Iterator[ModuleType]:
    """A Ray started on this machine once per session (starting one takes seconds), shut down at the end."""
    ray = pytest.importorskip("ray", reason="the cluster tests need Ray: pip install 'vlgrasp[cluster]'")
    ray.init(address="local", num_cpus=2, include_dashboard=False)
    yield ray
    ray.shutdown()
