"""Running one case into its directory (see :mod:`sphkit.run.casedir` for what it writes)."""

from __future__ import annotations

import datetime as _dt
import platform
import sys
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from sphkit.contract.components import Metric
from sphkit.contract.errors import SphkitError
from sphkit.contract.output import MACHINE_FAULTS, OutputError, atomic_write_text, write_csv, write_json, write_pvd, write_vtu
from sphkit.contract.registry import Registry
from sphkit.run.casedir import (
    CHECKPOINT_FILE,
    PROVENANCE_FILE,
    STATUS_FILE,
    CaseResult,
    prepare_case_directory,
    resume_point,
    write_status,
)
from sphkit.run.provenance import config_hash, provenance
from sphkit.contract.scene import StateView
from sphkit.engine.simulation import Checkpointing, RunOutcome, Simulation, Watchdog
from sphkit.study import Case, dump_yaml, instantiate
from sphkit.study.axes import sweep_axes
from sphkit.study.specs import scheme_parts
from sphkit.numerics.timestep import TimestepControl

__all__ = ["build_simulation", "record_failure", "run_case"]


def build_simulation(case: Case, registry: Registry) -> Simulation:
    """Instantiate every component of a case and assemble its simulation."""
    s = case.scheme
    setup = instantiate(registry, "scene", case.scene).build()
    parts = scheme_parts(registry, s)
    integrator = instantiate(registry, "integrator", s.integrator)
    metric_specs = list(case.metrics) or list(setup.default_metrics)
    metrics: list[Metric] = [instantiate(registry, "metric", m) for m in metric_specs]
    ts = s.timestep
    control = TimestepControl(
        ts.mode,
        ts.cfl,
        ts.force_factor,
        ts.viscous_factor,
        ts.dt,
        ts.dt_max,
        signal=ts.signal,
        ramp_steps=ts.ramp_steps,
        c0=parts.eos.reference_sound_speed(setup.rho0),
        support=parts.kernel.support,
    )
    w = case.run.watchdog
    watchdog = Watchdog(
        tuple(w.density_band), w.dt_collapse, w.energy_growth, w.noise_growth, w.noise_window, w.noise_stop, w.noise_column
    )
    return Simulation(setup, parts, integrator, s.h_factor, control, metrics, skin=s.neighbours.skin, watchdog=watchdog)


def run_case(
    case: Case,
    registry: Registry,
    directory: Path,
    snapshots: str = "vtu",
    progress: Callable[[float, int], None] | None = None,
    executor: str = "",
    resume: bool = False,
) -> CaseResult:
    """Run one case into ``directory``.

    With ``run.checkpoint_interval`` the case writes ``checkpoint.npz`` as it goes
    (removed once it completes); with ``resume``, an interrupted case whose
    directory holds a readable checkpoint of the same configuration continues
    from it, taking the very steps an uninterrupted run takes (one that cannot serve,
    written for another configuration or truncated by a full disk, is noted in the log
    and the case starts afresh: :func:`~sphkit.run.casedir.resume_point`).

    A numerical failure, an invalid combination found at assembly or a crash of
    a component is recorded in the case's status and returned, never raised.
    Raises :class:`~sphkit.contract.output.OutputError` (naming the path) when the machine
    refuses to write (a full disk, a read-only file system: every case after this
    one would fail the same way, so the study stops) or the status itself cannot be
    written, leaving no status file: the next run runs the case again.
    :class:`KeyboardInterrupt` passes through, leaving no status file either.
    """
    directory = Path(directory)
    config = case.to_dict()
    log: list[str] = [f"case {case.id} (variant {case.variant})", f"python {sys.version.split()[0]} on {platform.platform()}"]
    checkpoint_file = directory / CHECKPOINT_FILE
    resumable, why = resume_point(directory, config) if resume else (False, "")
    if why:
        log.append(f"--resume ignores its checkpoint: {why}; the case starts afresh")
    if resumable:
        (directory / STATUS_FILE).unlink(missing_ok=True)
    else:
        prepare_case_directory(directory)
    atomic_write_text(directory / "config.yaml", dump_yaml(config))
    started = _dt.datetime.now(_dt.timezone.utc)
    if executor:
        log.append(f"executor: {executor}")
    result = CaseResult(
        case.id, case.variant, "failed", "", directory, sweep=dict(case.sweep), axes=sweep_axes(case, registry), config_sha256=config_hash(config)
    )
    t0 = time.perf_counter()
    try:
        sim = build_simulation(case, registry)
        result.n_particles = sim.setup.n
        result.h = sim.h
        log.append(f"scene: {sim.setup.summary}; h = {sim.h:.6g} m")
        log.append("pipeline:\n" + sim.pipeline.explain())
        sim.system.evaluate()  # compiles (or loads from the cache) before the clock starts
        result.startup_time = time.perf_counter() - t0
        log.append(f"start-up (assembly, compilation, first evaluation): {result.startup_time:.2f} s")
        run = case.run
        plan = Checkpointing(checkpoint_file, float(run.checkpoint_interval)) if run.checkpoint_interval else None
        if resumable:
            log.append(f"resumed from {checkpoint_file.name}")
            outcome = sim.resume(checkpoint_file, run.max_steps, run.max_wall_time, progress, plan)
        else:
            outcome = sim.run(
                run.t_end, run.output_times, run.series_interval, run.max_steps, run.max_wall_time, progress, plan
            )
    except OutputError as exc:
        if exc.machine_fault:
            raise  # a full disk (a checkpoint): the study stops, the case is left to run again
        result.reason = str(exc)
        log.append(f"failed: {exc}")
        _finish(result, log, case, registry, started, executor)
        return result
    except SphkitError as exc:
        result.reason = str(exc)
        log.append(f"failed: {exc}")
        _finish(result, log, case, registry, started, executor)
        return result
    except OSError as exc:
        if exc.errno in MACHINE_FAULTS:  # written by a component, not through sphkit.contract.output
            raise OutputError(f"case {case.id}: {exc.strerror or exc}" + (f": {exc.filename}" if exc.filename else ""), exc.errno) from None
        result.reason = f"internal error: {type(exc).__name__}: {exc}"
        log.append(traceback.format_exc())
        _finish(result, log, case, registry, started, executor)
        return result
    except (Exception, SystemExit) as exc:  # noqa: BLE001 - a crash of one case (a plugin's exit) must not stop the study
        result.reason = f"internal error: {type(exc).__name__}: {exc}"
        log.append(traceback.format_exc())
        _finish(result, log, case, registry, started, executor)
        return result
    _record_outcome(result, outcome, log)
    try:
        _write_results(result, outcome, sim, directory, snapshots)
    except OutputError as exc:
        if exc.machine_fault:
            raise  # a full disk: the study stops at once; the case has no status, so the next run runs it
        result.status = "failed"  # a result this case cannot write (the machine could): recorded
        result.reason = str(exc)
        log.append(f"failed: {exc}")
    _finish(result, log, case, registry, started, executor)
    if result.status == "completed":
        checkpoint_file.unlink(missing_ok=True)
    return result


