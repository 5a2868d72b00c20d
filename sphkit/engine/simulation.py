"""The time loop of one case: state, neighbours, pipeline, integrator, outputs, watchdog."""

from __future__ import annotations

import io
import json
import math
import time
import zipfile
from collections.abc import Callable, Mapping, Sequence
from contextlib import AbstractContextManager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sphkit.engine.assembly import Buffers, Pipeline, SchemeParts, assemble, gravity_of
from sphkit.contract.components import ForceBoundary, Integrator, Metric, ParticleBoundary
from sphkit.engine.energy import EnergyMeter, EnergyParts, energy_balance
from sphkit.contract.errors import ConfigError, Problem, SphkitError
from sphkit.contract.integrate import System, restore_stepper, stepper_state
from sphkit.contract.cores import CoreShare
from sphkit.contract.jit import jit_seconds, njit, njit_parallel, njit_particles, prange, threads_for_pairs
from sphkit.numerics.neighbours import Box, NeighbourSearch, spatial_order
from sphkit.contract.output import atomic_write_bytes
from sphkit.contract.scene import SceneSetup, StateView
from sphkit.numerics.state import Column
from sphkit.numerics.timestep import TimestepControl


@dataclass(frozen=True)
class Watchdog:
    """Conditions that stop a case as ``unstable``.

    Attributes
    ----------
    density_band
        Allowed ``rho / rho0`` range.
    dt_collapse
        Stop when the adaptive step falls below this fraction of the first step.
    energy_growth
        Stop when the total energy (:mod:`sphkit.engine.energy`) exceeds its initial value by
        more than this fraction of ``|E0|`` (checked at every time-series row and every
        :data:`ENERGY_CHECK_STEPS` steps); ``None`` turns the check off (a scene with
        energy input). ``|E0|`` is taken at least ``1e-9 M c0^2`` (a fluid at rest).
    noise_growth
        Flag a case whose particle noise (the time-series column ``noise_column``, e.g. the
        ``particle_noise`` metric's kinetic-energy fraction) grows by more than this factor
        within ``noise_window * t_end`` of simulated time: an exponential, particle-scale
        instability. (A lattice start has no noise at t = 0 and relaxes with a noise that
        rises about linearly: no early plateau to compare with, so the watch compares the
        noise with itself one window earlier, from ``t = 2 tau``. A noise growing like a power
        ``t^k`` then grows by at most ``2^k``: the default 4 lets a quadratic rise pass and flags
        anything faster.) The flag, the largest growth and the first time past the factor go
        into the run's summary (:func:`noise_watch`); ``None`` turns the watch off. Total
        energy is conserved by such instabilities, so the energy check cannot see them.
    noise_stop
        Stop a flagged case as ``unstable`` instead of only flagging it.
    """

    density_band: tuple[float, float] = (0.2, 5.0)
    dt_collapse: float = 1e-4
    energy_growth: float | None = 0.05
    noise_growth: float | None = 4.0
    noise_window: float = 0.25
    noise_stop: bool = False
    noise_column: str = "noise_fraction"


def noise_watch(series: Sequence[Mapping[str, Any]], t_end: float, watchdog: Watchdog) -> dict[str, float]:
    """The noise watch of a run's time series so far: ``noise_growth``, the largest ratio
    ``n(t) / n(t - tau)`` of the watched column ``n`` over ``tau = noise_window * t_end``
    (``n(t - tau)`` interpolated linearly between rows; for ``t >= 2 tau``, so that the
    noise of a start from rest or from a lattice, zero at t = 0, is not compared with its
    first rise), ``noise_onset``,
    the first time that ratio passed the watchdog's ``noise_growth`` (absent when it did
    not) and ``noise_flagged`` (1 or 0). Empty when the watch is off or the series has no
    such column or not a window of it yet."""
    col, factor = watchdog.noise_column, watchdog.noise_growth
    if factor is None:
        return {}
    rows = [(float(r["t"]), float(r[col])) for r in series if col in r and math.isfinite(float(r[col]))]
    tau = watchdog.noise_window * t_end
    if len(rows) < 2 or rows[-1][0] < 2.0 * tau * (1.0 - 1e-9):
        return {}
    t = np.array([r[0] for r in rows])
    n = np.array([r[1] for r in rows])
    later = t >= 2.0 * tau * (1.0 - 1e-9)
    before = np.interp(t[later] - tau, t, n)
    # a noise that was exactly zero a window earlier and is not now has grown without bound
    ratio = np.where(before > 0.0, n[later] / np.where(before > 0.0, before, 1.0), np.where(n[later] > 0.0, math.inf, 1.0))
    out = {"noise_growth": float(np.max(ratio)), "noise_flagged": 0.0}
    past = np.nonzero(ratio > factor)[0]
    if past.size:
        out.update(noise_onset=float(t[later][past[0]]), noise_flagged=1.0)
    return out


