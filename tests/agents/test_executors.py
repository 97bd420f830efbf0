"""Executors: the local pool and Ray run the same jobs to the same reports; a missing Ray or a bad cluster
address is a prompt error that says what to do. Tests marked cluster need Ray (``nox -s cluster``)."""

from __future__ import annotations

import functools
import socket
import sys
import threading
import time
import types
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any, TypeVar

import pytest

from vlgrasp_agents.common.executors import (
    CLUSTER_EXTRA,
    ConnectError,
    LocalExecutor,
    MissingExtraError,
    RayExecutor,
    make_executor,
    probe_address,
)
from vlgrasp_agents.evaluation import PolicySpec, evaluate, make_eval_env

T = TypeVar("T")
R = TypeVar("R")


def closed_port() -> int:
    """A loopback port nothing listens on (bound, then released)."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def seen_jobs() -> tuple[Callable[[], Any], PolicySpec, list[Path]]:
    from vlgrasp_env.testcases import list_test_cases

    return (
        functools.partial(make_eval_env, split="seen"),
        PolicySpec("random", seed=3),
        list_test_cases("seen")[:1],
    )


def test_the_ray_executor_without_ray_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` now raises ImportError
    with pytest.raises(MissingExtraError, match=r"pip install 'vlgrasp\[cluster\]'"):
        RayExecutor().start()
    factory, spec, cases = seen_jobs()
    with pytest.raises(MissingExtraError, match=r"vlgrasp\[cluster\]"):
        evaluate(factory, spec, cases, runs=1, progress=False, executor="ray")
    assert "vlgrasp[cluster]" in CLUSTER_EXTRA


def test_an_unreachable_address_fails_at_once_naming_it_and_the_fix() -> None:
    address = f"127.0.0.1:{closed_port()}"
    start = time.perf_counter()
    with pytest.raises(ConnectError, match="no Ray cluster reachable") as error:
        probe_address(address, timeout_s=5.0)
    assert time.perf_counter() - start < 5.0
    assert repr(address) in str(error.value) and "ray start --head" in str(error.value)
    with pytest.raises(ConnectError, match="not HOST:PORT"):
        probe_address("head-node")


def test_a_connection_that_never_completes_is_cut_by_the_timeout(monkeypatch: pytest.MonkeyPatch) -> None:
    release = threading.Event()
    fake = types.ModuleType("ray")
    fake.is_initialized = lambda: False  # type: ignore[attr-defined]
    fake.init = lambda **_: release.wait(10.0)  # type: ignore[attr-defined]  # Ray retrying for minutes
    monkeypatch.setitem(sys.modules, "ray", fake)
    start = time.perf_counter()
    try:
        with pytest.raises(ConnectError, match=r"did not connect to 'auto' within 0\.5 s"):
            RayExecutor(address="auto", connect_timeout_s=0.5).start()
    finally:
        release.set()
    assert time.perf_counter() - start < 5.0


def test_executor_choices_are_checked() -> None:
    with pytest.raises(ValueError, match="'dask' is not one of local, ray"):
        make_executor("dask")
    with pytest.raises(ValueError, match="is for the ray executor"):
        make_executor("local", address="head:6379")
    with pytest.raises(ValueError, match="workers must be an integer >= 1, got 0"):
        make_executor("local", workers=0)
    assert isinstance(make_executor("ray", 2), RayExecutor)


def test_the_local_executor_runs_the_initializer_then_every_job_in_order() -> None:
    calls: list[str] = []
    results = list(LocalExecutor(1).run(str.upper, ["a", "b"], calls.append, ("setup",)))
    assert calls == ["setup"] and results == [(0, "A"), (1, "B")]
    assert list(LocalExecutor(2).run(str.upper, [])) == []


class CountingRay(RayExecutor):
    """Records which jobs reached Ray."""

    def run(
        self, fn: Callable[[T], R], items: Sequence[T], *args: Any, **kwargs: Any
    ) -> Iterator[tuple[int, R]]:
        self.items = list(items)
        yield from super().run(fn, items, *args, **kwargs)


@pytest.mark.cluster
def test_ray_gives_the_local_report_and_skips_cached_episodes(local_ray: Any, tmp_path: Path) -> None:
    factory, spec, cases = seen_jobs()
    local = evaluate(factory, spec, cases, runs=2, progress=False)
    executor = CountingRay()
    on_ray = evaluate(factory, spec, cases, runs=2, progress=False, executor=executor, cache=tmp_path)
    assert on_ray.to_json() == local.to_json()
    assert len(executor.items) == 2 and len(list(tmp_path.glob("*.json"))) == 2
    kept, redo = sorted(tmp_path.glob("*.json"))
    before = kept.stat().st_mtime_ns
    redo.unlink()  # as if killed before the last episode
    again = evaluate(factory, spec, cases, runs=2, progress=False, executor=executor, cache=tmp_path)
    assert again.to_json() == local.to_json()
    assert [job[1] for job in executor.items] == [1] and kept.stat().st_mtime_ns == before
    unknown = PolicySpec("no-such-policy")  # a worker would fail to build it: nothing may run
    cached = evaluate(factory, unknown, cases, runs=2, progress=False, executor=executor, cache=tmp_path)
    assert cached.to_json() == local.to_json()


@pytest.mark.cluster
def test_ray_yields_each_job_as_it_finishes(local_ray: Any) -> None:
    executor = RayExecutor()
    with executor:
        order = [index for index, _ in executor.run(time.sleep, [3.0, 0.0])]
        assert order == [1, 0] and executor.slots == 2
    assert local_ray.is_initialized()  # a Ray the caller started stays up
