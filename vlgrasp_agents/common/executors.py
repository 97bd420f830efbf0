"""Where independent jobs run: a local process pool or a Ray cluster, behind one submit-and-collect interface.

Why one interface: the Table I episodes (and its trainings) are the same jobs wherever they run, so the
caller keeps its caching, progress bar and result order, and only the executor changes. A job is
``fn(item)``; ``initializer(*initargs)`` runs once in every worker process before its first job (the
:class:`concurrent.futures.ProcessPoolExecutor` contract), which is where a worker builds its own env and
policy, so neither is ever pickled across. :meth:`Executor.run` yields ``(index, result)`` as each job
finishes. Ray is optional (``pip install 'vlgrasp[cluster]'``); connecting to a cluster is bounded by a
timeout and fails with an error that names the address.
"""

from __future__ import annotations

import hashlib
import socket
import threading
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from types import ModuleType, TracebackType
from typing import Any, TypeVar

from vlgrasp_agents.common.processes import SINGLE_THREAD_ENV, single_threaded_children, spawn_context

T = TypeVar("T")
R = TypeVar("R")

#: The pip command that brings Ray in (the ``cluster`` extra of this distribution).
CLUSTER_EXTRA = "pip install 'vlgrasp[cluster]'"
#: Seconds to wait for a Ray cluster to accept the connection (TCP first, then ``ray.init`` itself).
CONNECT_TIMEOUT_S = 60.0
EXECUTORS = ("local", "ray")


def _check_count(name: str, value: object) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ValueError(f"{name} must be an integer >= 1, got {value!r}")


class MissingExtraError(ImportError):
    """An optional dependency is not installed; the message gives the pip command that installs it."""


class ConnectError(RuntimeError):
    """A Ray cluster could not be reached at the given address within the timeout."""


@dataclass(frozen=True)
class Batch:
    """The jobs of one :meth:`Executor.run` call: ``fn(item)`` for each item, after ``initializer(*initargs)``
    once per worker process; each job occupies ``cpus_per_job`` CPUs."""

    fn: Callable[[Any], Any]
    items: Sequence[Any]
    initializer: Callable[..., None] | None
    initargs: tuple[Any, ...]
    cpus_per_job: int


class Executor:
    """Runs ``fn(item)`` for every item somewhere and yields ``(index, result)`` as each job finishes.

    Use as a context manager (``start`` on enter, ``close`` on exit); ``run`` starts it if needed.
    Subclasses implement :meth:`_run`.
    """

    name = "executor"

    def start(self) -> None:
        """Acquire what the jobs need (nothing by default); errors here come before any job runs."""

    def close(self) -> None:
        """Release what ``start`` acquired."""

    @property
    def slots(self) -> int:
        """How many one-CPU jobs run at once (recorded beside the wall times)."""
        raise NotImplementedError

    def run(
        self,
        fn: Callable[[T], R],
        items: Sequence[T],
        initializer: Callable[..., None] | None = None,
        initargs: tuple[Any, ...] = (),
        cpus_per_job: int = 1,
    ) -> Iterator[tuple[int, R]]:
        """Yield ``(index into items, fn(item))`` in the order the jobs finish; ``cpus_per_job`` is what one
        job occupies (a training runs a learner and an actor process)."""
        if not items:
            return
        self.start()
        yield from self._run(Batch(fn, items, initializer, initargs, cpus_per_job))

    def _run(self, batch: Batch) -> Iterator[tuple[int, Any]]:
        raise NotImplementedError

    def __enter__(self) -> Executor:
        self.start()
        return self

    def __exit__(
        self, kind: type[BaseException] | None, error: BaseException | None, trace: TracebackType | None
    ) -> None:
        self.close()


class LocalExecutor(Executor):
    """``workers`` spawned processes with one thread per native pool; ``workers=1`` runs every job here,
    one after another, in this process."""

    name = "local"

    def __init__(self, workers: int = 1) -> None:
        _check_count("workers", workers)
        self.workers = workers

    @property
    def slots(self) -> int:
        return self.workers

    def _run(self, batch: Batch) -> Iterator[tuple[int, Any]]:
        if self.workers == 1:
            if batch.initializer is not None:
                batch.initializer(*batch.initargs)
            for index, item in enumerate(batch.items):
                yield index, batch.fn(item)
            return
        from concurrent.futures import ProcessPoolExecutor, as_completed

        with single_threaded_children():
            pool = ProcessPoolExecutor(
                min(self.workers, len(batch.items)),
                mp_context=spawn_context(),
                initializer=batch.initializer,
                initargs=batch.initargs,
            )
        try:
            futures = {pool.submit(batch.fn, item): index for index, item in enumerate(batch.items)}
            for future in as_completed(futures):
                yield futures[future], future.result()
        finally:
            pool.shutdown(wait=True, cancel_futures=True)


def import_ray() -> ModuleType:
    """The ``ray`` module, or :class:`MissingExtraError` saying how to install it."""
    try:
        import ray
    except ImportError as error:
        raise MissingExtraError(
            f"the ray executor needs Ray, which is not installed ({error}); {CLUSTER_EXTRA} "
            "(from a checkout: pip install '.[cluster]'), or use the local executor"
        ) from error
    return ray