#: The watchdog checks the total energy at least every this many steps.
ENERGY_CHECK_STEPS = 20
#: Fields a view has as attributes; every other column is in ``view.fields``.
VIEW_FIELDS = ("x", "v", "rho", "m", "p")


@dataclass(frozen=True)
class Checkpointing:
    """Write a restart file to ``path`` every ``interval`` of simulated time."""

    path: Path
    interval: float


@dataclass
class _Loop:
    """The state of the time loop besides the particles (saved in checkpoints)."""

    t_end: float
    stops: list[float]
    interval: float
    next_series: float
    next_checkpoint: float = math.inf
    dt_first: float | None = None
    steps: int = 0
    #: Stepping time (wall time less compilation) and compilation time of the run before
    #: this session (a resumed run).
    wall_before: float = 0.0
    compile_before: float = 0.0
    #: Total energy of the initial state.
    E0: float = 0.0
    #: Largest |E - E0| / |E0| seen.
    drift_max: float = 0.0

    def to_json(self) -> dict[str, object]:
        return {k: (None if isinstance(v, float) and math.isinf(v) else v) for k, v in vars(self).items()}

    @classmethod
    def from_json(cls, data: dict[str, object]) -> _Loop:
        loop = cls(**data)  # type: ignore[arg-type]
        if loop.next_checkpoint is None:
            loop.next_checkpoint = math.inf
        return loop


@dataclass
class RunOutcome:
    """How a run ended and what it measured."""

    status: str  # "completed" | "unstable" | "stopped"
    reason: str
    t: float
    steps: int
    evaluations: int
    #: Seconds of stepping: the run's wall time less :attr:`compile_time`.
    wall_time: float
    series: list[dict[str, float]] = field(default_factory=list)
    snapshots: list[tuple[float, StateView]] = field(default_factory=list)
    neighbour_builds: int = 0
    last_good: StateView | None = None
    #: Whole-run numbers of the energy accounting (``E_drift_end``, ``E_drift_max``, ``energy_balance``).
    summary: dict[str, float] = field(default_factory=dict)
    #: Seconds the run spent compiling (or loading compiled code), from its start to its
    #: end: the first run of a scheme in a process compiles what start-up did not (the
    #: integrator's step, the time step, the metrics), a re-run loads it
    #: (:func:`sphkit.contract.jit.jit_seconds`); a resumed run adds its earlier part's.
    compile_time: float = 0.0


