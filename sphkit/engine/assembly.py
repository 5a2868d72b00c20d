"""Assembly of a scheme variant into the minimal pipeline of compiled stages.

A variant is data: a kernel, an ordered list of corrections, a formulation, a
viscosity model, an EOS, body forces and a wall treatment. :func:`assemble`
turns it into a :class:`Pipeline`: the ordered stages one rate evaluation runs,
each a compiled loop over particles, and the list of what was left out and why.
Only what the variant needs is built, decided from the fields the components
declare: no correction pre-pass without a kernel correction, no velocity
gradient unless a component reads ``gradv``, no filter pass unless a component
reads neighbours' ``vstar`` (otherwise the filter is summed inside the
formulation's loop), no body-force stage when there is no body force.

The reads and writes of every stage are the declarations of its components
(:meth:`sphkit.contract.components.Component.fields`), and the order of the stages follows from
them (:mod:`sphkit.engine.stageorder`: a stage runs after those whose results it reads; a body
force adds to the rate the formulation sets; a wall treatment overrides the walls' values
last). For the built-in components it comes out as::

    eos → wall state (a boundary that sets it) → kernel-correction pre-passes → velocity filter → velocity gradient
        → viscous stress → summation density (a formulation that asks for it)
        → formulation (its pair physics with the scheme's pair terms, in a loop built by
          :mod:`sphkit.engine.formloop`) → body forces → wall forces → fixed wall particles

and ``sphkit study explain`` shows what each stage touches and which stages it waits for.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sphkit.engine import stages as core
from sphkit.numerics.chain import build_chain
from sphkit.contract.components import (
    STANDARD_FIELDS,
    BodyForce,
    Boundary,
    Component,
    Correction,
    DensityTerm,
    EquationOfState,
    Equations,
    Fields,
    FieldSpec,
    ForceBoundary,
    Formulation,
    Inviscid,
    Kernel,
    KernelCorrection,
    PairViscosity,
    ParticleBoundary,
    StateCorrection,
    StressViscosity,
    VelocityFilter,
    Viscosity,
    rate,
)
from sphkit.contract.context import CompileContext, FormulationContext
from sphkit.contract.errors import ConfigError, Problem
from sphkit.numerics.geometry import make_separation
from sphkit.numerics.kernel_eval import CompiledKernel, as_compiled
from sphkit.engine.stageorder import order_stages
from sphkit.engine.stages import Buffers, PostStep, Stage
from sphkit.numerics.state import Layout
from sphkit.engine.formloop import SchemeTerms, gradient_of
from sphkit.numerics.terms import (
    both_ends_scalar,
    both_ends_stress,
    both_ends_vector,
    fluid_pairs_only,
    fluid_pairs_only_both,
    make_is_wall,
    make_stress_term,
    sum_scalar_pairs,
    sum_scalar_terms,
    sum_vector_pairs,
    sum_vector_terms,
)

__all__ = ["Buffers", "Pipeline", "PostStep", "SchemeParts", "Stage", "assemble"]

#: Fields the core provides when the scheme needs them (not declared by a component):
#: the kernel-correction data, the velocity gradient, the filtered velocity and the
#: particle kind of wall particles. A read of ``kd`` or ``kind`` is optional (it is
#: dropped when the scheme has no kernel correction or no wall particles).
CORE_FIELDS = ("kd", "gradv", "vstar", "kind", "vwall", "wall_offset", "xwall")
OPTIONAL_READS = ("kd", "kind")


@dataclass
class Pipeline:
    """The assembled rate evaluation of a scheme variant."""

    layout: Layout
    chain: Any
    stages: list[Stage]
    skipped: list[tuple[str, str]]
    context: FormulationContext
    post_steps: list[PostStep] = field(default_factory=list)
    #: The boundary treatment when the scene has walls.
    boundary: Boundary | None = None
    #: The formulation's ``init(P)`` for the initial state, if it has one.
    initialise: Any = None
    #: The stage of the equation of state (``p`` and ``c`` from ``rho``; only ``c`` and the
    #: walls' ``p`` when the formulation evolves ``p``), run again before every output.
    eos_stage: Stage | None = None
    #: ``p`` and ``c`` of every particle from ``rho``: the initial state when the formulation
    #: evolves ``p`` (``None`` otherwise: the first evaluation's EOS stage sets them).
    initial_eos: Any = None

    def evaluate(self, buffers: Buffers) -> None:
        for stage in self.stages:
            stage.run(buffers)

    def explain(self) -> str:
        lines = []
        for k, s in enumerate(self.stages, 1):
            lines.append(f"  {k}. {s.name} [{s.provider}] loop over {s.loop}")
            writes = ", ".join(s.writes) or "-"
            if s.scope == "walls":
                writes += " (wall particles)"
            if s.adds_to:
                writes += f"; adds to {', '.join(s.adds_to)}"
            lines.append(f"       reads {', '.join(s.reads) or '-'}; writes {writes}")
            if s.after:
                lines.append("       after " + ", ".join(f"{k} ({', '.join(f)})" for k, f in s.after))
            if s.note:
                lines.append(f"       {s.note}")
        for post in self.post_steps:
            lines.append(f"  after every {post.every} step(s): {post.name}")
            lines.append(f"       reads {', '.join(post.reads) or '-'}; writes {', '.join(post.writes) or '-'}")
        fields = ", ".join(
            f"{c.name}[{c.width}]{'*' if c.evolved else ''}" for c in self.layout.columns.values()
        )
        lines.append(f"  particle fields (* evolved): {fields}")
        if self.skipped:
            lines.append("  not computed:")
            lines.extend(f"    - {what}: {why}" for what, why in self.skipped)
        return "\n".join(lines)


@dataclass
class SchemeParts:
    """The component instances of one variant."""

    kernel: Kernel
    eos: EquationOfState
    formulation: Formulation
    viscosity: Viscosity
    corrections: Sequence[Correction] = field(default_factory=list)
    boundaries: Sequence[Boundary] = field(default_factory=list)
    body_forces: Sequence[BodyForce] = field(default_factory=list)


_CACHE: dict[tuple[object, ...], Pipeline] = {}


def _part_key(component: Component) -> tuple[object, ...]:
    return (type(component).__module__, type(component).__qualname__, component.params.model_dump_json())


def assemble(
    parts: SchemeParts,
    dim: int,
    rho0: float,
    periods: tuple[float, float, float] = (0.0, 0.0, 0.0),
    walls: bool = False,
    approach: bool = False,
    loop: str = "pairs",
) -> Pipeline:
    """Build the minimal compiled pipeline of a variant (``approach``: the formulation's
    loop also measures PySPH's time-step signal, see ``FormulationContext.approach``;
    ``loop``: the formulation's loop visits each pair once, ``"pairs"``, or is a
    gather loop, ``"gather"``, the reference the conformance kit checks against).

    Pipelines are cached per process by the components' types and parameters,
    the dimension, ``rho0`` and the box: the compiled loops are stateless, so
    cases of a study that share a scheme share them.
    """
    key = (
        tuple(_part_key(c) for c in (parts.kernel, parts.eos, parts.formulation, parts.viscosity)),
        tuple(_part_key(c) for c in parts.corrections),
        tuple(_part_key(c) for c in parts.boundaries),
        tuple(_part_key(c) for c in parts.body_forces),
        dim,
        float(rho0),
        tuple(float(p) for p in periods),
        walls,
        approach,
        loop,
    )
    cached = _CACHE.get(key)
    if cached is None:
        cached = _CACHE[key] = _assemble(parts, dim, rho0, periods, walls, approach, loop)
    return cached


@dataclass
class _Kinds:
    """The scheme's corrections by class, and its viscosity and wall treatment."""

    kernel: list[KernelCorrection]
    filters: list[VelocityFilter]
    density: list[DensityTerm]
    state: list[StateCorrection]
    boundary: Boundary | None


