"""Running the cases of a study: what to run, where, what to do when something goes wrong.

The study writes ``summary.csv`` (one row per case of the study that has a
result, in the study's order) and, from the stored results only, its report.

**Resume.** A case that is done (see :mod:`sphkit.run.casedir`) is not run
again; a recorded failure (``failed``, ``unstable``, ``stopped``) is kept and
reported, and run again only with ``rerun_failed``. A case recorded for another
configuration (the study was edited) is not replaced silently: the run is refused,
naming the cases and the keys that differ, unless ``replace``. With ``resume``, an
interrupted case continues from its checkpoint; when its checkpoint cannot serve
(another configuration, damaged) the run says so and the case starts afresh.

**Interruption.** ``stop`` (set by the first Ctrl-C, see :func:`graceful_interrupts`)
starts no further case and lets the running ones finish and be recorded; a
:class:`KeyboardInterrupt` (the second Ctrl-C; SIGTERM and SIGHUP at once, as
:class:`~sphkit.contract.errors.Terminated`) aborts: the running cases are killed and
discarded whole (their directories have no status file, so the next run runs them,
from their last checkpoint with ``resume``). A fault of the study itself (a result
that cannot be written, e.g. a full disk; an executor that went away) stops it the
same way, recorded in :attr:`StudyRun.fault`. Whatever the end, the summary of what
finished is written.
"""

from __future__ import annotations

import signal
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from sphkit.contract.errors import ConfigError, Problem, SphkitError, Terminated
from sphkit.contract.output import OutputError
from sphkit.contract.registry import Registry
from sphkit.run.case import record_failure
from sphkit.run.casedir import (
    STATUS_FILE,
    CaseResult,
    case_directory,
    case_state,
    collect_results,
    resume_point,
    write_summary,
)
from sphkit.run.executors import (
    CaseEvent,
    CaseTask,
    Executor,
    ExecutorLost,
    ExecutorSession,
    refuse_while_bootstrapping,
)
from sphkit.run.progress import StudyProgress
from sphkit.run.root import RootLock, check_study_path, study_root
from sphkit.study import Case, Study
from sphkit.study.checks import check_concurrent_memory
from sphkit.study.diagnostics import did_you_mean

__all__ = [
    "CasePlan",
    "ChangedResults",
    "Interrupts",
    "StudyRun",
    "graceful_interrupts",
    "plan_study",
    "run_study",
    "select_cases",
]

#: Seconds the scheduler waits for events before it looks again (and the progress ticks).
POLL_INTERVAL = 0.1
#: At most this many changed cases are named when a run is refused for them.
CHANGED_SHOWN = 10


class ChangedResults(SphkitError):
    """The output root holds results of cases whose configuration has changed since; a run
    would replace them (refused unless ``replace``)."""


@dataclass
class CasePlan:
    """What a study run does with one case.

    ``state`` is ``new`` (never run), ``incomplete`` (a run was killed or
    interrupted, or a result file is missing or unreadable: ``why`` says which),
    ``changed`` (recorded for another configuration: ``why`` names the keys that
    differ), ``complete`` or ``failed`` (recorded for this configuration), or
    ``rerun`` (failed, and run again because of ``rerun_failed``).
    """

    case: Case
    directory: Path
    state: str
    previous: CaseResult | None = None
    why: str = ""

    @property
    def runs(self) -> bool:
        return self.state in ("new", "incomplete", "changed", "rerun")


def plan_study(cases: Sequence[Case], root: Path, rerun_failed: bool = False) -> list[CasePlan]:
    """The plan of a (resumed) run: one :class:`CasePlan` per case, in study order."""
    plans = []
    for case in cases:
        directory = case_directory(root, case.id)
        state, previous, why = case_state(case, directory)
        if state == "failed" and rerun_failed:
            state = "rerun"
        plans.append(CasePlan(case, directory, state, previous, why))
    return plans


