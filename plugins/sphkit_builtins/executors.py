"""Executors: where the cases of a study run.

``local`` runs them on this machine, in a pool of worker processes (one per
core by default); ``dask`` submits each case to a ``dask.distributed`` cluster,
the one at ``address`` or a local one it starts. Both are chosen with
``sphkit study run --executor NAME``.
"""

from __future__ import annotations

import logging
import os
import queue as _queue
import re
import tempfile
import time
import uuid
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from pydantic import Field, field_validator

from sphkit import ParamsModel, Registry, SphkitError, hookimpl
from sphkit.run.executors import (
    CaseEvent,
    CaseTask,
    Emit,
    Executor,
    ExecutorLost,
    ExecutorSession,
    InProcessSession,
    ProcessPoolSession,
    execute,
    pack_case_files,
    threads_per_case,
    throttled,
    unpack_case_files,
    use_threads,
    worker_registry,
)

# -- local --------------------------------------------------------------------------


class LocalParams(ParamsModel):
    workers: int | None = Field(
        None, ge=1, le=4096, description="worker processes (default: one per core, at most one per case)"
    )
    threads: int | None = Field(
        None, ge=1, le=4096, description="numba threads per case (default: cores // workers)"
    )


class LocalExecutor(Executor):
    """Runs the cases on this machine.

    With more than one worker, each case runs in its own process of a pool
    (started with ``spawn``), with ``threads`` numba threads (default
    ``max(1, cores // workers)``); with one worker (or one case) the cases run one
    after another in the calling process, on every core unless ``threads`` says
    otherwise.
    """

    name = "local"
    description = "this machine: a pool of worker processes, one per core by default"
    reference = "Python concurrent.futures.ProcessPoolExecutor"
    Params = LocalParams
    params: LocalParams

    def open(self, emit: Emit, plugins: Sequence[str] = (), n_tasks: int = 1) -> ExecutorSession:
        workers = self.params.workers or os.cpu_count() or 1
        workers = max(1, min(workers, n_tasks))
        if workers == 1:
            return InProcessSession(emit, worker_registry(plugins), self.params.threads)
        return ProcessPoolSession(emit, workers, plugins, self.params.threads)


# -- dask -----------------------------------------------------------------------------


#: ``protocol://host:port`` (host a name, an IPv4 address or a bracketed IPv6 one), or a bare ``host:port``.
_ADDRESS = re.compile(r"^(?:(?:tcp|tls|ucx|ws|wss)://)?(?:[A-Za-z0-9_.-]+|\[[0-9A-Fa-f:.]+\]):(\d{1,5})$")


class DaskParams(ParamsModel):
    address: str | None = Field(
        None, description="scheduler address, e.g. tcp://host:8786 (default: start a local cluster)"
    )
    workers: int | None = Field(
        None, ge=1, le=4096, description="workers of the local cluster started without an address (default: cores)"
    )
    timeout: float = Field(30.0, gt=0, allow_inf_nan=False, description="seconds to wait for the scheduler")
    @field_validator("address")
    @classmethod
    def _scheduler_address(cls, value: str | None) -> str | None:
        if value is None:
            return None
        match = _ADDRESS.match(value.strip())
        if match is None or not 0 < int(match.group(1)) < 65536:
            raise ValueError(
                f"{value!r} is not a scheduler address: expected protocol://host:port with a port from 1 to 65535, "
                "e.g. tcp://127.0.0.1:8786"
            )
        return value.strip()

    shared_filesystem: bool = Field(
        False,
        description="workers write results straight into the output directory (it must be visible to them); "
        "otherwise each case's files are sent back and written here",
    )


def _run_on_dask_worker(task: CaseTask, topic: str, threads_by_host: dict[str, int], shared: bool) -> Any:
    """The function each Dask task runs, in a worker."""
    from distributed import get_worker  # here: dask is an optional dependency, and heavy

    worker = get_worker()
    host = worker.address.rsplit(":", 1)[0]
    use_threads(threads_per_case(threads_by_host.get(host, 1)))
    registry = worker_registry(task.plugins)
    worker.log_event(topic, ("started", task.case_id, 0.0, 0))

    def report(t: float, steps: int) -> None:
        worker.log_event(topic, ("progress", task.case_id, t, steps))

    if shared:
        return execute(task, registry, throttled(report)), None
    with tempfile.TemporaryDirectory(prefix="sphkit-") as tmp:
        local = CaseTask(task.case, Path(tmp) / task.case_id, task.snapshots, task.plugins, task.label)
        result = execute(local, registry, throttled(report))
        return result, pack_case_files(local.directory)


def _silence(prefix: str) -> dict[str, int]:
    """Raise every logger under ``prefix`` to CRITICAL; their levels before, to restore."""
    names = [prefix] + [n for n in logging.root.manager.loggerDict if n.startswith(prefix + ".")]
    before = {}
    for name in names:
        logger = logging.getLogger(name)
        before[name] = logger.level
        logger.setLevel(logging.CRITICAL)
    return before


def _restore(levels: dict[str, int]) -> None:
    for name, level in levels.items():
        logging.getLogger(name).setLevel(level)