def check_parts(parts: SchemeParts, walls: bool) -> _Kinds:
    """The scheme's corrections by kind and its wall treatment, or a :class:`ConfigError`
    naming what cannot be assembled (what ``study validate`` asks before ``run`` would)."""
    kinds = _Kinds(
        kernel=[c for c in parts.corrections if isinstance(c, KernelCorrection)],
        filters=[c for c in parts.corrections if isinstance(c, VelocityFilter)],
        density=[c for c in parts.corrections if isinstance(c, DensityTerm)],
        state=[c for c in parts.corrections if isinstance(c, StateCorrection)],
        boundary=_choose_boundary(parts.boundaries, walls),
    )
    unknown = [c for c in parts.corrections if not isinstance(c, KernelCorrection | VelocityFilter | DensityTerm | StateCorrection)]
    if unknown:
        names = ", ".join(f"{c.name} ({type(c).__name__})" for c in unknown)
        raise ConfigError(
            [
                Problem(
                    f"corrections that derive from none of sphkit's correction classes cannot be assembled: {names}",
                    path=("scheme", "corrections"),
                    expected="a subclass of KernelCorrection, VelocityFilter, DensityTerm or StateCorrection",
                )
            ]
        )
    if not isinstance(parts.viscosity, Inviscid | PairViscosity | StressViscosity):
        raise ConfigError(
            [
                Problem(
                    f"viscosity {parts.viscosity.name!r} derives from none of sphkit's viscosity classes",
                    path=("scheme", "viscosity"),
                    expected="a subclass of Inviscid, PairViscosity or StressViscosity",
                )
            ]
        )
    _check_order(parts.corrections)
    return kinds