@dataclass
class StudyRun:
    """What a call of :func:`run_study` did.

    ``results`` holds every selected case that has a result now (run by this
    call or recorded before), in study order. ``ran``, ``skipped`` (complete
    before), ``skipped_failed`` (failed before, not run again), ``not_started``
    (left when the run was stopped) and ``discarded`` (aborted while running)
    are case ids. ``fault`` says why the study stopped early when it was not the
    user (a result that cannot be written, a lost executor); empty otherwise.
    """

    results: list[CaseResult]
    ran: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    skipped_failed: list[str] = field(default_factory=list)
    not_started: list[str] = field(default_factory=list)
    discarded: list[str] = field(default_factory=list)
    interrupted: bool = False
    #: The signal that stopped the run (``SIGINT``, ``SIGTERM``, ``SIGHUP``), when one did.
    stopped_by: str = ""
    fault: str = ""
    executor: str = ""
    wall_time: float = 0.0

    @property
    def failed(self) -> list[CaseResult]:
        """Cases without the status ``completed`` (``unstable``, ``stopped`` and ``failed``)."""
        return [r for r in self.results if r.status != "completed"]

    def errors(self, strict: bool = False) -> list[CaseResult]:
        """Cases that reached no outcome: ``failed`` (an exception, an I/O error) and ``stopped``
        (a step or wall-time limit); with ``strict``, ``unstable`` ones too."""
        bad = {"failed", "stopped"} | ({"unstable"} if strict else set())
        return [r for r in self.results if r.status in bad]

    @property
    def incomplete(self) -> bool:
        """Whether some selected case has no result (interrupted, or the study stopped on a fault)."""
        return bool(self.interrupted or self.fault or self.discarded or self.not_started)


def select_cases(study: Study, only: Sequence[str] | None) -> list[Case]:
    """The cases of ``study``, or those of the variants in ``only``."""
    cases = study.cases()
    if only:
        unknown = sorted(set(only) - {c.variant for c in cases})
        if unknown:
            hint = did_you_mean(unknown[0], sorted(study.variants)) if len(unknown) == 1 else ""
            raise ConfigError(
                [
                    Problem(
                        f"--only names unknown variant(s) {', '.join(unknown)}{hint}",
                        file=str(study.file) if study.file else None,
                        expected=", ".join(sorted(study.variants)),
                    )
                ]
            )
        cases = [c for c in cases if c.variant in only]
    return cases


def run_study(
    study: Study,
    registry: Registry,
    root: Path | None = None,
    only: Sequence[str] | None = None,
    echo: Callable[[str], None] = print,
    *,
    executor: Executor | None = None,
    rerun_failed: bool = False,
    plugins: Sequence[str] = (),
    stop: threading.Event | None = None,
    progress: StudyProgress | None = None,
    resume: bool = False,
    replace: bool = False,
) -> StudyRun:
    """Run the cases of ``study`` that are not done yet, and write the summary.

    Parameters
    ----------
    study
        A loaded :class:`~sphkit.study.Study`.
    registry
        The components.
    root
        Output root (default: the study's ``outputs.dir``, which must not pass
        through a symbolic link; a root given here may).
    only
        Run only the cases of these variants.
    echo
        Where one-line messages go (when ``progress`` is not live).
    executor
        An :class:`~sphkit.run.executors.Executor` component (default: ``local``).
    rerun_failed
        Run again the cases recorded as failed, unstable or stopped.
    plugins
        Importable plugin modules the worker processes must load (``-p``).
    stop
        Set it (the first Ctrl-C) to start no further case.
    progress
        A :class:`~sphkit.run.progress.StudyProgress`; default: one on stderr, live on a terminal.
    resume
        Continue interrupted cases from their last checkpoint (``run.checkpoint_interval``)
        instead of starting them afresh.
    replace
        Run again the cases recorded for another configuration, replacing their results.

    Raises
    ------
    SphkitError
        When the study cannot run: called while a worker process imports the
        main script, a root that holds someone else's files or is in use by
        another run (:class:`~sphkit.run.root.RootBusy`), results of another
        configuration without ``replace`` (:class:`ChangedResults`), too many
        cases at once for the memory.
    """
    refuse_while_bootstrapping()
    t_start = time.perf_counter()
    if root is None or Path(root) == Path(study.outputs.dir):
        check_study_path(Path(study.outputs.dir))
    root = Path(root if root is not None else study.outputs.dir)
    cases = select_cases(study, only)
    with study_root(root, study.name) as lock:
        plans = plan_study(cases, root, rerun_failed)
        changed = [p for p in plans if p.state == "changed"]
        if changed and not replace:
            raise ChangedResults(_changed_text(changed, root))
        to_run = [p for p in plans if p.runs]
        outcome = StudyRun(results=[])
        outcome.skipped = [p.case.id for p in plans if p.state == "complete"]
        outcome.skipped_failed = [p.case.id for p in plans if p.state == "failed"]
        results = {p.case.id: p.previous for p in plans if p.previous is not None and not p.runs}
        progress = progress or StudyProgress(len(to_run), echo=echo)
        progress.total = len(to_run)
        progress.message(_plan_line(plans, outcome, len(to_run)))
        for plan in plans:
            if plan.state == "changed":
                progress.message(f"{plan.case.id}: its results are replaced (another configuration: {plan.why})")
            elif plan.why:
                progress.message(f"{plan.case.id}: runs again, {plan.why}")
            if plan.runs:
                note = _checkpoint_note(plan, resume)
                if note:
                    progress.message(f"{plan.case.id}: {note}")
        if to_run:
            if executor is None:
                executor = registry.create("executor", "local")
            scheduler = _Scheduler(study, registry, to_run, executor, plugins, progress, stop or threading.Event(), resume)
            scheduler.run(outcome, results, root, lock)
        progress.close()
        outcome.results = [results[p.case.id] for p in plans if p.case.id in results]
        try:
            write_summary(root, [r.summary_row() for r in outcome.results])
        except OutputError as exc:
            outcome.fault = outcome.fault or str(exc)
            echo(f"the summary cannot be written: {exc}")
    outcome.wall_time = time.perf_counter() - t_start
    if outcome.incomplete:
        echo(_stopped_line(outcome))
    return outcome


