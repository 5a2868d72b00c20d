"""The stages sphkit builds itself around the components' compiled functions.

Each builder returns a :class:`Stage` (one compiled loop of a rate evaluation)
or a :class:`PostStep` (an operation on the state after a step); the assembly
(:mod:`sphkit.engine.assembly`) decides which are needed and passes the fields each
one reads and writes, from the components' declarations.
"""

from __future__ import annotations

import math

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from sphkit.numerics.chain import KernelChain, make_moment_pass
from sphkit.contract.components import (
    EquationOfState,
    ForceBoundary,
    Formulation,
    Physics,
    KernelCorrection,
    ParticleBoundary,
    StateCorrection,
    StressViscosity,
    VelocityFilter,
)
from sphkit.contract.context import CompileContext, FormulationContext
from sphkit.contract.errors import ConfigError, Problem
from sphkit.engine.formloop import SchemeTerms, formulation_loop
from sphkit.contract.jit import njit, njit_parallel, njit_particles, prange
from sphkit.numerics.kernel_eval import as_compiled
from sphkit.numerics.terms import sum_vector_terms

Names = tuple[str, ...]


@dataclass
class Buffers:
    """Everything a stage reads and writes during one rate evaluation."""

    P: np.ndarray
    R: np.ndarray
    offsets: np.ndarray
    indices: np.ndarray
    kd: np.ndarray
    h: float
    #: Per-particle count of correction fallbacks in the last evaluation.
    fallbacks: np.ndarray
    t: float = 0.0
    #: Wall markers of a force boundary: ``W[nw, cols]`` and, per particle, the
    #: markers in range (CSR); empty otherwise.
    W: np.ndarray | None = None
    marker_offsets: np.ndarray | None = None
    marker_indices: np.ndarray | None = None
    #: PySPH's time-step signal ``max |v_ij . r_ij| / r_ij^2`` of the pairs, when the
    #: formulation's loop measured it (``FormulationContext.approach``); NaN otherwise.
    approach: float = math.nan


@dataclass(frozen=True)
class Stage:
    """One compiled step of a rate evaluation."""

    name: str
    provider: str
    loop: str  # "particles" or "pairs"
    reads: Names
    writes: Names
    run: Callable[[Buffers], None]
    note: str = ""
    #: ``"walls"``: its writes override the wall particles' values only (after every stage
    #: that sets or adds to those fields for all particles); ``"all"``: every particle.
    scope: str = "all"
    #: Fields it adds to (after the stage that sets them), e.g. a body force to ``dv/dt``.
    adds_to: Names = ()
    #: Set by the ordering (:func:`sphkit.engine.stageorder.order_stages`): the earlier stages
    #: this one waits for, by their 1-based place in the pipeline, with the fields why.
    after: tuple[tuple[int, Names], ...] = ()


@dataclass(frozen=True)
class PostStep:
    """An operation on the state after every ``every`` steps (with a fresh neighbour list if ``pairs``)."""

    name: str
    every: int
    pairs: bool
    run: Callable[[Buffers], None]
    reads: Names = ()
    writes: Names = ()


# -- rate-evaluation stages ---------------------------------------------------------------


def eos_state(eos: EquationOfState, rho0: float) -> Any:
    """The EOS as one compiled ``state(rho) -> (p, c)``."""
    combined = eos.state_function(rho0)
    return as_compiled(combined) if combined is not None else _state_of(*eos.functions(rho0))


def eos_loop(eos: EquationOfState, ctx: CompileContext, pressure_of_walls_only: bool = False) -> Any:
    """The compiled ``loop(P)`` setting ``p`` and ``c`` from ``rho``; with
    ``pressure_of_walls_only`` (the formulation evolves the fluid's ``p``) ``c`` everywhere
    and ``p`` of the wall particles only."""
    state = eos_state(eos, ctx.rho0)
    orho, op, oc = ctx.off("rho"), ctx.off("p"), ctx.off("c")
    is_wall = ctx.is_wall
    walls_only = bool(pressure_of_walls_only)

    @njit_particles
    def loop(P: np.ndarray) -> None:
        for i in prange(P.shape[0]):
            p, c = state(P[i, orho])
            P[i, oc] = c
            if not walls_only or is_wall(P, i):
                P[i, op] = p

    return loop


def eos_stage(eos: EquationOfState, ctx: CompileContext, reads: Names, writes: Names, evolved_pressure: bool = False) -> Stage:
    loop = eos_loop(eos, ctx, evolved_pressure)

    def run(b: Buffers) -> None:
        loop(b.P)

    note = "p of the wall particles only: the formulation evolves the fluid's" if evolved_pressure else ""
    return Stage(f"equation of state {eos.name}", eos.name, "particles", reads, writes, run, note=note)