def _check_order(corrections: Sequence[Correction]) -> None:
    problems = []
    for k, c in enumerate(corrections):
        earlier = {d.name for d in corrections[:k]}
        missing = [name for name in c.requires_before if name not in earlier]
        if missing:
            problems.append(
                Problem(
                    f"correction {c.name!r} requires {', '.join(map(repr, missing))} before it in the list",
                    path=("scheme", "corrections", k),
                    expected=f"[{', '.join([*missing, c.name])}, ...]",
                    found=f"[{', '.join(d.name for d in corrections)}]",
                )
            )
    if problems:
        raise ConfigError(problems)


def _assemble(
    parts: SchemeParts,
    dim: int,
    rho0: float,
    periods: tuple[float, float, float],
    walls: bool,
    approach: bool = False,
    loop: str = "pairs",
) -> Pipeline:
    kinds = check_parts(parts, walls)
    visc = parts.viscosity
    wall_particles = isinstance(kinds.boundary, ParticleBoundary)
    # components whose fields enter the pipeline, with the fields they declare
    members: list[Component] = [parts.eos, parts.formulation, visc, *parts.corrections]
    if kinds.boundary is not None:
        members.append(kinds.boundary)
    declared = {id(c): c.fields(dim) for c in members}
    filter_names = {id(f) for f in kinds.filters}
    # a filter pass only when some other component reads neighbours' filtered velocity
    filter_pass = bool(kinds.filters) and any(
        "vstar" in declared[id(c)].reads for c in members if id(c) not in filter_names
    )
    needs_gradv = any("gradv" in d.reads for d in declared.values())

    # a formulation with a sum that is the rate of p evolves the pressure itself (EDAC)
    evolved_pressure = any(s.rate_of == "p" for s in parts.formulation.equations(dim).sums)
    layout = Layout.standard(dim, evolved_pressure)
    for c in members:
        for spec in declared[id(c)].adds:
            _add_field(layout, spec, dim, c)
    if filter_pass:
        layout.add("vstar", dim, description="filtered advection velocity (XSPH) [m/s]")
    else:
        layout.alias("vstar", "v")
    if needs_gradv:
        layout.add("gradv", dim * dim, description="velocity gradient dv_a/dx_b, row-major [1/s]")
    if wall_particles:
        layout.add("kind", 1, description="particle kind: 0 fluid, 1 wall")
        if any("vwall" in d.reads for d in declared.values()):
            layout.add("vwall", dim, description="the velocity the scene prescribes for a wall particle [m/s]")
        if any("xwall" in d.reads for d in declared.values()):
            layout.add("xwall", dim, description="the place of a wall particle, where it stays [m]")
        if any("wall_offset" in d.reads for d in declared.values()):
            layout.add("wall_offset", dim, description="a wall particle's position less the nearest point of the wall surface [m]")
    layout.freeze()
    _check_reads(members, declared, layout, bool(kinds.kernel))

    compiled_kernel = CompiledKernel.build(parts.kernel, dim)
    separation = make_separation(dim, layout.offset("x"), periods)
    chain = build_chain(compiled_kernel, kinds.kernel, separation, layout.offset("m"), layout.offset("rho"))
    base = CompileContext(
        dim=dim,
        layout=layout,
        kernel=compiled_kernel,
        chain=chain,
        separation=separation,
        rho0=float(rho0),
        c0=float(parts.eos.reference_sound_speed(rho0)),
        is_wall=make_is_wall(layout.offset("kind") if wall_particles else None),
    )
    fused = [] if filter_pass else kinds.filters
    gravity = gravity_of(parts.body_forces, dim)
    equations = _equations(parts.formulation, dim, layout)
    ctx = FormulationContext(
        **{f: getattr(base, f) for f in base.__dataclass_fields__},
        equations=equations,
        momentum_gradient=gradient_of(equations.momentum),
        stress_gradient=gradient_of(equations.stress or equations.momentum),
        continuity_gradient=gradient_of(equations.continuity),
        gravity=(float(gravity[0]), float(gravity[1]), float(gravity[2])),
        has_walls=wall_particles,
        approach=(layout.offset("v"), dim) if approach else None,
    )
    terms = _scheme_terms(visc, kinds.density, fused, base, wall_particles, layout, dim, equations)

    proposal = _Proposal(parts, kinds, declared, ctx, layout, gravity)
    proposal.state()
    proposal.corrections(filter_pass, needs_gradv)
    proposal.viscosity()
    proposal.formulation(terms, equations, fused, loop)
    proposal.forces(walls)
    stages = order_stages(proposal.stages, layout.resolve)
    post_steps = proposal.post_steps(base)
    init = parts.formulation.initialise(base)
    initialise = as_compiled(init) if init is not None else None
    return Pipeline(
        layout, chain, stages, proposal.skipped, ctx, post_steps, kinds.boundary, initialise,
        eos_stage=proposal.eos_stage,
        initial_eos=core.eos_loop(parts.eos, ctx) if layout["p"].evolved else None,
    )


