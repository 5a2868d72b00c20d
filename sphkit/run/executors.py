"""Running cases somewhere: the executor interface and the local machinery.

An *executor* is a registered component (category ``executor``): the built-ins
``local`` and ``dask`` live in the ``sphkit_builtins`` plugin, and a plugin can
add its own (a batch queue, a cloud service) the same way. :meth:`Executor.open`
returns an :class:`ExecutorSession`, which the study runner drives::

    session = executor.open(emit, plugins=("my_plugin",), n_tasks=24)
    session.submit(task)            # at most session.slots at once
    session.poll(0.2)               # calls emit(CaseEvent(...)) for what happened
    session.abort()                 # stop the running cases now (second Ctrl-C)
    session.close()

The runner owns the scheduling (what to submit, resume, retries, the summary);
a session only runs :class:`CaseTask` objects and reports :class:`CaseEvent`
objects: ``started``, ``progress`` (simulated time), ``finished`` (with the
:class:`~sphkit.run.casedir.CaseResult`) and ``lost`` (the process running the case
died).

This module holds what every executor shares: the task and event types,
:func:`execute` (a task, in whatever process runs it), a per-process registry
cache, and two sessions for the local machine: :class:`InProcessSession` (one
case at a time, in the calling process) and :class:`ProcessPoolSession` (a pool
of worker processes, started with ``spawn`` so that numba's thread pool is
never forked).
"""

from __future__ import annotations

import concurrent.futures as cf
import ctypes
import multiprocessing
import os
import queue as _queue
import signal
import tempfile
import threading
import time
import warnings
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, Literal

import numba

from sphkit.contract.components import Component
from sphkit.contract.errors import ExitCode, SphkitError
from sphkit.contract.registry import Registry, build_registry, import_plugin_modules
from sphkit.run.case import run_case
from sphkit.run.casedir import CaseResult, pack_case_files, unpack_case_files
from sphkit.study import Case

__all__ = [
    "CaseEvent",
    "CaseTask",
    "Emit",
    "Executor",
    "ExecutorLost",
    "ExecutorSession",
    "InProcessSession",
    "InheritedFd",
    "ProcessPoolSession",
    "die_with_parent",
    "execute",
    "pack_case_files",
    "refuse_while_bootstrapping",
    "threads_per_case",
    "throttled",
    "unpack_case_files",
    "use_threads",
    "worker_registry",
]

#: Seconds between two progress reports of one case.
PROGRESS_INTERVAL = 0.25
#: Seconds an abort waits for the killed worker processes to be gone.
ABORT_WAIT = 10.0
#: Set for the worker processes of a pool: the file where a worker that finds itself
#: re-running the user's script (one without a ``__main__`` guard) leaves its message.
BOOT_REPORT_ENV = "SPHKIT_BOOT_REPORT"


def refuse_while_bootstrapping() -> None:
    """Raise :class:`SphkitError` if this process is a worker still importing the main script.

    A worker process is started with ``spawn``: it imports the user's script anew
    (as ``__mp_main__``), and a script that calls :func:`~sphkit.results.api.run_study` at
    its top level, without the guard, would start a study inside every worker.
    The message is also left for the pool's owner (:data:`BOOT_REPORT_ENV`), which
    raises it instead of recording the cases as failed.
    """
    if not getattr(multiprocessing.current_process(), "_inheriting", False):
        return
    message = (
        "a study was started while a worker process was importing your script: the script runs "
        "sphkit.run_study() at its top level, so every worker process would run the study again. "
        'Put the calls under `if __name__ == "__main__":` (see docs/python_api.md)'
    )
    report = os.environ.get(BOOT_REPORT_ENV)
    if report:
        try:
            Path(report).write_text(message, encoding="utf-8")
        except OSError:
            pass
    raise SphkitError(message)


@dataclass(frozen=True)
class CaseTask:
    """One case to run: everything a worker process needs, picklable.

    ``plugins`` are importable module names (given with ``-p``) that the worker
    registers besides the installed entry points; ``label`` describes the
    executor for the case's provenance.
    """

    case: Case
    directory: Path
    snapshots: str = "vtu"
    plugins: tuple[str, ...] = ()
    label: str = ""
    #: Continue an interrupted case from its last checkpoint, if it has one.
    resume: bool = False

    @property
    def case_id(self) -> str:
        return str(self.case.id)


@dataclass(frozen=True)
class CaseEvent:
    """Something that happened to a case (see the module docstring)."""

    kind: Literal["started", "progress", "finished", "lost"]
    case_id: str
    t: float = 0.0
    steps: int = 0
    result: CaseResult | None = None
    reason: str = ""