def _record_outcome(result: CaseResult, outcome: RunOutcome, log: list[str]) -> None:
    result.status = outcome.status
    result.reason = outcome.reason
    result.steps = outcome.steps
    result.evaluations = outcome.evaluations
    result.wall_time = outcome.wall_time
    result.compile_time = compile_time = outcome.compile_time
    result.t_reached = outcome.t
    log.append(
        f"{outcome.status}{': ' + outcome.reason if outcome.reason else ''} at t = {outcome.t:.6g} s after "
        f"{outcome.steps} steps, {outcome.evaluations} evaluations, {outcome.neighbour_builds} neighbour builds, "
        f"{outcome.wall_time:.2f} s of stepping (and {compile_time:.2f} s of compilation after start-up, not counted)"
    )


def _write_results(result: CaseResult, outcome: RunOutcome, sim: Simulation, directory: Path, snapshots: str) -> None:
    """The series, the metrics at the output times and the snapshots."""
    write_csv(directory / "series.csv", outcome.series)
    outputs = {}
    for t, _view in outcome.snapshots:
        row = next((r for r in reversed(outcome.series) if abs(r["t"] - t) <= 1e-12 * max(t, 1.0)), None)
        if row is not None:
            outputs[f"{t:g}"] = {k: v for k, v in row.items() if isinstance(v, int | float)}
    result.outputs = {k: v for k, v in outputs.items() if k != "0"}
    summary: dict[str, float] = dict(outcome.summary)  # the energy accounting
    for metric in sim.metrics:
        summary.update(metric.summarise(outcome.series, sim.setup))
    result.summary = summary
    write_json(directory / "metrics.json", {"outputs": outputs, "summary": summary})
    if snapshots == "vtu":
        last_good = outcome.last_good if outcome.status != "completed" else None
        _write_snapshots(directory / "snapshots", outcome.snapshots, last_good, sim.h)


def _write_snapshots(folder: Path, snaps: list[tuple[float, StateView]], last_good: StateView | None, h: float) -> None:
    """One ``.vtu`` per output time (and the last good state of a run that failed), with
    the smoothing length ``h`` per particle (what ParaView's SPH interpolators read)."""
    entries = []
    items = list(snaps)
    if last_good is not None and all(abs(t - last_good.t) > 0 for t, _ in snaps):
        items.append((last_good.t, last_good))
    for k, (t, view) in enumerate(sorted(items, key=lambda it: it[0])):
        name = f"particles_{k:04d}.vtu"
        write_vtu(
            folder / name,
            view.x,
            {
                "velocity": view.v,
                "density": view.rho,
                "pressure": view.p,
                "mass": view.m,
                "h": np.full(view.n, h),
                "id": np.arange(view.n, dtype=np.int64),
                **view.fields,
            },
            time=t,
        )
        entries.append((t, name))
    write_pvd(folder / "case.pvd", entries)


def _finish(
    result: CaseResult,
    log: list[str],
    case: Case | None = None,
    registry: Registry | None = None,
    started: _dt.datetime | None = None,
    executor: str = "",
) -> None:
    """Write the log, the provenance and, last, the status."""
    atomic_write_text(result.directory / "log.txt", "\n".join(log) + "\n")
    if case is not None:
        record = provenance(
            case,
            registry,
            wall_time=result.wall_time,
            started=started or _dt.datetime.now(_dt.timezone.utc),
            executor=executor,
            startup_time=result.startup_time,
            compile_time=result.compile_time,
        )
        write_json(result.directory / PROVENANCE_FILE, record)
    write_status(result)


def record_failure(case: Case, directory: Path, reason: str, registry: Registry | None = None) -> CaseResult:
    """Record ``case`` as failed with ``reason`` without running it (e.g. its worker died)."""
    directory = Path(directory)
    prepare_case_directory(directory)
    axes = sweep_axes(case, registry) if registry is not None else {}
    result = CaseResult(case.id, case.variant, "failed", reason, directory, sweep=dict(case.sweep), axes=axes, config_sha256=config_hash(case.to_dict()))
    atomic_write_text(directory / "config.yaml", dump_yaml(case.to_dict()))
    _finish(result, [f"case {case.id} (variant {case.variant})", f"failed: {reason}"])
    return result