class _Proposal:
    """The stages a variant needs, each with the fields its components declare, and what
    is left out and why; :func:`sphkit.engine.stageorder.order_stages` then orders them."""

    def __init__(
        self, parts: SchemeParts, kinds: _Kinds, declared: dict[int, Fields], ctx: FormulationContext, layout: Layout, gravity: np.ndarray
    ) -> None:
        self.parts, self.kinds, self.declared, self.ctx, self.layout, self.gravity = parts, kinds, declared, ctx, layout, gravity
        self.stages: list[Stage] = []
        self.skipped: list[tuple[str, str]] = []
        self.eos_stage: Stage | None = None
        self.wall_state = False  # a wall-state stage sets the walls from the fluid

    def show(self, fields: Fields) -> tuple[tuple[str, ...], tuple[str, ...]]:
        corrected = bool(self.kinds.kernel)
        return _visible(fields.reads, self.layout, corrected), _visible(fields.writes, self.layout, corrected)

    def of(self, component: Component) -> Fields:
        return self.declared[id(component)]

    def state(self) -> None:
        """The equation of state, and the wall particles' state from the fluid."""
        eos, boundary = self.parts.eos, self.kinds.boundary
        evolved_pressure = self.layout["p"].evolved
        self.eos_stage = core.eos_stage(eos, self.ctx, *self.show(self.of(eos)), evolved_pressure=evolved_pressure)
        self.stages.append(self.eos_stage)
        if isinstance(boundary, ParticleBoundary):
            wall_state = core.wall_state_stage(boundary, eos, self.ctx, self.gravity, *self.show(self.of(boundary)))
            if wall_state is not None:
                self.stages.append(wall_state)
                self.wall_state = True

    def corrections(self, filter_pass: bool, needs_gradv: bool) -> None:
        """Kernel corrections (one moment pass with the velocity gradient when they are
        per-particle linear maps), the velocity-filter pass, the velocity gradient."""
        kinds, ctx = self.kinds, self.ctx
        fused_gradv = False
        if kinds.kernel and ctx.chain.from_moments is not None:
            fused_gradv = needs_gradv
            fields = _union(self.of(c) for c in kinds.kernel)
            if fused_gradv:
                fields |= Fields(reads=("v",), writes=("gradv",))
            self.stages.append(core.moment_pass_stage(kinds.kernel, ctx, fused_gradv, *self.show(fields)))
        elif kinds.kernel:
            fields = _union(self.of(c) for c in kinds.kernel)
            self.stages.append(core.prepass_stage(kinds.kernel, ctx.chain, *self.show(fields)))
        else:
            self.skipped.append(("kernel-correction pre-pass", "no kernel correction in the scheme: plain kernel"))

        filter_label = " + ".join(f.name for f in kinds.filters)
        if filter_pass:
            fields = _union(self.of(f) for f in kinds.filters) | Fields(writes=("vstar",))
            self.stages.append(core.filter_stage(kinds.filters, ctx, *self.show(fields)))
        elif kinds.filters:
            self.skipped.append(("velocity filter pass", f"{filter_label} summed in the formulation loop (nothing reads neighbours' v*)"))
        else:
            self.skipped.append(("velocity filter", "no velocity filter (e.g. xsph): particles move with v"))

        if needs_gradv and not fused_gradv:
            fields = Fields(reads=("x", "v", "rho", "m", "kd"), writes=("gradv",))
            self.stages.append(core.gradient_stage(ctx, *self.show(fields)))
        elif not needs_gradv:
            self.skipped.append(("velocity gradient", "no component reads gradv"))

    def viscosity(self) -> None:
        visc = self.parts.viscosity
        if isinstance(visc, StressViscosity):
            self.stages.append(core.stress_stage(visc, self.ctx, *self.show(self.of(visc))))
        elif isinstance(visc, PairViscosity):
            self.skipped.append(("viscous stress", f"{visc.name} acts as a pair term inside the formulation"))
        else:
            self.skipped.append(("viscosity", f"viscosity {visc.name!r}: inviscid"))

    def formulation(self, terms: SchemeTerms, equations: Equations, fused: Sequence[VelocityFilter], loop: str) -> None:
        """The summation density when the formulation asks for it, and the formulation's loop
        with the scheme's pair terms: it reads what its terms read and writes the rates of its sums."""
        formulation, visc, kinds = self.parts.formulation, self.parts.viscosity, self.kinds
        if equations.summation_density is not None:
            fields = Fields(reads=("x", "m"), writes=(equations.summation_density,))
            self.stages.append(core.summation_density_stage(self.ctx, equations.summation_density, formulation.name, *self.show(fields)))
        in_loop: list[Component] = [formulation, *kinds.density, *fused]
        loop_fields = _union(self.of(c) for c in in_loop)
        if isinstance(visc, PairViscosity):
            loop_fields |= self.of(visc)
        rates_written = (rate("x"), *(rate(s.rate_of) for s in equations.sums if s.rate_of is not None and s.rate_of != "x"))
        own_writes = tuple(w for w in self.of(formulation).writes if not w.endswith("/dt"))
        loop_fields = Fields(reads=loop_fields.reads, writes=(*rates_written, *own_writes))
        if isinstance(visc, StressViscosity):
            loop_fields |= Fields(reads=("tau",))
        loop_fields |= Fields(reads=("vstar", "kd"))  # the advection velocity (v itself without a filter pass)
        note = "; ".join(_loop_notes(terms, equations, fused))
        self.stages.append(core.formulation_stage(formulation, self.ctx, terms, *self.show(loop_fields), note=note, mode=loop))
        if not kinds.density:
            self.skipped.append(("density diffusion", "no density term in the scheme"))

    def forces(self, walls: bool) -> None:
        """Body forces, a force boundary's wall forces, and wall particles kept in place."""
        parts, boundary, ctx = self.parts, self.kinds.boundary, self.ctx
        if np.any(self.gravity != 0.0):
            names = " + ".join(f.name for f in parts.body_forces)
            self.stages.append(core.body_force_stage(self.gravity, ctx, names, *self.show(Fields(reads=("kind",), writes=(rate("v"),)))))
        else:
            self.skipped.append(("body forces", "none declared, or they sum to zero"))
        if isinstance(boundary, ForceBoundary):
            fields = self.of(boundary) | Fields(reads=("x", "m"), writes=(rate("v"),))
            self.stages.append(core.marker_force_stage(boundary, ctx, *self.show(fields)))
        if isinstance(boundary, ParticleBoundary):
            # walls whose state comes from the fluid at every evaluation have no rates of their own
            writes = (rate("x"), rate("v"), *((rate("rho"),) if self.wall_state else ()))
            reads, written = self.show(Fields(reads=("kind",), writes=writes))
            self.stages.append(core.fixed_walls_stage(ctx, boundary.name, reads, written, self.wall_state))
        if boundary is None:
            self.skipped.append(("walls", "the scene has no walls" if not walls else "no boundary treatment"))

    def post_steps(self, base: CompileContext) -> list[PostStep]:
        """What runs after a step: the boundary's wall-particle correction, the formulation's
        own, the state corrections, in that order."""
        parts, boundary, dim = self.parts, self.kinds.boundary, self.ctx.dim
        out: list[PostStep] = []
        if boundary is not None:
            fix = boundary.post_step(base)
            if fix is not None:
                out.append(core.post_step(f"{boundary.name}: wall-particle correction", 1, as_compiled(fix), *self.show(boundary.post_step_fields(dim))))
        fix = parts.formulation.post_step(base)
        if fix is not None:
            out.append(core.post_step(f"{parts.formulation.name}: after the step", 1, as_compiled(fix), *self.show(parts.formulation.post_step_fields(dim))))
        for sc in self.kinds.state:
            out.append(core.state_correction(sc, self.ctx, *self.show(self.of(sc))))
        return out