def _state_of(pressure: Any, sound_speed: Any) -> Any:
    """``state(rho) -> (p, c)`` from an EOS's two functions."""
    pressure, sound_speed = as_compiled(pressure), as_compiled(sound_speed)

    @njit(inline="always")
    def state(rho: float) -> tuple[float, float]:
        return pressure(rho), sound_speed(rho)

    return state


def wall_state_stage(
    boundary: ParticleBoundary, eos: EquationOfState, ctx: CompileContext, gravity: np.ndarray, reads: Names, writes: Names
) -> Stage | None:
    """The boundary's update of the wall particles from their fluid neighbours
    (:meth:`sphkit.contract.components.ParticleBoundary.compile_wall_state`), or ``None`` when it has none."""
    g = (float(gravity[0]), float(gravity[1]), float(gravity[2]))
    update = boundary.compile_wall_state(ctx, g, eos_state(eos, ctx.rho0))
    if update is None:
        return None

    def run(b: Buffers) -> None:
        update(b.P, b.offsets, b.indices, b.h)

    return Stage(
        f"wall state {boundary.name}", boundary.name, "pairs", reads, writes, run,
        note="wall particles from their fluid neighbours", scope="walls",
    )


def prepass_stage(corrections: Sequence[KernelCorrection], chain: KernelChain, reads: Names, writes: Names) -> Stage:
    def run(b: Buffers) -> None:
        b.fallbacks[:] = 0
        for prepass in chain.prepasses:
            prepass(b.P, b.offsets, b.indices, b.kd, b.h, b.fallbacks)

    return Stage(
        "kernel corrections",
        " → ".join(c.name for c in corrections),
        "pairs",
        reads,
        writes,
        run,
        note=f"{len(corrections)} pre-pass(es), {chain.width} number(s) per particle",
    )


def moment_pass_stage(
    corrections: Sequence[KernelCorrection], ctx: CompileContext, gradv: bool, reads: Names, writes: Names
) -> Stage:
    """The kernel corrections (and, with ``gradv``, the velocity gradient) in one pass
    from the plain kernel's moments (:func:`sphkit.numerics.chain.make_moment_pass`): for a chain
    of :class:`sphkit.numerics.chain.MomentCorrection` s, in place of their pre-passes and of
    :func:`gradient_stage`."""
    moment_pass = make_moment_pass(
        ctx.chain, ctx.separation, ctx.off("m"), ctx.off("rho"), ctx.off("v"), ctx.off("gradv") if gradv else None
    )

    def run(b: Buffers) -> None:
        b.fallbacks[:] = 0
        moment_pass(b.P, b.offsets, b.indices, b.kd, b.h, b.fallbacks)

    what = "kernel corrections + velocity gradient" if gradv else "kernel corrections"
    return Stage(
        what,
        " → ".join(c.name for c in corrections) + (" + core" if gradv else ""),
        "pairs",
        reads,
        writes,
        run,
        note=f"one pass from the kernel's moments, {ctx.chain.width} number(s) per particle"
        + (" and sum_j V_j (v_j - v_i) (x) grad K*_ij" if gradv else ""),
    )


def filter_stage(filters: Sequence[VelocityFilter], ctx: CompileContext, reads: Names, writes: Names) -> Stage:
    """The filtered velocity ``vstar`` in a pass of its own (walls keep ``v* = v``, and
    are left out of the fluid's sums)."""
    delta = sum_vector_terms([f.compile(ctx) for f in filters])
    pair, separation, dim, is_wall = ctx.chain.pair, ctx.separation, ctx.dim, ctx.is_wall
    cut = ctx.cut
    ov, ovs = ctx.off("v"), ctx.off("vstar")

    @njit_parallel
    def filter_loop(P: np.ndarray, offsets: np.ndarray, indices: np.ndarray, kd: np.ndarray, h: float) -> None:
        for i in prange(P.shape[0]):
            sx = 0.0
            sy = 0.0
            sz = 0.0
            if not is_wall(P, i):
                for k in range(offsets[i], offsets[i + 1]):
                    j = indices[k]
                    if is_wall(P, j):
                        continue
                    rx, ry, rz, r = separation(P, i, j)
                    if r >= cut * h:
                        continue
                    w, gx, gy, gz = pair(kd, i, r, rx, ry, rz, h)
                    dx, dy, dz = delta(i, j, P, rx, ry, rz, r, h, w, gx, gy, gz)
                    sx += dx
                    sy += dy
                    sz += dz
            P[i, ovs] = P[i, ov] + sx
            if dim > 1:
                P[i, ovs + 1] = P[i, ov + 1] + sy
            if dim > 2:
                P[i, ovs + 2] = P[i, ov + 2] + sz

    def run(b: Buffers) -> None:
        filter_loop(b.P, b.offsets, b.indices, b.kd, b.h)

    names = " + ".join(f.name for f in filters)
    return Stage(f"velocity filter {names}", names, "pairs", reads, writes, run)


