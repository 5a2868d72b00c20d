"""Checks across fields and against physics, made on each resolved case before anything runs.

The schema (:mod:`sphkit.study.model`) and each component's ``Params`` check
one value at a time. The checks here need several values at once, or the scene
itself:

* the smoothing length must not be below the particle spacing (``h_factor >= 1``);
* the kernel must be defined in the scene's dimension;
* a kernel correction needs enough neighbours in the kernel's support to fit
  its (first-order) correction: at least ``dim + 1`` expected, or what the
  component asks for with ``required_neighbours(dim)``;
* the equation of state must give a finite, positive sound speed at the
  scene's reference density;
* the scene's particles must have finite positions and positive, finite
  densities and masses, and there must be at least two of them (a particle alone
  has no neighbour in its kernel's support: no SPH sum);
* a scene with walls needs a boundary treatment, and the corrections, viscosity
  and boundaries must be of classes the assembly knows: the assembly's own sorting
  of the parts (:func:`sphkit.engine.assembly.check_parts`, what ``run`` refuses) is asked;
* the memory a case needs must fit in the machine's (an estimate, from the
  particle count: :func:`estimate_memory`).

A scene is asked for its dimension (class attribute ``dimension``) and particle
count (method ``estimate_particles()``) when it has them, so that a study too
large for the machine is refused without building it; otherwise it is built
(once per distinct scene). Each distinct scene, component and combination of
parts is looked at once per study (a sweep of 10^5 cases costs 10^5 look-ups,
not 10^5 instantiations). Every finding names the key path it is about;
:mod:`sphkit.study.load` places it at the line that wrote the value.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Sequence
from typing import Any
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from sphkit.contract.components import Component, KernelCorrection
from sphkit.contract.errors import ConfigError, Problem, SphkitError
from sphkit.contract.registry import Registry
from sphkit.contract.scene import SceneSetup
from sphkit.study.cases import Case
from sphkit.study.diagnostics import KeyPath
from sphkit.study.model import ComponentSpec
from sphkit.study.specs import instantiate, scheme_parts

__all__ = [
    "CheckMemo",
    "Finding",
    "SceneFacts",
    "bytes_per_particle",
    "check_case",
    "check_cases",
    "check_concurrent_memory",
    "estimate_memory",
    "format_bytes",
    "machine_memory",
    "max_cases",
]

#: Set to a number of bytes (``8G``, ``512M`` allowed) to check memory against it instead of
#: the machine's physical memory.
MEMORY_ENV = "SPHKIT_MEMORY_LIMIT"
#: What one worker process needs besides its particles (interpreter, numpy, numba, compiled code).
PROCESS_OVERHEAD = 300 * 2**20
#: A scene that can estimate its particle count is not built by the checks when this many bytes
#: per particle would exceed the memory (a case needs more than that per particle anyway).
BUILD_BYTES_PER_PARTICLE = 1000
#: Smallest accepted ratio of smoothing length to particle spacing.
MIN_H_FACTOR = 1.0
#: Memory a case takes while a study is validated (its resolved configuration, its checks:
#: about 11 KiB each at the peak of a 10^5-case sweep), with a margin.
VALIDATION_BYTES_PER_CASE = 16 * 2**10
#: The most cases of one study when the machine's memory is unknown.
MAX_CASES_UNKNOWN_MEMORY = 1_000_000


@dataclass(frozen=True)
class Finding:
    """A problem of one case: the key path of its resolved configuration
    (``("scheme", "h_factor")``) it is about, and the words."""

    case: Case
    path: KeyPath
    message: str
    expected: str | None = None
    found: str | None = None
    #: Findings with the same ``merge`` key are one problem naming all their cases
    #: (``{cases}`` in the message stands for the case names).
    merge: str | None = None


@dataclass
class SceneFacts:
    """What the checks know about a case's scene."""

    dim: int | None = None
    n: int | None = None
    rho0: float | None = None
    spacing: float | None = None
    #: Whether the scene has walls (``None``: not built, unknown).
    walls: bool | None = None
    problems: list[tuple[KeyPath, str, str | None]] = field(default_factory=list)