def _equations(formulation: Formulation, dim: int, layout: Layout) -> Equations:
    """The formulation's declared equations, checked against the layout."""
    eq = formulation.equations(dim)
    where = f"formulation {formulation.name!r}"
    problems = []
    names = [s.name for s in eq.sums]
    if len(set(names)) != len(names):
        problems.append(Problem(f"{where} declares a sum name twice: {', '.join(names)}"))
    for needed in ("v", "rho"):
        if eq.rate_sum(needed) is None:
            problems.append(Problem(f"{where} has no sum that is the rate of {needed!r} (Sum(..., rate_of={needed!r}))"))
    for s in eq.sums:
        if s.rate_of is None:
            continue
        if s.rate_of not in layout or not layout[s.rate_of].evolved:
            problems.append(Problem(f"{where}: sum {s.name!r} is the rate of {s.rate_of!r}, which is not an evolved field"))
        elif s.kind == "vector" and layout[s.rate_of].width != dim or s.kind == "scalar" and layout[s.rate_of].width != 1:
            problems.append(Problem(f"{where}: sum {s.name!r} ({s.kind}) does not match the width of {s.rate_of!r}"))
    if eq.summation_density is not None and eq.summation_density not in layout:
        problems.append(Problem(f"{where} asks for the summation density in {eq.summation_density!r}, a field it does not add"))
    if problems:
        raise ConfigError(problems)
    return eq