def probe_address(address: str, timeout_s: float = 10.0) -> None:
    """Check that something accepts TCP connections at a Ray ``host:port`` (or ``ray://host:port``) address
    within ``timeout_s``, so a wrong address fails at once instead of in Ray's own long retries."""
    host, _, port = address.removeprefix("ray://").rpartition(":")
    host = host.strip("[]")
    if not host or not port.isdigit():
        raise ConnectError(
            f"Ray address {address!r} is not HOST:PORT (or ray://HOST:PORT, or 'auto'); give the address "
            "that `ray start --head` printed on the head node, e.g. --address 10.0.0.5:6379"
        )
    try:
        with socket.create_connection((host, int(port)), timeout=timeout_s):
            pass
    except OSError as error:
        raise ConnectError(
            f"no Ray cluster reachable at {address!r} ({error}); start one there with "
            f"`ray start --head --port={port}`, check the address with `ray status` on the head node, "
            "or leave --address out to run Ray on this machine"
        ) from error


class RayExecutor(Executor):
    """Every job a Ray task. With ``address``, connect to that cluster (bounded by ``connect_timeout_s``);
    without, start Ray on this machine with ``num_cpus`` CPUs (all of them when None). An already
    initialised Ray (``ray.init`` by the caller) is used as it is and left running."""

    name = "ray"

    def __init__(
        self,
        address: str | None = None,
        num_cpus: int | None = None,
        connect_timeout_s: float = CONNECT_TIMEOUT_S,
    ) -> None:
        if num_cpus is not None:
            _check_count("num_cpus", num_cpus)
        self.address = address
        self.num_cpus = num_cpus
        self.connect_timeout_s = connect_timeout_s
        self._ray: ModuleType | None = None
        self._owned = False

    def start(self) -> None:
        if self._ray is not None:
            return
        ray = import_ray()
        if not ray.is_initialized():
            if self.address is None:
                # "local": a Ray of our own on this machine, even where RAY_ADDRESS names another one
                ray.init(address="local", num_cpus=self.num_cpus, include_dashboard=False)
            else:
                self._connect(ray)
            self._owned = True
        self._ray = ray

    def _connect(self, ray: ModuleType) -> None:
        """``ray.init(address=...)`` in a daemon thread: Ray retries an unreachable cluster for minutes."""
        assert self.address is not None
        if self.address != "auto":
            probe_address(self.address, min(10.0, self.connect_timeout_s))
        outcome: list[BaseException | None] = []

        def connect() -> None:
            try:
                ray.init(address=self.address)
                outcome.append(None)
            except BaseException as error:  # handed to the caller's thread below
                outcome.append(error)

        thread = threading.Thread(target=connect, name="ray-connect", daemon=True)
        thread.start()
        thread.join(self.connect_timeout_s)
        if not outcome:
            raise ConnectError(
                f"Ray did not connect to {self.address!r} within {self.connect_timeout_s:g} s; check that "
                "it is the head node's GCS address (`ray status` there) and that this machine runs the same "
                "Ray and Python versions as the cluster"
            )
        if outcome[0] is not None:
            raise ConnectError(
                f"Ray could not connect to {self.address!r}: {outcome[0]}; check the address with "
                "`ray status` on the head node, or leave --address out to run Ray on this machine"
            ) from outcome[0]

    def close(self) -> None:
        if self._ray is not None and self._owned:
            self._ray.shutdown()
        self._ray, self._owned = None, False

    @property
    def slots(self) -> int:
        self.start()
        assert self._ray is not None
        return int(self._ray.cluster_resources().get("CPU", 1))

    def _run(self, batch: Batch) -> Iterator[tuple[int, Any]]:
        ray = self._ray
        assert ray is not None
        setup = (batch.initializer, batch.initargs)
        key = hashlib.sha256(ray.cloudpickle.dumps(setup)).hexdigest()
        # Ray's default retries stay: a job lost with its worker runs again, with the same seed
        options: dict[str, Any] = {"num_cpus": batch.cpus_per_job}
        if batch.cpus_per_job == 1:  # what the local pool's children get: one thread per native pool
            options["runtime_env"] = {"env_vars": dict.fromkeys(SINGLE_THREAD_ENV, "1")}
        task = ray.remote(_in_ray_worker).options(**options)
        setup_ref, fn_ref = ray.put(setup), ray.put(batch.fn)
        pending = {task.remote(key, setup_ref, fn_ref, item): index for index, item in enumerate(batch.items)}
        try:
            while pending:
                done, _ = ray.wait(list(pending), num_returns=1)
                for ref in done:
                    yield pending.pop(ref), ray.get(ref)
        finally:
            for ref in pending:
                ray.cancel(ref)


#: What this Ray worker process last ran ``initializer`` for (a worker runs many tasks, like a pool child).
_RAY_WORKER: dict[str, str] = {}


def _in_ray_worker(
    key: str, setup: tuple[Callable[..., None] | None, tuple[Any, ...]], fn: Callable[[Any], Any], item: Any
) -> Any:
    initializer, initargs = setup
    if initializer is not None and _RAY_WORKER.get("setup") != key:
        initializer(*initargs)
        _RAY_WORKER["setup"] = key
    return fn(item)


def make_executor(
    kind: str, workers: int = 1, address: str | None = None, connect_timeout_s: float = CONNECT_TIMEOUT_S
) -> Executor:
    """``"local"``: a pool of ``workers`` processes; ``"ray"``: Ray at ``address``, or a Ray of ``workers``
    CPUs on this machine when no address is given."""
    if kind == "local":
        if address is not None:
            raise ValueError(f"address {address!r} is for the ray executor; use executor 'ray' with it")
        return LocalExecutor(workers)
    if kind == "ray":
        return RayExecutor(address, None if address is not None else workers, connect_timeout_s)
    raise ValueError(f"executor {kind!r} is not one of {', '.join(EXECUTORS)}")