@dataclass
class CheckMemo:
    """What the checks of one study have looked at already: scenes by their spec,
    components by category and spec, the machine's memory, the assembly's verdicts."""

    scenes: dict[str, SceneFacts] = field(default_factory=dict)
    #: By category and spec object (the cases of a study share their spec objects; each
    #: entry holds its spec, so that the id stays its own while the memo lives).
    components: dict[tuple[str, int], tuple[ComponentSpec, Component | SphkitError]] = field(default_factory=dict)
    sound_speeds: dict[tuple[int, float], tuple[ComponentSpec, float | str | None]] = field(default_factory=dict)
    assembly: dict[tuple[int, ...], tuple[Any, list[Problem]]] = field(default_factory=dict)

    def component(self, registry: Registry, category: str, spec: ComponentSpec) -> Component:
        """``instantiate(registry, category, spec)``, once per spec; raises its SphkitError."""
        key = (category, id(spec))
        if key not in self.components:
            try:
                self.components[key] = (spec, instantiate(registry, category, spec))
            except SphkitError as exc:
                self.components[key] = (spec, exc)
        found = self.components[key][1]
        if isinstance(found, SphkitError):
            raise found
        return found

    @cached_property
    def memory(self) -> int | None:
        """:func:`machine_memory`, asked once."""
        return machine_memory()


# -- memory -----------------------------------------------------------------------------