class Simulation:
    """One scheme variant on one scene, ready to run.

    Parameters
    ----------
    setup
        The scene's initial particles.
    parts
        The variant's kernel, EOS, formulation, viscosity and corrections.
    integrator
        The time integrator component.
    h_factor
        Smoothing length over particle spacing.
    timestep
        Time-step control.
    metrics
        Diagnostics recorded in the time series.
    skin
        Neighbour-list skin, in units of ``h``.
    """

    def __init__(
        self,
        setup: SceneSetup,
        parts: SchemeParts,
        integrator: Integrator,
        h_factor: float,
        timestep: TimestepControl,
        metrics: Sequence[Metric] = (),
        skin: float = 0.0,
        watchdog: Watchdog | None = None,
    ):
        self.setup = setup
        self.parts = parts
        self.dim = setup.dim
        self.h = float(h_factor) * float(setup.spacing)
        walls = setup.walls
        # initial pressure fields are gauge pressures: the EOS's background pressure is added
        p_b = float(parts.eos.background_pressure(setup.rho0))
        rho_fluid = setup.rho if setup.p_init is None else np.asarray(parts.eos.density(setup.p_init + p_b, setup.rho0), float)
        rho_walls = None
        if walls is not None:
            rho_walls = (
                walls.rho if setup.walls_p is None else np.asarray(parts.eos.density(setup.walls_p + p_b, setup.rho0), float)
            )
        # with PySPH's time-step criterion the formulation's loop measures the pair signal
        self.pipeline: Pipeline = assemble(
            parts, setup.dim, setup.rho0, setup.periods, walls=walls is not None, approach=timestep.uses_pairs
        )
        #: PySPH's pair signal from the last evaluation, when the formulation measured it
        self._approach = math.nan
        self.layout = self.pipeline.layout
        lay = self.layout
        boundary = self.pipeline.boundary
        self.n_fluid = setup.n
        wall_particles = walls is not None and isinstance(boundary, ParticleBoundary)
        n = setup.n + (walls.n if wall_particles else 0)
        P = lay.allocate(n)
        P[: setup.n, lay["x"].slice] = setup.x
        P[: setup.n, lay["v"].slice] = setup.v
        P[: setup.n, lay.offset("rho")] = rho_fluid
        # a pressure-initialised particle keeps the volume m/rho0 the scene gave it
        P[: setup.n, lay.offset("m")] = setup.m if setup.p_init is None else setup.m * rho_fluid / setup.rho0
        if wall_particles:
            P[setup.n :, lay["x"].slice] = walls.x
            P[setup.n :, lay.offset("rho")] = rho_walls
            P[setup.n :, lay.offset("m")] = walls.m if setup.walls_p is None else walls.m * rho_walls / setup.rho0
            P[setup.n :, lay.offset("kind")] = 1.0
            P[setup.n :, lay["v"].slice] = walls.velocity(setup.dim)
            if "vwall" in lay:
                P[setup.n :, lay["vwall"].slice] = walls.velocity(setup.dim)
            if "xwall" in lay:
                P[setup.n :, lay["xwall"].slice] = walls.x
            if "wall_offset" in lay:
                if walls.surface is None:
                    raise ConfigError(
                        [
                            Problem(
                                f"boundary {boundary.name!r} mirrors the fluid across the wall surface, but the scene "
                                "gives no surface points for its walls (Walls.surface)",
                                path=("scheme", "boundaries"),
                                expected="a wall treatment that needs no surface (e.g. generalised_wall with "
                                "velocity: no_slip, or dynamic_boundary), or a scene that gives its wall surface",
                            )
                        ]
                    )
                surface = np.asarray(walls.surface, dtype=np.float64).reshape(walls.n, setup.dim)
                P[setup.n :, lay["wall_offset"].slice] = walls.x - surface
        self.P = P
        self.ids = np.arange(n, dtype=np.int64)
        self.kd = self.pipeline.chain.allocate(n)
        self.fallbacks = np.zeros(n, dtype=np.int32)
        radius = self.pipeline.chain.kernel.support_radius(self.h)
        box = None
        if any(p > 0 for p in setup.periods):
            lower = np.zeros(self.dim)
            upper = np.array(setup.periods[: self.dim], dtype=float)
            box = Box(lower, np.where(upper > 0, upper, 1.0), tuple(bool(p > 0) for p in setup.periods[: self.dim]))
        self.search = NeighbourSearch(radius, skin=float(skin) * self.h, box=box)
        self.markers: np.ndarray | None = None
        self._marker_search: NeighbourSearch | None = None
        self._marker_lists: tuple[np.ndarray, np.ndarray] | None = None
        self._marker_builds = -1
        if walls is not None and isinstance(boundary, ForceBoundary):
            beta = float(setup.spacing) / float(walls.spacing)
            self.markers = np.ascontiguousarray(
                np.column_stack((walls.x, walls.m, np.full(walls.n, beta))), dtype=np.float64
            )
            self._marker_search = NeighbourSearch(boundary.marker_range(self.h), skin=float(skin) * self.h, box=box)
        # rows in spatial (Morton) order, so that neighbours sit close in memory; views
        # and outputs restore the scene's order through ``ids``
        perm = spatial_order(np.ascontiguousarray(P[:, : self.dim]), radius, box)
        self.P[:] = P[perm]
        self.ids = self.ids[perm]
        if lay["p"].evolved:  # the formulation evolves p: it starts at the EOS's of the initial rho
            self.pipeline.initial_eos(self.P)
        self.system = System(P, lay.n_evolved, self.dim, self._evaluate)
        self.stepper = integrator.make_stepper(self.system)
        self.integrator = integrator
        self.timestep = timestep
        self.nu = parts.viscosity.stability_viscosity(setup.rho0)
        self.metrics = list(metrics)
        self.watchdog = watchdog or Watchdog()
        gravity = gravity_of(parts.body_forces, self.dim)[: self.dim]
        x0 = self.setup.x
        x_ref = x0[int(np.argmax(x0 @ gravity))] if np.any(gravity != 0.0) else np.zeros(self.dim)
        self.energy = EnergyMeter(self.pipeline, parts, setup.rho0, self.n_fluid, gravity, x_ref)
        if self.pipeline.initialise is not None:
            self.refresh_pressure()
            self.pipeline.initialise(self.P)
        c0 = float(parts.eos.reference_sound_speed(setup.rho0))
        self._energy_floor = 1e-9 * float(np.sum(P[:, lay.offset("m")])) * c0 * c0
        # compiled here, with the scheme, so that a run starts with everything compiled
        self.initial_energy_balance = self.energy_balance()
        self.energy_parts()
        self._initial_view: StateView | None = None
        self.profile: dict[str, float] = {}

    # -- rate evaluation ------------------------------------------------------------

    def _buffers(self, R: np.ndarray, t: float) -> Buffers:
        x = self.P[:, : self.dim]  # a view: the search copies the positions only to rebuild
        nl = self.search.update(x)
        b = Buffers(self.P, R, nl.offsets, nl.indices, self.kd, self.h, self.fallbacks, t)
        if self.markers is not None:
            b.W = self.markers
            b.marker_offsets, b.marker_indices = self._marker_rows(x)
        return b

    def _marker_rows(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        assert self._marker_search is not None and self.markers is not None
        n = x.shape[0]
        both = np.vstack((x, self.markers[:, : self.dim]))
        nl = self._marker_search.update(both)
        if self._marker_search.builds != self._marker_builds or self._marker_lists is None:
            self._marker_lists = _marker_rows(nl.offsets, nl.indices, n)
            self._marker_builds = self._marker_search.builds
        return self._marker_lists

    def _evaluate(self, R: np.ndarray, t: float) -> None:
        b = self._buffers(R, t)
        with self._threads(int(b.indices.size)):
            self.pipeline.evaluate(b)
        self._approach = b.approach

    def _threads(self, pairs: int | None = None) -> AbstractContextManager[None]:
        """This simulation's loops on one thread below ``sphkit.contract.jit.PARALLEL_FROM_PAIRS`` listed
        pairs, wherever they are called from (a run, a first evaluation, the energy balance, a
        hand step): a small case then compiles and runs only the serial versions."""
        return threads_for_pairs(self._listed_pairs() if pairs is None else pairs)

    def _post_step(self, steps: int) -> None:
        ran = False
        for op in self.pipeline.post_steps:
            if steps % op.every == 0:
                b = self._buffers(self.system.R, self.system.t)
                with self._threads(int(b.indices.size)):
                    op.run(b)
                ran = True
        if ran:
            self.system.state_changed()

    def refresh_pressure(self) -> None:
        """Recompute pressure and sound speed from the current density (the EOS stage only;
        only ``c`` and the walls' ``p`` when the formulation evolves ``p``)."""
        eos_stage = self.pipeline.eos_stage
        assert eos_stage is not None
        eos_stage.run(Buffers(self.P, self.system.R, np.zeros(1, np.int64), np.zeros(0, np.int32), self.kd, self.h, self.fallbacks))

    # -- observation ------------------------------------------------------------------

    def view(self) -> StateView:
        order = np.argsort(self.ids, kind="stable")
        lay = self.layout
        nf = self.n_fluid
        P = self.P

        def part(rows: np.ndarray, initial: StateView | None, walls: StateView | None) -> StateView:
            # each field copied once, straight from P in the scene's order (not P reordered
            # whole first: that copy of every column was an extra particle array at the peak)
            def take(c: Column, vector: bool = False) -> np.ndarray:
                return P[rows, c.slice] if vector or c.width > 1 else P[rows, c.offset]

            extra = {c.name: take(c) for c in lay.columns.values() if c.name not in VIEW_FIELDS}
            return StateView(
                t=self.system.t,
                x=take(lay["x"], vector=True),
                v=take(lay["v"], vector=True),
                rho=take(lay["rho"]),
                m=take(lay["m"]),
                p=take(lay["p"]),
                initial=initial,
                walls=walls,
                fields=extra,
            )

        walls = part(order[nf:], None, None) if P.shape[0] > nf else None
        return part(order[:nf], self._initial_view, walls)

    def measure(self, view: StateView) -> dict[str, float]:
        row: dict[str, float] = {"t": view.t}
        for metric in self.metrics:
            row.update(metric.compute(view, self.setup, view.t))
        return row

    def energy_parts(self) -> EnergyParts:
        """The total energy of the current state and its parts."""
        rows = None
        if self.markers is not None:
            rows = self._marker_rows(np.ascontiguousarray(self.P[:, : self.dim]))
        return self.energy.measure(self.P, self.ids, self.markers, self.h, rows)

    def energy_balance(self) -> float:
        """The relative energy residual of the scheme's inviscid rates on a perturbed copy of
        the current state (:func:`sphkit.engine.energy.energy_balance`)."""
        b = self._buffers(np.zeros_like(self.system.R), self.system.t)
        with self._threads(int(b.indices.size)):
            return energy_balance(self.pipeline, self.parts, b, self.setup.rho0, self.setup.walls is not None, self.setup.periods)

    def _energy_columns(self, loop: _Loop) -> dict[str, float]:
        e = self.energy_parts()
        drift = (e.total - loop.E0) / abs(loop.E0) if loop.E0 != 0.0 else 0.0
        loop.drift_max = max(loop.drift_max, abs(drift))
        return {"E": e.total, "E_kinetic": e.kinetic, "E_internal": e.internal, "E_potential": e.potential, "E_drift": drift}

    def _energy_grew(self, loop: _Loop) -> str:
        """The reason to stop when the total energy grew beyond the watchdog's tolerance, else ''."""
        tol = self.watchdog.energy_growth
        if tol is None:
            return ""
        E = self.energy_parts().total
        # a floor for a fluid (nearly) at rest, whose E0 is round-off: 1e-9 of M c0^2, the
        # kinetic energy of a flow at Mach 4.5e-5
        if E - loop.E0 <= tol * max(abs(loop.E0), self._energy_floor):
            return ""
        return (
            f"total energy grew x{E / loop.E0:.3g} since t = 0 (E - E0 = {(E - loop.E0) / abs(loop.E0):+.3g} |E0|, "
            f"tolerance {tol:g}) at t = {self.system.t:.4g} s"
        )

    # -- the loop ----------------------------------------------------------------------

    def run(
        self,
        t_end: float,
        output_times: Sequence[float] = (),
        series_interval: float | None = None,
        max_steps: int = 10**9,
        max_wall_time: float | None = None,
        progress: Callable[[float, int], None] | None = None,
        checkpoint: Checkpointing | None = None,
    ) -> RunOutcome:
        """Run from ``t = 0`` to ``t_end``, recording the time series every
        ``series_interval`` and snapshots at ``output_times`` (and ``t_end``);
        with ``checkpoint``, write a restart file every ``checkpoint.interval`` of
        simulated time."""
        jit_entry = jit_seconds()  # what the run compiles before its loop (metrics, energy) counts too
        s = self.system
        s.t = 0.0
        s.evaluate()
        self._initial_view = None
        view0 = self.view()
        self._initial_view = view0
        interval = series_interval or t_end / 200.0
        outcome = RunOutcome("completed", "", 0.0, 0, 0, 0.0)
        loop = _Loop(
            t_end=float(t_end),
            stops=sorted({float(t) for t in output_times if 0.0 < t <= t_end} | {float(t_end)}),
            interval=interval,
            next_series=interval,
            next_checkpoint=checkpoint.interval if checkpoint else math.inf,
            E0=self.energy_parts().total,
        )
        row = self.measure(view0)
        row.update(self._energy_columns(loop))
        row.update(step=0, dt=0.0, fallbacks=int(self.fallbacks.sum()), criterion="")
        outcome.series.append(row)
        outcome.snapshots.append((0.0, view0))
        outcome.last_good = view0
        outcome.summary["energy_balance"] = self.initial_energy_balance
        # a reference that is computed once and kept (the drop's ODE solution) is computed
        # now, before the stepping's clock starts: it is start-up, not the scheme's cost
        if self.setup.reference is not None:
            self.setup.reference(float(t_end))
        loop.compile_before = jit_seconds() - jit_entry
        with self._threads(), CoreShare() as cores:
            return self._loop(loop, outcome, max_steps, max_wall_time, progress, checkpoint, cores)

    def resume(
        self,
        path: Path,
        max_steps: int = 10**9,
        max_wall_time: float | None = None,
        progress: Callable[[float, int], None] | None = None,
        checkpoint: Checkpointing | None = None,
    ) -> RunOutcome:
        """Continue a run from the checkpoint at ``path`` written by the same
        configuration; the continuation takes the very same steps as an
        uninterrupted run."""
        jit_entry = jit_seconds()
        loop, outcome = self._load_checkpoint(Path(path))
        loop.compile_before += jit_seconds() - jit_entry
        if checkpoint is not None:
            loop.next_checkpoint = max(loop.next_checkpoint, self.system.t + 1e-300)
        with self._threads(), CoreShare() as cores:
            return self._loop(loop, outcome, max_steps, max_wall_time, progress, checkpoint, cores)

    def _loop(
        self,
        loop: _Loop,
        outcome: RunOutcome,
        max_steps: int,
        max_wall_time: float | None,
        progress: Callable[[float, int], None] | None,
        checkpoint: Checkpointing | None,
        cores: CoreShare,
    ) -> RunOutcome:
        # the run's wall time so far, compilation included; the stepping time is that less the
        # compilation (outcome.compile_time)
        wall0 = time.perf_counter() - loop.wall_before - loop.compile_before
        self._jit0 = jit_seconds() - loop.compile_before
        s = self.system
        band_lo, band_hi = self.watchdog.density_band
        orho = self.layout.offset("rho")
        rho0 = self.setup.rho0
        interval = loop.interval
        while loop.stops:
            target = loop.stops[0]
            # PySPH's criterion: the pair signal of the last evaluation (as PySPH takes it), or a pass
            pairs = self._pair_arrays() if self.timestep.uses_pairs and not math.isfinite(self._approach) else None
            dt, criterion = self.timestep.compute(
                self.P, s.R, self.layout, self.h, self.nu, pairs, loop.steps, approach=self._approach
            )
            if loop.dt_first is None:
                loop.dt_first = dt
            if not (dt > 0.0 and math.isfinite(dt)) or dt < self.watchdog.dt_collapse * loop.dt_first:
                return self._stop(outcome, "unstable", f"time step collapsed to {dt:.3e} s ({criterion})", loop, wall0)
            remaining = target - s.t
            if dt >= remaining * (1.0 - 1e-9):
                dt = remaining
            elif dt > 0.5 * remaining:
                dt = 0.5 * remaining  # avoid a sliver of a step before the output time
            cores.check()  # fewer threads while other processes use the cores
            self.stepper.step(dt)
            loop.steps += 1
            steps = loop.steps
            if self.pipeline.post_steps:
                self._post_step(steps)
            hit = abs(s.t - target) <= 1e-12 * max(1.0, abs(target))
            if hit:
                s.t = target
            finite, rho_min, rho_max = _health(self.P, self.layout.n_evolved, orho)
            if not finite:
                return self._stop(outcome, "unstable", "NaN or Inf in the particle state", loop, wall0)
            if rho_min < band_lo * rho0 or rho_max > band_hi * rho0:
                return self._stop(
                    outcome,
                    "unstable",
                    f"density left the band [{band_lo:g}, {band_hi:g}] rho0: "
                    f"min {rho_min / rho0:.4g}, max {rho_max / rho0:.4g}",
                    loop,
                    wall0,
                )
            if self.setup.bounds is not None:
                outside = _outside(self.P, self.ids, self.n_fluid, self.dim, *self.setup.bounds)
                if outside:
                    where = "passed through a wall or left the domain" if self.setup.walls is not None else "left the domain"
                    return self._stop(outcome, "unstable", f"{outside} fluid particle(s) {where}", loop, wall0)
            if steps % ENERGY_CHECK_STEPS == 0:
                grew = self._energy_grew(loop)
                if grew:
                    return self._stop(outcome, "unstable", grew, loop, wall0)
            if hit or s.t >= loop.next_series - 1e-12 * interval:
                self.refresh_pressure()
                # the state is sound here (checked above): the new view replaces the last good
                # one, which need not be held while it is copied (a particle array less at the peak)
                outcome.last_good = None
                view = self.view()
                row = self.measure(view)
                row.update(self._energy_columns(loop))
                row.update(step=steps, dt=dt, fallbacks=int(self.fallbacks.sum()), criterion=criterion)
                outcome.series.append(row)
                outcome.last_good = view
                loop.next_series = next_multiple(s.t + 1e-12 * interval, interval)
                if hit:
                    outcome.snapshots.append((target, view))
                grew = self._energy_grew(loop)
                if grew:
                    return self._stop(outcome, "unstable", grew, loop, wall0)
                noisy = self._noise_grew(loop, outcome)
                if noisy:
                    return self._stop(outcome, "unstable", noisy, loop, wall0)
            if hit:
                loop.stops.pop(0)
            if progress is not None:
                progress(s.t, steps)
            if checkpoint is not None and loop.stops and s.t >= loop.next_checkpoint:
                loop.next_checkpoint = next_multiple(s.t, checkpoint.interval)
                loop.compile_before = jit_seconds() - self._jit0
                loop.wall_before = time.perf_counter() - wall0 - loop.compile_before
                self._save_checkpoint(checkpoint.path, loop, outcome)
            if steps >= max_steps and loop.stops:
                return self._stop(outcome, "stopped", f"reached max_steps = {max_steps}", loop, wall0)
            if max_wall_time is not None and time.perf_counter() - wall0 > max_wall_time and loop.stops:
                return self._stop(outcome, "stopped", f"reached max_wall_time = {max_wall_time} s", loop, wall0)
        return self._stop(outcome, "completed", "", loop, wall0)

    # -- checkpoints -------------------------------------------------------------------

    def _save_checkpoint(self, path: Path, loop: _Loop, outcome: RunOutcome) -> None:
        """Everything the loop needs to continue, in one ``.npz`` (no pickles), written atomically."""
        arrays: dict[str, np.ndarray] = {"P": self.P, "ids": self.ids, "R": self.system.R}
        st_arrays, st_scalars = stepper_state(self.stepper)
        arrays.update({f"stepper/{k}": v for k, v in st_arrays.items()})
        searches = {"search": self.search}
        if self._marker_search is not None:
            searches["markers"] = self._marker_search
        search_meta = {}
        for label, search in searches.items():
            state = search.state()
            search_meta[label] = {"builds": state.pop("builds"), "calls": state.pop("calls")}
            arrays.update({f"{label}/{k}": v for k, v in state.items()})
        views = [("initial", self._initial_view)] + [(f"snapshot{k}", v) for k, (_, v) in enumerate(outcome.snapshots)]
        if outcome.last_good is not None:
            views.append(("last_good", outcome.last_good))
        for label, view in views:
            if view is None:
                continue
            for fname in VIEW_FIELDS:
                arrays[f"{label}/{fname}"] = getattr(view, fname)
            for fname, values in view.fields.items():
                arrays[f"{label}/fields/{fname}"] = values
            arrays[f"{label}/t"] = np.array(view.t)
        meta = {
            "format": 1,
            "layout": [[c.name, c.offset, c.width] for c in self.layout.columns.values()],
            "n": int(self.P.shape[0]),
            "t": self.system.t,
            "evaluations": self.system.evaluations,
            "rates_current": self.system.rates_current,
            "stepper": type(self.stepper).__name__,
            "stepper_scalars": st_scalars,
            "searches": search_meta,
            "snapshot_times": [t for t, _ in outcome.snapshots],
            "series": outcome.series,
            "summary": outcome.summary,
            "loop": loop.to_json(),
        }
        buf = io.BytesIO()
        np.savez(buf, __meta__=np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8), **arrays)
        atomic_write_bytes(path, buf.getvalue())

    def _pair_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        nl = self.search.update(np.ascontiguousarray(self.P[:, : self.dim]))
        return nl.offsets, nl.indices

    def _listed_pairs(self) -> int:
        nl = self.search.update(np.ascontiguousarray(self.P[:, : self.dim]))
        return int(nl.indices.size)

    def _load_checkpoint(self, path: Path) -> tuple[_Loop, RunOutcome]:
        try:
            data = np.load(path, allow_pickle=False)
            meta = json.loads(bytes(data["__meta__"]).decode())
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
            raise SphkitError(f"cannot read the checkpoint {path}: {exc}") from None
        layout = [[c.name, c.offset, c.width] for c in self.layout.columns.values()]
        if meta.get("layout") != layout or meta.get("n") != self.P.shape[0] or meta.get("stepper") != type(self.stepper).__name__:
            raise SphkitError(f"the checkpoint {path} was written by a different configuration; delete it to start afresh")
        self.P[:] = data["P"]
        self.ids[:] = data["ids"]
        self.system.R[:] = data["R"]
        self.system.t = float(meta["t"])
        self.system.evaluations = int(meta["evaluations"])
        self.system.rates_current = bool(meta["rates_current"])
        prefix = "stepper/"
        restore_stepper(
            self.stepper, {k[len(prefix) :]: data[k] for k in data.files if k.startswith(prefix)}, meta["stepper_scalars"]
        )
        searches = {"search": self.search}
        if self._marker_search is not None:
            searches["markers"] = self._marker_search
        for label, search in searches.items():
            state = dict(meta["searches"][label])
            state.update({k.split("/", 1)[1]: data[k] for k in data.files if k.startswith(label + "/")})
            search.restore(state)
        self._marker_lists = None

        def view(label: str, initial: StateView | None) -> StateView:
            prefix = f"{label}/fields/"
            extra = {k[len(prefix) :]: np.array(data[k]) for k in data.files if k.startswith(prefix)}
            return StateView(
                float(data[f"{label}/t"]), *(np.array(data[f"{label}/{f}"]) for f in VIEW_FIELDS), initial=initial, fields=extra
            )

        self._initial_view = view("initial", None)
        outcome = RunOutcome("completed", "", 0.0, 0, 0, 0.0)
        outcome.series = list(meta["series"])
        outcome.summary = dict(meta.get("summary", {}))
        outcome.snapshots = [(t, view(f"snapshot{k}", self._initial_view)) for k, t in enumerate(meta["snapshot_times"])]
        if "last_good/x" in data.files:
            outcome.last_good = view("last_good", self._initial_view)
        return _Loop.from_json(meta["loop"]), outcome

    def _noise_grew(self, loop: _Loop, outcome: RunOutcome) -> str:
        """The reason to stop when the study asks to stop on particle noise and it grew past
        the watchdog's factor of its early plateau, else ''."""
        if not self.watchdog.noise_stop:
            return ""
        watch = noise_watch(outcome.series, loop.t_end, self.watchdog)
        if not watch.get("noise_flagged"):
            return ""
        tau = self.watchdog.noise_window * loop.t_end
        return (
            f"particle noise ({self.watchdog.noise_column}) grew by more than {self.watchdog.noise_growth:g} times "
            f"within {tau:.4g} s at t = {watch['noise_onset']:.4g} s"
        )

    def _stop(self, outcome: RunOutcome, status: str, reason: str, loop: _Loop, wall0: float) -> RunOutcome:
        outcome.summary.update(noise_watch(outcome.series, loop.t_end, self.watchdog))
        outcome.summary.update(spacing=float(self.setup.spacing), dim=float(self.dim))
        drifts = [r["E_drift"] for r in outcome.series if "E_drift" in r]
        if drifts:
            outcome.summary["E_drift_end"] = float(drifts[-1])
            outcome.summary["E_drift_max"] = float(max(loop.drift_max, max(abs(d) for d in drifts)))
        outcome.status = status
        outcome.reason = reason
        outcome.t = self.system.t
        outcome.steps = loop.steps
        outcome.evaluations = self.system.evaluations
        outcome.compile_time = jit_seconds() - self._jit0
        outcome.wall_time = time.perf_counter() - wall0 - outcome.compile_time
        outcome.neighbour_builds = self.search.builds
        return outcome