def _scheme_terms(
    visc: Viscosity,
    density: Sequence[DensityTerm],
    fused: Sequence[VelocityFilter],
    ctx: CompileContext,
    walls: bool,
    layout: Layout,
    dim: int,
    equations: Equations,
) -> SchemeTerms:
    """The scheme's pair terms besides the formulation's, one-sided and two-sided."""
    labels: list[tuple[str, str]] = []
    momentum = momentum_pair = stress = stress_pair = None
    if isinstance(visc, PairViscosity):
        momentum = sum_vector_terms([visc.compile_pair(ctx)])
        momentum_pair = sum_vector_pairs([_both(visc, ctx)])
        labels.append(("viscosity", f"{visc.name} (pair term, {equations.momentum} gradient)"))
    elif isinstance(visc, StressViscosity):
        stress = make_stress_term(dim, layout.offset("tau"), equations.stress_of == "neighbour")
        stress_pair = both_ends_stress(stress)
        labels.append(("viscosity", f"{visc.name} (stress tau, {equations.stress or equations.momentum} gradient)"))
    continuity = continuity_pair = None
    if density:
        continuity = sum_scalar_terms([t.compile(ctx) for t in density])
        continuity_pair = sum_scalar_pairs([_both(t, ctx) for t in density])
        where = "wall particles only" if equations.density_terms == "walls" else "every particle"
        labels.append(("density", f"{' + '.join(t.name for t in density)} ({equations.continuity} gradient, {where})"))
    advection = advection_pair = None
    if fused:
        advection = _advection(fused, ctx, walls)
        advection_pair = _advection_pair(fused, ctx, walls)
        labels.append(("velocity filter", f"{' + '.join(f.name for f in fused)} (in dx/dt)"))
    return SchemeTerms(momentum, momentum_pair, stress, stress_pair, continuity, continuity_pair, advection, advection_pair, tuple(labels))


def _loop_notes(terms: SchemeTerms, equations: Equations, fused: Sequence[VelocityFilter]) -> list[str]:
    sums = ", ".join(f"{s.name}" + (f" -> d{s.rate_of}/dt" if s.rate_of else "") for s in equations.sums)
    notes = [f"sums {sums}"]
    notes.extend(f"{kind} {label}" for kind, label in terms.labels)
    if not terms.labels:
        notes.append("no other pair term in the scheme")
    return notes