def _changed_text(changed: list[CasePlan], root: Path) -> str:
    lines = [
        f"{len(changed)} case(s) in {root} were run with another configuration, and running the study now "
        "would replace their results:"
    ]
    for plan in changed[:CHANGED_SHOWN]:
        lines.append(f"  {plan.case.id}: {plan.why}")
    if len(changed) > CHANGED_SHOWN:
        lines.append(f"  ... and {len(changed) - CHANGED_SHOWN} more")
    lines.append(
        "Run it with --replace to replace them, or give it another output directory (--output, or outputs.dir) "
        "to keep both"
    )
    return "\n".join(lines)


def _checkpoint_note(plan: CasePlan, resume: bool) -> str:
    """What becomes of the checkpoint of a case about to run, when it has one."""
    if plan.state not in ("incomplete", "changed", "rerun"):
        return ""
    usable, why = resume_point(plan.directory, plan.case.to_dict())
    if resume and why:
        return f"--resume ignores its checkpoint: {why}; the case starts afresh"
    if usable and not resume:
        return "starts afresh, and its checkpoint is discarded (--resume would continue from it)"
    return ""


def _plan_line(plans: list[CasePlan], outcome: StudyRun, n_to_run: int) -> str:
    parts = [f"{len(plans)} case(s)"]
    if outcome.skipped:
        parts.append(f"{len(outcome.skipped)} complete (skipped)")
    if outcome.skipped_failed:
        parts.append(f"{len(outcome.skipped_failed)} failed before (skipped; --rerun-failed runs them)")
    parts.append(f"{n_to_run} to run")
    return ", ".join(parts)


def _stopped_line(outcome: StudyRun) -> str:
    if outcome.fault:
        head = f"stopped: {outcome.fault}"
    elif outcome.stopped_by and outcome.stopped_by != "SIGINT":
        head = f"stopped by {outcome.stopped_by}"
    else:
        head = "interrupted"
    return (
        f"{head}: {len(outcome.ran)} case(s) finished and recorded"
        + (f", {len(outcome.discarded)} discarded while running ({', '.join(outcome.discarded)})" if outcome.discarded else "")
        + (f", {len(outcome.not_started)} not started" if outcome.not_started else "")
        + "; run the study again to resume"
    )