Emit = Callable[[CaseEvent], None]


class ExecutorLost(SphkitError):
    """The executor can run no more cases (e.g. the Dask scheduler went away).

    The study stops as after an abort: the running cases are discarded (a resume
    runs them), what finished stays recorded and the summary is written.
    """

    exit_code = ExitCode.CASES_FAILED


class ExecutorSession(ABC):
    """A running executor: accepts tasks, reports events.

    Attributes
    ----------
    slots
        How many cases it runs at once; the runner never has more submitted.
    label
        A short description for messages and provenance, e.g. ``"local, 2 processes"``.
    shares_memory
        Whether its cases run on this machine (then the runner checks that the
        cases running at once fit in its memory).
    """

    slots: int = 1
    label: str = ""
    shares_memory: bool = True

    def __init__(self, emit: Emit) -> None:
        self.emit = emit

    @abstractmethod
    def submit(self, task: CaseTask) -> None:
        """Start (or queue) ``task``; returns at once unless the session runs in-process."""

    @abstractmethod
    def poll(self, timeout: float) -> None:
        """Wait up to ``timeout`` seconds and emit the events that happened."""

    @abstractmethod
    def abort(self) -> list[str]:
        """Stop every running case now; return their ids. Nothing of theirs counts as done."""

    def close(self) -> None:
        """Release the workers (after the last case, or after :meth:`abort`)."""

    def hold_root_lock(self, fd: int) -> None:
        """Called before the first :meth:`submit` with the open lock file of the study's root
        (:class:`~sphkit.run.root.RootLock`): a session whose workers are processes of this
        machine lets them inherit it, so that the root stays locked until the last worker is
        gone. Other sessions ignore it."""

    def relay(self, events: Any, running: Any) -> None:
        """Emit every ``(kind, case_id, t, steps)`` waiting in the queue ``events``
        whose case is still among ``running`` (tasks); a closed queue ends it."""
        while True:
            try:
                kind, case_id, t, steps = events.get_nowait()
            except _queue.Empty:
                return
            except (EOFError, OSError):
                return
            if any(task.case_id == case_id for task in running):
                self.emit(CaseEvent(kind, case_id, t, steps))


class Executor(Component):
    """Base of the ``executor`` category: where and how the cases of a study run.

    ``open(emit, plugins, n_tasks)`` returns an :class:`ExecutorSession`;
    ``n_tasks`` is how many cases will be submitted (an executor need not start
    more workers than that).
    """

    category: ClassVar[str] = "executor"

    def open(self, emit: Emit, plugins: Sequence[str] = (), n_tasks: int = 1) -> ExecutorSession:
        raise NotImplementedError


# -- what runs in a worker ---------------------------------------------------------------

_REGISTRIES: dict[tuple[str, ...], Registry] = {}


def worker_registry(plugins: Sequence[str] = ()) -> Registry:
    """The registry of the installed plugins and of the modules ``plugins``, built once per process."""
    key = tuple(plugins)
    if key not in _REGISTRIES:
        modules = import_plugin_modules(key, "the worker")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the calling process has reported them
            _REGISTRIES[key] = build_registry(plugins=modules)
    return _REGISTRIES[key]


def throttled(report: Callable[[float, int], None], interval: float = PROGRESS_INTERVAL) -> Callable[[float, int], None]:
    """``report`` called at most once per ``interval`` seconds."""
    last = [0.0]

    def progress(t: float, steps: int) -> None:
        now = time.monotonic()
        if now - last[0] >= interval:
            last[0] = now
            report(t, steps)

    return progress


def execute(task: CaseTask, registry: Registry, progress: Callable[[float, int], None] | None = None) -> CaseResult:
    """Run ``task`` into its directory and return its :class:`~sphkit.run.casedir.CaseResult`.

    A numerical failure or a crash of the case is a result, not an exception;
    only a result that cannot be written (:class:`~sphkit.contract.output.OutputError`)
    raises.
    """
    return run_case(task.case, registry, task.directory, task.snapshots, progress, executor=task.label, resume=task.resume)