def machine_memory() -> int | None:
    """Bytes of physical memory (or ``SPHKIT_MEMORY_LIMIT``), ``None`` if unknown."""
    raw = os.environ.get(MEMORY_ENV, "").strip()
    if raw:
        units = {"K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}
        scale = units.get(raw[-1].upper(), 1)
        try:
            return int(float(raw[:-1] if scale != 1 else raw) * scale)
        except ValueError:
            raise SphkitError(f"{MEMORY_ENV}={raw!r} is not a number of bytes (e.g. 8G, 512M)") from None
    try:
        return int(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def max_cases() -> tuple[int, str]:
    """The most cases one study may have, and why: as many as validating them fits in half
    of the machine's memory (each is resolved and checked before anything runs; 10^5 take
    seconds), or :data:`MAX_CASES_UNKNOWN_MEMORY` on a machine that does not say."""
    memory = machine_memory()
    if memory is None:
        return MAX_CASES_UNKNOWN_MEMORY, "the most sphkit validates on a machine whose memory it cannot tell"
    limit = max(1, memory // 2 // VALIDATION_BYTES_PER_CASE)
    of = f"the {format_bytes(memory)} of {MEMORY_ENV}" if os.environ.get(MEMORY_ENV, "").strip() else f"this machine's {format_bytes(memory)}"
    return limit, (
        f"validating a case takes about {format_bytes(VALIDATION_BYTES_PER_CASE)} of memory, and {limit:,} cases "
        f"fill half of {of}"
    )


def format_bytes(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(n) < 1024 or unit == "PiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    return f"{n:.1f} PiB"  # pragma: no cover


def _ball(dim: int, radius: float) -> float:
    """Volume of a ``dim``-ball of ``radius`` (in units of the spacing: a neighbour count)."""
    return {1: 2.0 * radius, 2: math.pi * radius**2, 3: 4.0 / 3.0 * math.pi * radius**3}.get(dim, radius**dim)


def expected_neighbours(dim: int, support: float, h_factor: float) -> float:
    """Particles expected inside the support of a particle (itself excluded) on a
    cloud of unit spacing: the support's volume minus one."""
    return _ball(dim, support * h_factor) - 1.0


def bytes_per_particle(
    dim: int, support: float, h_factor: float, skin: float, n_outputs: int, n_particles: int | None = None
) -> int:
    """Bytes one particle of a case needs, roughly.

    The state and rate arrays (position, velocity, density, mass, pressure,
    sound speed, filtered velocity, velocity gradient and stress: about
    ``3 dim + 4 + 2 dim^2`` columns) in four copies (state, rates and the
    integrator's stages), the kernel-correction data, the neighbour list (``int32``
    per pair, the search radius grown by the skin, and never more than the
    ``n_particles`` of the scene: a support larger than the scene holds them all)
    and the snapshots kept in memory until they are written; times 1.5 for
    temporaries.
    """
    columns = 3 * dim + 4 + 2 * dim * dim
    state = 8 * columns * 4
    corrections = 8 * (1 + dim + dim * dim)
    pairs = _ball(dim, (support + skin) * h_factor)
    if n_particles is not None:
        pairs = min(pairs, float(n_particles))
    neighbours = 4 * pairs * 2  # indices, and the same again while a list is rebuilt
    snapshots = 8 * (2 * dim + 3) * (n_outputs + 2)
    return int(1.5 * (state + corrections + neighbours + snapshots))


def estimate_memory(case: Case, n_particles: int, dim: int, support: float) -> int:
    """Bytes a case with ``n_particles`` needs (see :func:`bytes_per_particle`)."""
    s = case.scheme
    per = bytes_per_particle(dim, support, s.h_factor, s.neighbours.skin, len(case.run.output_times), n_particles)
    return int(n_particles) * per


# -- the checks ----------------------------------------------------------------------------


def scene_facts(case: Case, registry: Registry, cache: dict[str, SceneFacts] | None = None) -> SceneFacts:
    """Dimension, particle count and reference density of a case's scene, and the
    problems of its particles (building the scene unless it can estimate)."""

    key = repr(case.scene)
    if cache is not None and key in cache:
        return cache[key]
    facts = SceneFacts()
    try:
        scene = instantiate(registry, "scene", case.scene)
    except SphkitError as exc:
        facts.problems.append(((), f"the scene cannot be created: {exc}", None))
        return _store(cache, key, facts)
    facts.dim = getattr(scene, "dimension", None)
    rho0 = getattr(scene.params, "rho0", None)
    facts.rho0 = float(rho0) if isinstance(rho0, int | float) else None
    estimate = getattr(scene, "estimate_particles", None)
    if callable(estimate):
        try:
            facts.n = int(estimate())
        except Exception:  # noqa: BLE001 - an estimate is only a shortcut
            facts.n = None
    if facts.dim is not None and facts.n is not None:
        memory = machine_memory()
        if memory is not None and facts.n * BUILD_BYTES_PER_PARTICLE > memory:
            return _store(cache, key, facts)  # too large to build just to look at it
    build = getattr(scene, "build", None)
    if not callable(build):
        return _store(cache, key, facts)  # not a scene that can be checked
    try:
        setup = build()
    except NotImplementedError:
        return _store(cache, key, facts)
    except ConfigError as exc:
        for p in exc.problems:
            facts.problems.append(((), f"the scene cannot be built: {p.message}", p.expected))
        return _store(cache, key, facts)
    except SphkitError as exc:
        facts.problems.append(((), f"the scene cannot be built: {exc}", None))
        return _store(cache, key, facts)
    except MemoryError:
        facts.problems.append(((), "the scene cannot be built: out of memory", "fewer particles"))
        return _store(cache, key, facts)
    except Exception as exc:  # noqa: BLE001 - a plugin's scene may fail in any way
        facts.problems.append(((), f"the scene cannot be built: {type(exc).__name__}: {exc}", None))
        return _store(cache, key, facts)
    facts.dim = int(setup.dim)
    facts.n = int(setup.n)
    facts.rho0 = float(setup.rho0)
    facts.spacing = float(setup.spacing)
    facts.walls = setup.walls is not None
    facts.problems += _particle_problems(setup)
    return _store(cache, key, facts)


def _store(cache: dict[str, SceneFacts] | None, key: str, facts: SceneFacts) -> SceneFacts:
    if cache is not None:
        cache[key] = facts
    return facts


def _particle_problems(setup: SceneSetup) -> list[tuple[KeyPath, str, str | None]]:
    out: list[tuple[KeyPath, str, str | None]] = []
    if setup.n == 0:
        out.append(((), "the scene has no particles", "a layout that places at least one particle"))
        return out
    if setup.n == 1:
        out.append(
            (
                (),
                "the scene has a single particle: it has no neighbour inside its kernel's support, so "
                "there is no SPH sum to take (a body smaller than the particle spacing?)",
                "a scene of at least two particles: a larger body or a finer spacing",
            )
        )
    if not (math.isfinite(setup.rho0) and setup.rho0 > 0):
        out.append(((), f"the reference density rho0 = {setup.rho0!r} is not a positive number", "rho0 > 0"))
    if not (math.isfinite(setup.spacing) and setup.spacing > 0):
        out.append(((), f"the particle spacing {setup.spacing!r} is not a positive number", "spacing > 0"))
    for name, values, positive in (("positions", setup.x, False), ("densities", setup.rho, True), ("masses", setup.m, True)):
        values = np.asarray(values)
        if not np.all(np.isfinite(values)):
            out.append(((), f"the scene's particle {name} contain NaN or Inf", f"finite {name}"))
        elif positive and not np.all(values > 0):
            out.append(((), f"the scene's particle {name} are not all positive (min {float(values.min())!r})", f"{name} > 0"))
    return out


def check_case(case: Case, registry: Registry, memo: CheckMemo | None = None) -> list[Finding]:
    """Every cross-field and physical problem of one resolved case."""
    return [
        Finding(f.case, f.path, f.message.replace("{cases}", f"case '{case.id}'"), f.expected, f.found)
        if f.merge
        else f
        for f in _check_case(case, registry, memo or CheckMemo())
    ]


def _assembly_refusals(case: Case, facts: SceneFacts, registry: Registry, memo: CheckMemo) -> list[Finding]:
    """What the assembly refuses in this combination of parts and scene (walls without a
    boundary treatment, two treatments, parts of classes it cannot place), asked of the
    assembly itself: ``run`` refuses exactly this. Correction order is :func:`_correction_order`'s."""
    from sphkit.engine.assembly import check_parts  # the engine: imported when a scene was built

    if facts.walls is None:
        return []
    s = case.scheme
    specs = (s.kernel, s.eos, s.formulation, s.viscosity, *s.corrections, None, *s.boundaries, None, *s.body_forces)
    key = (int(facts.walls), *map(id, specs))
    if key not in memo.assembly:
        try:
            parts = scheme_parts(registry, s, memo.component)
        except SphkitError:
            memo.assembly[key] = (specs, [])  # a component that cannot be created: the schema checks say why
        else:
            try:
                check_parts(parts, facts.walls)
                memo.assembly[key] = (specs, [])
            except ConfigError as exc:
                memo.assembly[key] = (specs, [p for p in exc.problems if not _about_order(p)])
    return [Finding(case, p.path or ("scheme",), p.message, p.expected, p.found) for p in memo.assembly[key][1]]


def _about_order(problem: Problem) -> bool:
    path = problem.path
    return len(path) == 3 and path[:2] == ("scheme", "corrections") and isinstance(path[2], int) and "requires" in problem.message


def _correction_order(case: Case, registry: Registry) -> list[Finding]:
    """Each correction's ``requires_before``: the names that must come earlier in the list."""
    out = []
    names = [spec.name for spec in case.scheme.corrections]
    for index, spec in enumerate(case.scheme.corrections):
        try:
            cls = registry.get("correction", spec.name)
        except SphkitError:
            continue  # reported by the schema checks
        missing = [name for name in getattr(cls, "requires_before", ()) if name not in names[:index]]
        if missing:
            out.append(
                Finding(
                    case,
                    ("scheme", "corrections", index),
                    f"'{spec.name}' requires {', '.join(repr(m) for m in missing)} before it in the list "
                    "(its consistency holds only at the end of that chain)",
                    expected=f"[{', '.join([*missing, spec.name])}, ...]",
                    found=f"[{', '.join(names)}]",
                )
            )
    return out


def _check_case(case: Case, registry: Registry, memo: CheckMemo) -> list[Finding]:

    out: list[Finding] = []
    s = case.scheme
    hf = float(s.h_factor)
    if hf < MIN_H_FACTOR:
        out.append(
            Finding(
                case,
                ("scheme", "h_factor"),
                f"h = {hf:g} x the particle spacing is below the spacing: a particle would hardly see its "
                "neighbours and the kernel sums would not approximate integrals",
                expected=f"h_factor >= {MIN_H_FACTOR:g} (1.2 to 1.5 is usual)",
                found=repr(hf),
            )
        )
    facts = scene_facts(case, registry, memo.scenes)
    for path, message, expected in facts.problems:
        out.append(Finding(case, ("scene",) + path, message, expected))
    try:
        kernel = memo.component(registry, "kernel", s.kernel)
    except SphkitError:
        return out  # reported by the schema checks
    dim = facts.dim
    if dim is not None and dim not in tuple(getattr(kernel, "dimensions", (1, 2, 3))):
        out.append(
            Finding(
                case,
                ("scheme", "kernel"),
                f"the kernel '{kernel.name}' is not defined in {dim} dimensions, and the scene is {dim}D",
                expected=f"a kernel defined in {dim}D (this one: {', '.join(f'{d}D' for d in kernel.dimensions)})",
                found=kernel.name,
            )
        )
    out += _correction_order(case, registry)
    out += _assembly_refusals(case, facts, registry, memo)
    support = float(kernel.support)
    if dim is not None:
        have = expected_neighbours(dim, support, hf)
        for index, spec in enumerate(s.corrections):
            try:
                correction = memo.component(registry, "correction", spec)
            except SphkitError:
                continue
            required = getattr(correction, "required_neighbours", None)
            if callable(required):
                need = float(required(dim))
            elif isinstance(correction, KernelCorrection):
                need = float(dim + 1)  # a first-order fit in dim dimensions
            else:
                continue
            if facts.n is not None and facts.n > 1 and facts.n - 1 < need:  # no h_factor gives more neighbours
                out.append(
                    Finding(
                        case,
                        ("scheme", "corrections", index),
                        f"'{spec.name}' needs at least {need:g} neighbours in the kernel's support, but the scene has "
                        f"only {facts.n} particles: its correction matrix would be singular",
                        expected=f"a scene of more than {need:g} particles",
                        found=f"{facts.n} particles",
                    )
                )
            elif have < need and (facts.n is None or facts.n > 1):
                out.append(
                    Finding(
                        case,
                        ("scheme", "corrections", index),
                        f"'{spec.name}' needs at least {need:g} neighbours in the kernel's support, but with "
                        f"h_factor {hf:g} and the support of '{kernel.name}' ({support:g} h) a particle of this "
                        f"{dim}D scene has about {max(have, 0.0):.1f}: its correction matrix would be singular",
                        expected=f"a larger h_factor (at least {_min_h_factor(dim, support, need):.2f})",
                        found=f"h_factor {hf:g}",
                    )
                )
    rho0 = facts.rho0
    if rho0 is not None and math.isfinite(rho0) and rho0 > 0:
        c0 = _sound_speed(s.eos, rho0, registry, memo)
        if isinstance(c0, str):
            out.append(Finding(case, ("scheme", "eos"), f"the equation of state fails at rho0 = {rho0:g}: {c0}"))
            c0 = None
        if c0 is not None and math.isfinite(c0) and c0 > 0 and facts.spacing:
            out += _step_count(case, hf * facts.spacing, c0)
        if c0 is not None and not (math.isfinite(c0) and c0 > 0):
            out.append(
                Finding(
                    case,
                    ("scheme", "eos"),
                    f"the equation of state gives the sound speed c0 = {c0!r} at rho0 = {rho0:g}: the time step "
                    "and the pressure waves need a finite, positive sound speed",
                    expected="parameters giving c0 > 0",
                    found=repr(c0),
                )
            )
    if s.timestep.mode == "fixed":
        out += _step_count(case, None, None)
    memory = memo.memory
    if memory is not None and facts.n is not None and dim is not None:
        need_bytes = estimate_memory(case, facts.n, dim, support) + PROCESS_OVERHEAD
        if need_bytes > memory:
            out.append(
                Finding(
                    case,
                    ("scene",),
                    "{cases} needs about " + f"{format_bytes(need_bytes)} of memory ({facts.n} particles), "
                    f"more than this machine's {format_bytes(memory)}",
                    expected="fewer particles (a coarser layout), or a machine with more memory",
                    found=f"{facts.n} particles, about {format_bytes(need_bytes)}",
                    merge=f"memory:{need_bytes}",
                )
            )
    return out


def _sound_speed(eos: ComponentSpec, rho0: float, registry: Registry, memo: CheckMemo) -> float | str | None:
    """The EOS's sound speed at ``rho0``; ``None`` if it cannot tell (or cannot be created:
    the schema checks say why), the failure in words if it fails."""
    key = (id(eos), rho0)
    if key not in memo.sound_speeds:
        try:
            c0: float | str | None = float(memo.component(registry, "eos", eos).reference_sound_speed(rho0))
        except (SphkitError, NotImplementedError):
            c0 = None
        except Exception as exc:  # noqa: BLE001 - a plugin's EOS may fail in any way
            c0 = f"{type(exc).__name__}: {exc}"
        memo.sound_speeds[key] = (eos, c0)
    return memo.sound_speeds[key][1]


def _step_count(case: Case, h: float | None, c0: float | None) -> list[Finding]:
    """A case that cannot reach ``t_end`` within ``run.max_steps``: with a fixed step,
    ``t_end / dt`` steps; adaptive (given ``h`` and ``c0``), at least ``t_end`` over twice
    the acoustic step ``cfl h / c0`` (the step is never larger than that by more, even
    where the fluid is rarefied), capped by ``dt_max``."""
    run, ts = case.run, case.scheme.timestep
    if ts.mode == "fixed":
        assert ts.dt is not None
        steps, path = run.t_end / ts.dt, ("scheme", "timestep", "dt")
        how = f"the fixed step dt = {ts.dt:g} s takes {steps:.3g} steps"
    elif h is not None and c0 is not None:
        dt = min(2.0 * ts.cfl * h / c0, ts.dt_max or math.inf)
        steps, path = run.t_end / dt, ("run", "t_end")
        how = f"the acoustic step (cfl {ts.cfl:g}, h = {h:.3g} m, c0 = {c0:.3g} m/s) takes at least {steps:.3g} steps"
    else:
        return []
    if steps <= run.max_steps:
        return []
    return [
        Finding(
            case,
            path,
            f"t_end = {run.t_end:g} s cannot be reached: {how}, more than run.max_steps = {run.max_steps:,}",
            expected="a shorter t_end, a larger time step, or a larger run.max_steps",
            found=f"{steps:.3g} steps",
        )
    ]


def _min_h_factor(dim: int, support: float, need: float) -> float:
    """The smallest h_factor giving ``need`` expected neighbours."""
    lo, hi = 0.0, 10.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if expected_neighbours(dim, support, mid) >= need:
            hi = mid
        else:
            lo = mid
    return hi


def check_cases(cases: Iterable[Case], registry: Registry) -> list[Finding]:
    """:func:`check_case` for every case (each distinct scene built once)."""
    memo = CheckMemo()
    out: list[Finding] = []
    merged: dict[tuple[KeyPath, str], list[Finding]] = {}
    for case in cases:
        for finding in _check_case(case, registry, memo):
            if finding.merge is None:
                out.append(finding)
                continue
            key = (finding.path, finding.merge)
            if key not in merged:
                merged[key] = []
                out.append(finding)
            merged[key].append(finding)
    for index, finding in enumerate(out):
        group = merged.get((finding.path, finding.merge or "")) if finding.merge else None
        if group:
            ids = [f"'{f.case.id}'" for f in group]
            shown = ", ".join(ids[:5]) + (f" and {len(ids) - 5:,} more" if len(ids) > 5 else "")
            names = f"case {ids[0]}" if len(ids) == 1 else f"each of the cases {shown}"
            out[index] = Finding(finding.case, finding.path, finding.message.replace("{cases}", names), finding.expected, finding.found)
    return out


def check_concurrent_memory(cases: Sequence[Case], slots: int, registry: Registry) -> None:
    """Refuse to run ``slots`` of ``cases`` at once if the largest of them would not fit in memory.

    Raises
    ------
    ConfigError
        With the estimate, the machine's memory and a number of workers that fits.
    """

    memory = machine_memory()
    if memory is None or slots <= 1:
        return
    memo = CheckMemo()
    estimates = []
    for case in cases:
        facts = scene_facts(case, registry, memo.scenes)
        if facts.n is None or facts.dim is None:
            continue
        try:
            support = float(memo.component(registry, "kernel", case.scheme.kernel).support)
        except SphkitError:
            continue
        estimates.append(estimate_memory(case, facts.n, facts.dim, support) + PROCESS_OVERHEAD)
    estimates.sort(reverse=True)
    total = sum(estimates[:slots])
    if total > memory:
        fits = 0
        while fits < len(estimates) and sum(estimates[: fits + 1]) <= memory:
            fits += 1
        raise ConfigError(
            [
                Problem(
                    f"running {slots} cases at once needs about {format_bytes(total)} of memory, more than this "
                    f"machine's {format_bytes(memory)}",
                    expected=f"--workers {max(1, fits)} or fewer",
                    found=f"{slots} workers",
                )
            ]
        )