def gradient_stage(ctx: CompileContext, reads: Names, writes: Names) -> Stage:
    pair, separation, dim = ctx.chain.pair, ctx.separation, ctx.dim
    cut = ctx.cut
    ov, om, orho, og = ctx.off("v"), ctx.off("m"), ctx.off("rho"), ctx.off("gradv")

    @njit_parallel
    def gradient_loop(P: np.ndarray, offsets: np.ndarray, indices: np.ndarray, kd: np.ndarray, h: float) -> None:
        n = P.shape[0]
        for i in prange(n):
            for a in range(dim * dim):
                P[i, og + a] = 0.0
            for k in range(offsets[i], offsets[i + 1]):
                j = indices[k]
                rx, ry, rz, r = separation(P, i, j)
                if r >= cut * h:
                    continue
                w, gx, gy, gz = pair(kd, i, r, rx, ry, rz, h)
                vj = P[j, om] / P[j, orho]
                for a in range(dim):
                    dva = vj * (P[j, ov + a] - P[i, ov + a])
                    P[i, og + a * dim] += dva * gx
                    if dim > 1:
                        P[i, og + a * dim + 1] += dva * gy
                    if dim > 2:
                        P[i, og + a * dim + 2] += dva * gz

    def run(b: Buffers) -> None:
        gradient_loop(b.P, b.offsets, b.indices, b.kd, b.h)

    note = "sum_j V_j (v_j - v_i) (x) grad K*_ij" + (" (corrected kernel)" if ctx.chain.corrected else "")
    return Stage("velocity gradient", "core", "pairs", reads, writes, run, note=note)


def stress_stage(visc: StressViscosity, ctx: CompileContext, reads: Names, writes: Names) -> Stage:
    stress = as_compiled(visc.compile_stress(ctx))
    dim = ctx.dim
    og, ot, orho = ctx.off("gradv"), ctx.off("tau"), ctx.off("rho")
    nn = dim * dim

    @njit_particles
    def stress_loop(P: np.ndarray) -> None:
        for i in prange(P.shape[0]):
            stress(P[i, og : og + nn], P[i, orho], P[i, ot : ot + nn])

    def run(b: Buffers) -> None:
        stress_loop(b.P)

    return Stage(f"viscous stress {visc.name}", visc.name, "particles", reads, writes, run)


def formulation_stage(
    formulation: Formulation, ctx: FormulationContext, terms: SchemeTerms, reads: Names, writes: Names, note: str, mode: str = "pairs"
) -> Stage:
    physics = formulation.compile(ctx)
    if not isinstance(physics, Physics):
        raise ConfigError(
            [
                Problem(
                    f"formulation {formulation.name!r}: compile(ctx) returned {type(physics).__name__}, not "
                    "sphkit.contract.components.Physics (a formulation gives its pair physics and the framework builds the "
                    "loop; see docs/plugin-guide.md, 'A formulation')",
                    path=("scheme", "formulation"),
                )
            ]
        )
    rated = {s.rate_of for s in ctx.equations.sums}
    unchanged = tuple(f.name for f in formulation.fields(ctx.dim).adds if f.evolved and f.name not in rated)
    rates = formulation_loop(physics, ctx, terms, mode, unchanged)

    def run(b: Buffers) -> None:
        # the loop returns PySPH's time-step signal when the context asks for it
        out = rates(b.P, b.R, b.offsets, b.indices, b.kd, b.h)
        if ctx.approach is not None:
            b.approach = float(out)

    loop = "pairs, each once" if mode == "pairs" else "pairs (gather)"
    return Stage(f"formulation {formulation.name}", formulation.name, loop, reads, writes, run, note=note)