class DaskSession(ExecutorSession):
    shares_memory = False

    def __init__(self, emit: Emit, params: DaskParams, plugins: Sequence[str], n_tasks: int) -> None:
        super().__init__(emit)
        try:
            import distributed  # here: dask is an optional dependency, and heavy
        except ImportError:
            raise SphkitError(
                "the dask executor needs dask.distributed, which is not installed: pip install 'sphkit[dask]'"
            ) from None
        self._distributed = distributed
        # sphkit reports what goes wrong (a lost scheduler, a failed task) in its own words
        self._log_levels = _silence("distributed")
        self.cluster = None
        self.plugins = tuple(plugins)
        self.shared = params.shared_filesystem
        try:
            if params.address:
                self.client = distributed.Client(params.address, timeout=params.timeout)
                where = params.address
            else:
                n = max(1, min(params.workers or os.cpu_count() or 1, n_tasks))
                self.cluster = distributed.LocalCluster(
                    n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=logging.ERROR
                )
                self.client = distributed.Client(self.cluster, timeout=params.timeout)
                where = f"a local cluster of {n} workers"
        except (OSError, TimeoutError, ValueError, TypeError) as exc:
            self._close_cluster()
            _restore(self._log_levels)
            raise SphkitError(f"cannot connect to the Dask scheduler at {params.address}: {exc}") from None
        workers = self.client.scheduler_info().get("workers", {})
        threads_by_host: dict[str, int] = {}
        for address, info in workers.items():
            host = address.rsplit(":", 1)[0]
            threads_by_host[host] = threads_by_host.get(host, 0) + int(info.get("nthreads", 1))
        self.threads_by_host = threads_by_host
        self.slots = max(1, sum(threads_by_host.values()))
        self.label = f"dask, {where} ({self.slots} thread{'s' if self.slots != 1 else ''})"
        self.topic = f"sphkit-{uuid.uuid4().hex}"
        self._events: _queue.Queue[Any] = _queue.Queue()
        self.client.subscribe_topic(self.topic, lambda event: self._events.put(event[1]))
        self._futures: dict[Any, CaseTask] = {}

    def submit(self, task: CaseTask) -> None:
        future = self.client.submit(
            _run_on_dask_worker,
            task,
            self.topic,
            self.threads_by_host,
            self.shared,
            key=f"sphkit-{task.case_id}-{uuid.uuid4().hex[:8]}",
            pure=False,
            retries=0,
        )
        self._futures[future] = task

    def _drain(self) -> None:
        self.relay(self._events, self._futures.values())

    def poll(self, timeout: float) -> None:
        if not self._futures:
            time.sleep(min(timeout, 0.01))
            return
        try:
            done, _ = self._distributed.wait(list(self._futures), timeout=timeout, return_when="FIRST_COMPLETED")
        except (self._distributed.TimeoutError, TimeoutError):
            done = set()
        except Exception as exc:  # noqa: BLE001 - the connection to the scheduler failed
            raise self._lost(exc) from None
        self._drain()
        if self.client.status not in ("running", "connecting"):
            raise self._lost(None)
        for future in done:
            task = self._futures.pop(future)
            if future.status == "finished":
                try:
                    result, files = future.result()
                except Exception as exc:  # noqa: BLE001 - finished, but its result is gone with the scheduler
                    raise self._lost(exc) from None
                if files is not None:
                    unpack_case_files(task.directory, files)
                    result.directory = Path(task.directory)
                self.emit(CaseEvent("finished", task.case_id, result=result))
            else:
                try:
                    failure = future.exception()
                except Exception as error:  # noqa: BLE001 - e.g. cancelled
                    failure = error
                if isinstance(failure, SphkitError):
                    raise failure
                if future.status == "cancelled" or self.client.status not in ("running", "connecting"):
                    raise self._lost(failure)
                self.emit(CaseEvent("lost", task.case_id, reason=f"the Dask task failed: {type(failure).__name__}: {failure}"))

    def _lost(self, exc: BaseException | None) -> ExecutorLost:
        why = f" ({type(exc).__name__}: {exc})" if exc is not None and str(exc) else ""
        return ExecutorLost(f"the connection to the Dask scheduler was lost{why}")

    def abort(self) -> list[str]:
        ids = [task.case_id for task in self._futures.values()]
        if self._futures:
            try:
                self.client.cancel(list(self._futures), force=True)
            except Exception:  # noqa: BLE001 - aborting must not fail
                pass
        self._futures.clear()
        return ids

    def _close_cluster(self) -> None:
        if self.cluster is not None:
            try:
                self.cluster.close()
            except Exception:  # noqa: BLE001
                pass
            self.cluster = None

    def close(self) -> None:
        try:
            self.client.close(timeout=5)
        except Exception:  # noqa: BLE001
            pass
        self._close_cluster()
        _restore(self._log_levels)


class DaskExecutor(Executor):
    """Submits each case to a ``dask.distributed`` cluster.

    With ``address`` the cluster must exist (``dask scheduler`` and ``dask worker``
    processes with sphkit and the study's plugins installed); without it a
    ``LocalCluster`` of ``workers`` single-threaded worker processes is started
    and stopped with the study. Each case runs with ``max(1, cores // threads of
    the workers on its host)`` numba threads. Unless ``shared_filesystem`` is set,
    a case is computed in a temporary directory of its worker and its files are
    sent back and written atomically into the study's output directory.
    """

    name = "dask"
    description = "a dask.distributed cluster, the one at --address or a local one"
    reference = "Rocklin (2015), Dask: parallel computation with blocked algorithms and task scheduling, SciPy"
    Params = DaskParams
    params: DaskParams

    def open(self, emit: Emit, plugins: Sequence[str] = (), n_tasks: int = 1) -> ExecutorSession:
        return DaskSession(emit, self.params, plugins, n_tasks)


@hookimpl
def sphkit_register(registry: Registry) -> None:
    registry.add(LocalExecutor)
    registry.add(DaskExecutor)