def _advection(filters: Sequence[VelocityFilter], ctx: CompileContext, walls: bool) -> Any:
    """The velocity filters summed in the formulation's loop; wall particles are left out
    of the sums and keep ``v* = v_wall``."""
    term = sum_vector_terms([f.compile(ctx) for f in filters])
    return fluid_pairs_only(term, ctx.is_wall) if filters and walls else term


def _both(component: PairViscosity | VelocityFilter | DensityTerm, ctx: CompileContext) -> Any:
    """A pair term seen from both ends: the component's own two-sided form, or its
    one-sided term called from both ends."""
    if isinstance(component, PairViscosity):
        own = component.compile_pair_both(ctx)
        return own if own is not None else both_ends_vector(component.compile_pair(ctx))
    both = component.compile_both(ctx)
    if both is not None:
        return both
    if isinstance(component, VelocityFilter):
        return both_ends_vector(component.compile(ctx))
    return both_ends_scalar(component.compile(ctx))


def _advection_pair(filters: Sequence[VelocityFilter], ctx: CompileContext, walls: bool) -> Any:
    """:func:`_advection` seen from both ends of a pair."""
    pair = sum_vector_pairs([_both(f, ctx) for f in filters])
    return fluid_pairs_only_both(pair, ctx.is_wall) if filters and walls else pair


def _add_field(layout: Layout, spec: FieldSpec, dim: int, owner: Component) -> None:
    if spec.name in STANDARD_FIELDS or spec.name in CORE_FIELDS:
        raise ConfigError(
            [Problem(f"{owner.category} {owner.name!r} adds the field {spec.name!r}, which sphkit provides itself")]
        )
    try:
        layout.add(spec.name, spec.width(dim), evolved=spec.evolved, description=spec.description)
    except ValueError as exc:
        raise ConfigError([Problem(f"{owner.category} {owner.name!r}: {exc}")]) from None


def _check_reads(members: Sequence[Component], declared: dict[int, Fields], layout: Layout, corrected: bool) -> None:
    problems = []
    for c in members:
        for name in declared[id(c)].reads:
            if name in OPTIONAL_READS or name in layout or layout.resolve(name) != name:
                continue
            problems.append(
                Problem(
                    f"{c.category} {c.name!r} reads the particle field {name!r}, which no component of the scheme provides",
                    expected="a component that adds it (see `sphkit study explain`)",
                )
            )
    if problems:
        raise ConfigError(problems)


def _visible(names: Sequence[str], layout: Layout, corrected: bool) -> tuple[str, ...]:
    """Field names as a stage touches them: aliases resolved, absent optional fields dropped."""
    out = []
    for name in names:
        if name == "kd" and not corrected:
            continue
        if name == "kind" and "kind" not in layout:
            continue
        out.append(layout.resolve(name))
    return tuple(dict.fromkeys(out))


def _union(fields: Any) -> Fields:
    total = Fields()
    for f in fields:
        total |= f
    return total


def gravity_of(forces: Sequence[BodyForce], dim: int) -> np.ndarray:
    """The summed acceleration of the body forces, ``[3]`` (zeros beyond ``dim``)."""
    g = np.zeros(3)
    for force in forces:
        acc = tuple(float(a) for a in force.acceleration(dim))
        if len(acc) != dim:
            raise ConfigError([Problem(f"body force {force.name!r} gives {len(acc)} components in a {dim}D scene")])
        g[:dim] += acc
    return g


def _choose_boundary(boundaries: Sequence[Boundary], walls: bool) -> Boundary | None:
    if not walls:
        return None
    if not boundaries:
        raise ConfigError(
            [
                Problem(
                    "the scene has walls but the scheme names no boundary treatment",
                    path=("scheme", "boundaries"),
                    expected="one boundary component, e.g. dynamic_boundary or repulsive_wall",
                    found="[]",
                )
            ]
        )
    if len(boundaries) > 1:
        raise ConfigError(
            [
                Problem(
                    "a scheme takes one boundary treatment for the scene's walls",
                    path=("scheme", "boundaries"),
                    found=", ".join(b.name for b in boundaries),
                )
            ]
        )
    b = boundaries[0]
    if not isinstance(b, ParticleBoundary | ForceBoundary):
        raise ConfigError(
            [Problem(f"boundary {b.name!r} derives from neither ParticleBoundary nor ForceBoundary", path=("scheme", "boundaries"))]
        )
    return b