def next_multiple(t: float, interval: float) -> float:
    """The first multiple of ``interval`` after ``t``, computed from its index (adding ``interval``
    up from ``t`` would stop advancing once ``interval`` is below the spacing of floats at ``t``)."""
    k = math.floor(t / interval) + 1.0
    nxt = k * interval
    if nxt <= t:  # k * interval rounded down
        nxt = (k + 1.0) * interval
    return nxt if nxt > t else math.nextafter(t, math.inf)


@njit_particles
def _health(P: np.ndarray, ne: int, orho: int) -> tuple[bool, float, float]:
    n = P.shape[0]
    nchunks = max(1, min(n, 64))
    bad = np.zeros(nchunks, dtype=np.int64)
    lo = np.full(nchunks, np.inf)
    hi = np.full(nchunks, -np.inf)
    for c in prange(nchunks):
        b = 0
        mn = np.inf
        mx = -np.inf
        for i in range(c * n // nchunks, (c + 1) * n // nchunks):
            for k in range(ne):
                if not math.isfinite(P[i, k]):
                    b += 1
            r = P[i, orho]
            if r < mn:
                mn = r
            if r > mx:
                mx = r
        bad[c] = b
        lo[c] = mn
        hi[c] = mx
    return bad.sum() == 0, lo.min(), hi.max()


def _outside(P: np.ndarray, ids: np.ndarray, n_fluid: int, dim: int, lower: np.ndarray, upper: np.ndarray) -> int:
    x = P[ids < n_fluid, :dim]
    return int(np.count_nonzero(np.any((x < lower) | (x > upper), axis=1)))


@njit
def _marker_rows(offsets: np.ndarray, indices: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """From a list over [particles; markers], the markers near each particle (CSR)."""
    counts = np.zeros(n + 1, dtype=np.int64)
    for i in range(n):
        c = 0
        for k in range(offsets[i], offsets[i + 1]):
            if indices[k] >= n:
                c += 1
        counts[i + 1] = counts[i] + c
    out = np.empty(counts[n], dtype=np.int32)
    for i in range(n):
        p = counts[i]
        for k in range(offsets[i], offsets[i + 1]):
            if indices[k] >= n:
                out[p] = indices[k] - n
                p += 1
    return counts, out