def threads_per_case(workers: int, cores: int | None = None) -> int:
    """numba threads for each of ``workers`` cases running at once: ``max(1, cores // workers)``."""
    cores = cores or os.cpu_count() or 1
    return max(1, cores // max(1, workers))


# -- in-process ---------------------------------------------------------------------------------


class InProcessSession(ExecutorSession):
    """Runs one case at a time in the calling process (``local`` with one worker).

    No start-up cost and the numba code compiled or loaded once serves every
    case. A first Ctrl-C is handled by the caller (the running case finishes);
    a second raises :class:`KeyboardInterrupt` inside the case, whose directory
    then has no status file, so a resume runs it again.
    """

    slots = 1

    def __init__(self, emit: Emit, registry: Any, threads: int | None = None) -> None:
        super().__init__(emit)
        self.registry = registry
        self.threads = threads
        self.label = "local, in this process" + (f" x {threads} thread{'s' if threads != 1 else ''}" if threads else "")
        self._queue: list[CaseTask] = []
        self._running: str | None = None

    def submit(self, task: CaseTask) -> None:
        self._queue.append(task)

    def poll(self, timeout: float) -> None:
        if not self._queue:
            time.sleep(min(timeout, 0.01))
            return
        task = self._queue.pop(0)
        self._running = task.case_id
        self.emit(CaseEvent("started", task.case_id))

        def report(t: float, steps: int) -> None:
            self.emit(CaseEvent("progress", task.case_id, t, steps))

        if self.threads:
            before = numba.get_num_threads()
            use_threads(self.threads)
        try:
            result = execute(task, self.registry, throttled(report, 0.1))
        finally:
            if self.threads:
                numba.set_num_threads(before)
        self._running = None
        self.emit(CaseEvent("finished", task.case_id, result=result))

    def abort(self) -> list[str]:
        ids = [self._running] if self._running else []
        self._running = None
        self._queue.clear()
        return ids


# -- a pool of local processes --------------------------------------------------------------------

_WORKER_STATE: dict[str, Any] = {}
#: Signals a worker ignores: sent to the whole process group (Ctrl-C, ``timeout``, a CI
#: runner, a closed terminal), they are the main process's to act on; it kills the workers.
_PARENTS_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
#: Seconds between two looks of a worker at whether its parent is still there.
PARENT_CHECK_INTERVAL = 1.0


class InheritedFd:
    """A file descriptor handed to a worker process as it is spawned (pickled only then:
    :func:`multiprocessing.reduction.DupFd` passes the descriptor itself to the child)."""

    def __init__(self, fd: int) -> None:
        self.fd = fd

    def __reduce__(self) -> tuple[Any, ...]:
        from multiprocessing import reduction

        return (_adopt_fd, (reduction.DupFd(self.fd),))


def _adopt_fd(duplicate: Any) -> int:
    return int(duplicate.detach())


def die_with_parent(parent: int) -> None:
    """End this process the moment the process ``parent`` ends: on Linux the kernel kills
    it (``PR_SET_PDEATHSIG``); everywhere a thread looks every
    :data:`PARENT_CHECK_INTERVAL` seconds whether it has been handed to another parent."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass  # not Linux: the thread below does it
    if os.getppid() != parent:  # the parent died before this process could ask
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(PARENT_CHECK_INTERVAL)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="sphkit-parent-watch", daemon=True).start()


def _init_pool_worker(
    events: Any, threads: int, plugins: tuple[str, ...], parent: int = 0, lock: int | None = None
) -> None:
    for signum in _PARENTS_SIGNALS:
        signal.signal(signum, signal.SIG_IGN)
    if parent:
        die_with_parent(parent)
    _WORKER_STATE["events"] = events
    _WORKER_STATE["threads"] = threads
    _WORKER_STATE["plugins"] = plugins
    _WORKER_STATE["lock"] = lock  # kept open for the life of the worker: it holds the root's lock


def use_threads(threads: int) -> None:
    """Run this thread's parallel loops on ``threads`` numba threads.

    The thread count is set at run time, not with ``NUMBA_NUM_THREADS`` before numba
    starts: compiled code is then the same in every process (and loaded from the
    same cache), so a case gives the same bits wherever it runs.
    """
    numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))


def _run_in_pool(task: CaseTask) -> Any:
    events = _WORKER_STATE["events"]
    use_threads(_WORKER_STATE["threads"])
    registry = worker_registry(task.plugins)
    events.put(("started", task.case_id, 0.0, 0))

    def report(t: float, steps: int) -> None:
        events.put(("progress", task.case_id, t, steps))

    return execute(task, registry, throttled(report))


@contextmanager
def _born_ignoring_sigint() -> Iterator[None]:
    """Processes started inside ignore SIGINT from their first instruction (an ignored
    signal stays ignored across exec, and Python keeps it so): a Ctrl-C that reaches the
    process group while a worker is still importing cannot kill it. Main thread only."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


class ProcessPoolSession(ExecutorSession):
    """Runs cases in ``workers`` processes of this machine, each with
    :func:`threads_per_case` numba threads.

    A worker that dies (killed, out of memory, a crash in compiled code) breaks
    the pool: every case it was running is reported ``lost`` and the pool is
    started afresh for the next submission.

    The workers leave the signals of the process group (Ctrl-C, SIGTERM, SIGHUP) to
    this process, die with it (:func:`die_with_parent`: killed, it leaves no worker
    running) and hold the lock of the study's root with it (:meth:`hold_root_lock`).
    """

    def __init__(self, emit: Emit, workers: int, plugins: Sequence[str] = (), threads: int | None = None) -> None:
        super().__init__(emit)
        self.slots = max(1, int(workers))
        self.threads = threads or threads_per_case(self.slots)
        self.plugins = tuple(plugins)
        self.label = f"local, {self.slots} processes x {self.threads} thread{'s' if self.threads != 1 else ''}"
        self._context = multiprocessing.get_context("spawn")
        self._events = self._context.Queue()
        self._pool: cf.ProcessPoolExecutor | None = None
        self._futures: dict[cf.Future[Any], CaseTask] = {}
        self._lock: InheritedFd | None = None
        fd, self._boot_report = tempfile.mkstemp(prefix="sphkit-boot-", suffix=".txt")
        os.close(fd)
        self._env_before = os.environ.get(BOOT_REPORT_ENV)
        os.environ[BOOT_REPORT_ENV] = self._boot_report  # inherited by the workers spawned from now on

    def _boot_failure(self) -> None:
        """Raise the message a worker left while importing the main script, if one did."""
        try:
            message = Path(self._boot_report).read_text(encoding="utf-8").strip()
        except OSError:
            return
        if message:
            raise SphkitError(message)

    def hold_root_lock(self, fd: int) -> None:
        self._lock = InheritedFd(fd)

    def _ensure_pool(self) -> cf.ProcessPoolExecutor:
        if self._pool is None:
            self._pool = cf.ProcessPoolExecutor(
                max_workers=self.slots,
                mp_context=self._context,
                initializer=_init_pool_worker,
                initargs=(self._events, self.threads, self.plugins, os.getpid(), self._lock),
            )
        return self._pool

    def submit(self, task: CaseTask) -> None:
        with _born_ignoring_sigint():
            try:
                future = self._ensure_pool().submit(_run_in_pool, task)
            except cf.process.BrokenProcessPool:
                self._discard_pool()
                future = self._ensure_pool().submit(_run_in_pool, task)
        self._futures[future] = task

    def _drain(self) -> None:
        self.relay(self._events, self._futures.values())

    def poll(self, timeout: float) -> None:
        if not self._futures:
            time.sleep(min(timeout, 0.01))
            return
        done, _ = cf.wait(list(self._futures), timeout=timeout, return_when=cf.FIRST_COMPLETED)
        self._drain()
        broken = False
        for future in done:
            task = self._futures.pop(future)
            try:
                result = future.result()
            except cf.process.BrokenProcessPool:
                broken = True
                self._boot_failure()
                self.emit(CaseEvent("lost", task.case_id, reason="its worker process died (killed, out of memory, or a crash in compiled code)"))
            else:
                self.emit(CaseEvent("finished", task.case_id, result=result))
        if broken:
            self._discard_pool()

    def _discard_pool(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = None

    def abort(self) -> list[str]:
        """Kill the workers and wait (up to :data:`ABORT_WAIT` seconds) until they are gone,
        so that nothing of theirs is written after the study has stopped."""
        ids = [task.case_id for task in self._futures.values()]
        if self._pool is not None:
            processes = list(getattr(self._pool, "_processes", {}).values())
            for process in processes:
                try:
                    process.kill()
                except (OSError, AttributeError):
                    pass
            deadline = time.monotonic() + ABORT_WAIT
            for process in processes:
                try:
                    process.join(max(0.0, deadline - time.monotonic()))
                except (OSError, AttributeError, AssertionError):
                    pass
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = None
        self._futures.clear()
        return ids

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        self._events.close()
        self._events.join_thread()
        if self._env_before is None:
            os.environ.pop(BOOT_REPORT_ENV, None)
        else:
            os.environ[BOOT_REPORT_ENV] = self._env_before
        Path(self._boot_report).unlink(missing_ok=True)