class _Scheduler:
    """Feeds the cases to an executor session and keeps the books.

    A case lost while others ran (its worker died: maybe its fault, maybe a
    neighbour's) is a suspect: it runs again alone; lost alone, it is recorded
    as failed.
    """

    def __init__(
        self,
        study: Study,
        registry: Registry,
        plans: list[CasePlan],
        executor: Executor,
        plugins: Sequence[str],
        progress: StudyProgress,
        stop: threading.Event,
        resume: bool,
    ) -> None:
        self.registry = registry
        self.plans = plans
        self.executor = executor
        self.plugins = tuple(plugins)
        self.progress = progress
        self.stop = stop
        self.snapshots = study.outputs.snapshots
        self.resume = resume
        self.t_end = {p.case.id: float(p.case.run.t_end) for p in plans}
        self.finished: deque[CaseEvent] = deque()
        self.running: dict[str, CaseTask] = {}
        self.suspects: deque[CaseTask] = deque()
        self.alone: set[str] = set()

    def emit(self, event: CaseEvent) -> None:
        if event.kind == "started":
            self.progress.case_started(event.case_id, self.t_end.get(event.case_id, 0.0))
        elif event.kind == "progress":
            self.progress.case_progress(event.case_id, event.t, event.steps)
        else:
            self.finished.append(event)

    def run(self, outcome: StudyRun, results: dict[str, CaseResult], root: Path, lock: RootLock | None = None) -> None:
        session = self.executor.open(self.emit, self.plugins, len(self.plans))
        if lock is not None:
            session.hold_root_lock(lock.fd)
        outcome.executor = session.label
        self.progress.message(f"executor: {session.label}")
        queue = deque(
            CaseTask(p.case, p.directory, self.snapshots, self.plugins, session.label, self.resume) for p in self.plans
        )
        try:
            if session.shares_memory:
                check_concurrent_memory([p.case for p in self.plans], session.slots, self.registry)
            self._loop(session, queue, outcome, results)
        except KeyboardInterrupt as exc:
            outcome.interrupted = True
            outcome.stopped_by = exc.name if isinstance(exc, Terminated) else "SIGINT"
            self._abort(session, outcome, results, root)
        except (OutputError, ExecutorLost) as exc:
            outcome.fault = str(exc)
            self.stop.set()
            self._abort(session, outcome, results, root)
        except BaseException:
            session.abort()
            raise
        finally:
            session.close()
        outcome.not_started = [t.case_id for t in (*self.suspects, *queue)]
        if self.stop.is_set() and not outcome.fault:
            outcome.interrupted = True
            outcome.stopped_by = outcome.stopped_by or "SIGINT"

    def _loop(self, session: ExecutorSession, queue: deque[CaseTask], outcome: StudyRun, results: dict[str, CaseResult]) -> None:
        while True:
            if self.suspects and not self.running and not self.stop.is_set():
                task = self.suspects.popleft()
                self.alone.add(task.case_id)
                self._submit(session, task)
            while not self.suspects and queue and len(self.running) < session.slots and not self.stop.is_set():
                self._submit(session, queue.popleft())
            if not self.running:
                return
            session.poll(POLL_INTERVAL)
            if isinstance(self.stop, Interrupts) and self.stop.abort.is_set():
                self.stop.raise_abort()  # the second Ctrl-C (or SIGTERM), if it was swallowed where it landed
            self.progress.tick()
            while self.finished:
                self._handle(self.finished.popleft(), outcome, results)

    def _submit(self, session: ExecutorSession, task: CaseTask) -> None:
        self.running[task.case_id] = task
        session.submit(task)

    def _handle(self, event: CaseEvent, outcome: StudyRun, results: dict[str, CaseResult]) -> None:
        task = self.running.pop(event.case_id, None)
        if task is None:
            return
        if event.kind == "finished" and event.result is not None:
            results[event.case_id] = event.result
            outcome.ran.append(event.case_id)
            self.progress.case_finished(event.result)
        elif event.case_id not in self.alone and not self.stop.is_set():
            self.progress.case_lost(event.case_id, f"{event.reason}; trying it again, alone")
            self.suspects.append(task)
        else:
            res = record_failure(task.case, task.directory, event.reason, self.registry)
            results[event.case_id] = res
            outcome.ran.append(event.case_id)
            self.progress.case_finished(res)

    def _abort(self, session: ExecutorSession, outcome: StudyRun, results: dict[str, CaseResult], root: Path) -> None:
        """Stop the running cases now; keep those that wrote their status just before."""
        try:
            aborted = set(session.abort())
        except Exception:  # noqa: BLE001 - a session that went away cannot be aborted; its cases are discarded
            aborted = set()
        candidates = sorted(aborted | set(self.running))
        self.running.clear()
        directories = {p.case.id: p.directory for p in self.plans}
        recorded = {r.case_id: r for r in collect_results(root) if r.case_id in candidates}
        for case_id in candidates:
            if case_id in recorded and (directories[case_id] / STATUS_FILE).exists():
                results[case_id] = recorded[case_id]
                outcome.ran.append(case_id)
            else:
                outcome.discarded.append(case_id)
        for case_id in outcome.discarded:
            self.progress.message(f"{case_id}: discarded (aborted while running; a resume runs it again)")