def summation_density_stage(ctx: CompileContext, field: str, provider: str, reads: Names, writes: Names) -> Stage:
    kernel_sum = ctx.kernel_sum()
    col = ctx.off(field)

    @njit_particles
    def summation(P: np.ndarray, offsets: np.ndarray, indices: np.ndarray, h: float) -> None:
        for i in prange(P.shape[0]):
            P[i, col] = kernel_sum(P, offsets, indices, h, i)

    def run(b: Buffers) -> None:
        summation(b.P, b.offsets, b.indices, b.h)

    return Stage(f"summation density into {field}", provider, "pairs", reads, writes, run, note="sum_j m_j W_ij, plain kernel")


def body_force_stage(g: np.ndarray, ctx: CompileContext, names: str, reads: Names, adds: Names) -> Stage:
    gx, gy, gz = (float(a) for a in g)
    dim, is_wall = ctx.dim, ctx.is_wall
    ov = ctx.off("v")

    @njit_particles
    def body_force(P: np.ndarray, R: np.ndarray) -> None:
        for i in prange(P.shape[0]):
            if is_wall(P, i):
                continue
            R[i, ov] += gx
            if dim > 1:
                R[i, ov + 1] += gy
            if dim > 2:
                R[i, ov + 2] += gz

    def run(b: Buffers) -> None:
        body_force(b.P, b.R)

    vector = ", ".join(f"{float(a):g}" for a in g[:dim])
    return Stage(f"body force {names}", names, "particles", reads, (), run, note=f"g = ({vector}) m/s^2", adds_to=adds)


def fixed_walls_stage(ctx: CompileContext, name: str, reads: Names, writes: Names, state_from_fluid: bool = False) -> Stage:
    dim, is_wall = ctx.dim, ctx.is_wall
    ox, ov, orho = ctx.off("x"), ctx.off("v"), ctx.off("rho")
    set_from_fluid = bool(state_from_fluid)

    @njit_particles
    def fixed(P: np.ndarray, R: np.ndarray) -> None:
        for i in prange(P.shape[0]):
            if is_wall(P, i):
                for a in range(dim):
                    R[i, ox + a] = 0.0
                    R[i, ov + a] = 0.0
                if set_from_fluid:
                    R[i, orho] = 0.0

    def run(b: Buffers) -> None:
        fixed(b.P, b.R)

    return Stage(
        "fixed wall particles", name, "particles", reads, writes, run,
        note="wall particles keep their positions; pressure, density and velocity from the fluid at every "
        "evaluation (the wall-state stage), so their own rates are zero"
        if state_from_fluid
        else "wall particles keep position and velocity; their density follows the continuity equation",
        scope="walls",
    )


def marker_force_stage(boundary: ForceBoundary, ctx: CompileContext, reads: Names, adds: Names) -> Stage:
    accel = as_compiled(boundary.compile_force(ctx))
    dim = ctx.dim
    ox, ov = ctx.off("x"), ctx.off("v")

    @njit_parallel
    def markers(P: np.ndarray, R: np.ndarray, W: np.ndarray, offsets: np.ndarray, indices: np.ndarray, h: float) -> None:
        for i in prange(P.shape[0]):
            for k in range(offsets[i], offsets[i + 1]):
                m = indices[k]
                rx = P[i, ox] - W[m, 0]
                ry = P[i, ox + 1] - W[m, 1] if dim > 1 else 0.0
                rz = P[i, ox + 2] - W[m, 2] if dim > 2 else 0.0
                r = np.sqrt(rx * rx + ry * ry + rz * rz)
                ax, ay, az = accel(i, m, P, rx, ry, rz, r, h, W)
                R[i, ov] += ax
                if dim > 1:
                    R[i, ov + 1] += ay
                if dim > 2:
                    R[i, ov + 2] += az

    def run(b: Buffers) -> None:
        assert b.W is not None and b.marker_offsets is not None and b.marker_indices is not None
        markers(b.P, b.R, b.W, b.marker_offsets, b.marker_indices, b.h)

    return Stage(
        f"wall force {boundary.name}", boundary.name, "pairs", reads, (), run,
        note="fluid-marker pairs; markers take no part in the SPH sums", adds_to=adds,
    )


# -- after a step ---------------------------------------------------------------------------


def post_step(name: str, every: int, fix: Any, reads: Names, writes: Names) -> PostStep:
    def run(b: Buffers) -> None:
        fix(b.P)

    return PostStep(name, every, False, run, reads, writes)


def state_correction(sc: StateCorrection, ctx: CompileContext, reads: Names, writes: Names) -> PostStep:
    apply = as_compiled(sc.compile(ctx))

    def run(b: Buffers) -> None:
        apply(b.P, b.offsets, b.indices, b.kd, b.h)

    return PostStep(sc.name, max(1, sc.every), True, run, reads, writes)