class Interrupts(threading.Event):
    """Set by the first Ctrl-C (no new case starts); :attr:`abort` is set by the second, or
    by SIGTERM or SIGHUP (:attr:`signum` says which)."""

    def __init__(self) -> None:
        super().__init__()
        self.abort = threading.Event()
        self.signum = int(signal.SIGINT)

    def raise_abort(self) -> None:
        """Raise what aborts the running cases: :class:`KeyboardInterrupt`, or
        :class:`~sphkit.contract.errors.Terminated` for SIGTERM and SIGHUP."""
        if self.signum == signal.SIGINT:
            raise KeyboardInterrupt
        raise Terminated(self.signum)


#: The signals that stop a study at once, as a second Ctrl-C does (their sender rarely
#: waits: ``timeout`` and CI runners follow with SIGKILL, a closed terminal is gone).
STOP_NOW = (signal.SIGTERM, signal.SIGHUP)


@contextmanager
def graceful_interrupts(stop: Interrupts, notify: Callable[[str], None]) -> Iterator[Interrupts]:
    """While inside, the first SIGINT sets ``stop`` (no new case starts, the running
    ones finish) and the second sets ``stop.abort`` and raises :class:`KeyboardInterrupt`
    (abort); SIGTERM and SIGHUP abort at once (:class:`~sphkit.contract.errors.Terminated`). An
    interrupt that lands where Python cannot raise it (inside a C callback, e.g. of
    numba's compiler) is not printed: the scheduler sees ``stop.abort`` at its next look
    and aborts then; after an abort no exception of a finaliser is printed (objects the
    interrupt left half-built fail in their own way: once in a full suite on a loaded
    machine, an llvmlite object's ``__del__``). Only in the main thread; elsewhere a no-op."""
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return

    def handler(signum: int, frame: object) -> None:
        if not stop.is_set():
            stop.set()
            notify(
                "interrupt: no new case will start; the running case(s) finish and are recorded. "
                "Press Ctrl-C again to abort them (they are then discarded)."
            )
        else:
            stop.abort.set()
            raise KeyboardInterrupt

    def stop_now(signum: int, frame: object) -> None:
        stop.signum = int(signum)
        stop.set()
        stop.abort.set()
        raise Terminated(signum)

    def unraisable(info: sys.UnraisableHookArgs) -> None:
        # once aborting, an object torn down half-built by the interrupt (numba's and
        # llvmlite's, in their finalisers) may fail in its own way too: not printed either
        if not issubclass(info.exc_type, KeyboardInterrupt) and not stop.abort.is_set():
            previous_hook(info)

    previous = {signal.SIGINT: signal.signal(signal.SIGINT, handler)}
    for signum in STOP_NOW:
        previous[signum] = signal.signal(signum, stop_now)
    previous_hook, sys.unraisablehook = sys.unraisablehook, unraisable
    try:
        yield stop
    finally:
        for signum, action in previous.items():
            signal.signal(signum, signal.SIG_DFL if action is None else action)
        if not stop.abort.is_set():  # aborting: finalisers still run until the process exits
            sys.unraisablehook = previous_hook
