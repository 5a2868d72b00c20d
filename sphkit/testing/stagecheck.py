"""What a stage of a rate evaluation actually reads and writes, measured.

The assembly derives each stage's ``reads`` and ``writes`` from the components'
declarations; :func:`measure_stage` finds out what the compiled loop really
touches, so a test (or the conformance kit) can compare the two:

- *writes*: each field in turn (of ``P``, and the kernel-correction data ``kd``)
  is filled with sentinel values and the stage run: the field is written if the
  sentinels do not survive; a rate is written if the random numbers the rate
  array was filled with change.
- *reads*: each field in turn is perturbed (by a relative 1e-3 and an absolute
  random offset, ``kind`` flipped between fluid and wall) and the stage run
  again; a field is read if any written value changes.

A read whose effect vanishes in the state given (e.g. a sound speed that enters
only for approaching pairs, when no pair approaches) is not seen; measure on a
generic state (random velocities, perturbed densities).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from sphkit.contract.components import rate
from sphkit.contract.jit import threads_for_pairs
from sphkit.engine.stages import Buffers, PostStep, Stage
from sphkit.numerics.state import Layout


@dataclass(frozen=True)
class Touched:
    """The fields a stage was seen to read and write (rates as ``d<name>/dt``)."""

    reads: frozenset[str]
    writes: frozenset[str]


def _fields(layout: Layout) -> list[tuple[str, slice]]:
    return [(c.name, c.slice) for c in layout.columns.values()]


def _outputs(b: Buffers) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return b.P.copy(), b.R.copy(), b.kd.copy()


def _run(step: Stage | PostStep, b: Buffers) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    with threads_for_pairs(int(b.indices.size)):  # as a simulation would run the stage
        step.run(b)
    return _outputs(b)


def _copy(b: Buffers, P: np.ndarray, R: np.ndarray, kd: np.ndarray) -> Buffers:
    return replace(b, P=P.copy(), R=R.copy(), kd=kd.copy(), fallbacks=b.fallbacks.copy())


def measure_stage(step: Stage | PostStep, layout: Layout, buffers: Buffers, seed: int = 0) -> Touched:
    """Run ``step`` on copies of ``buffers`` and return what it read and wrote.

    ``buffers`` holds a valid state (as after a rate evaluation); it is not changed.
    """
    rng = np.random.default_rng(seed)
    P0, kd0 = buffers.P.copy(), buffers.kd.copy()
    R0 = rng.uniform(-1.0, 1.0, size=buffers.R.shape)
    base = _run(step, _copy(buffers, P0, R0, kd0))
    fields = _fields(layout)
    evolved = [c for c in layout.columns.values() if c.evolved]

    # a field is written if a sentinel put into it does not survive the stage
    writes: set[str] = set()
    for name, sl in fields:
        P = P0.copy()
        P[:, sl] = _sentinel(name, P[:, sl], rng)
        out = _run(step, _copy(buffers, P, R0, kd0))
        if not np.array_equal(out[0][:, sl], P[:, sl]):
            writes.add(name)
    for c in evolved:
        if not np.array_equal(base[1][:, c.slice], R0[:, c.slice]):
            writes.add(rate(c.name))
    if kd0.size:
        kd = rng.uniform(-1.0, 1.0, size=kd0.shape)
        if not np.array_equal(_run(step, _copy(buffers, P0, R0, kd))[2], kd):
            writes.add("kd")

    def changed(out: tuple[np.ndarray, np.ndarray, np.ndarray], skip: str | None) -> bool:
        for name, sl in fields:
            if name != skip and name in writes and not np.array_equal(out[0][:, sl], base[0][:, sl]):
                return True
        for c in evolved:
            if rate(c.name) in writes and not np.array_equal(out[1][:, c.slice], base[1][:, c.slice]):
                return True
        return skip != "kd" and "kd" in writes and not np.array_equal(out[2], base[2])

    reads: set[str] = set()
    for name, sl in fields:
        P = P0.copy()
        block = P[:, sl]
        if name == "kind":
            block[:] = np.where(block != 0.0, 0.0, 1.0)
        else:
            block *= 1.0 + 1e-3 * rng.uniform(-1.0, 1.0, size=block.shape)
            block += 1e-3 * (np.abs(block).mean() + 1.0) * rng.uniform(-1.0, 1.0, size=block.shape)
        P[:, sl] = block
        if changed(_run(step, _copy(buffers, P, R0, kd0)), None):
            reads.add(name)
    if kd0.size:
        kd = kd0 * (1.0 + 1e-3 * rng.uniform(-1.0, 1.0, size=kd0.shape))
        if changed(_run(step, _copy(buffers, P0, R0, kd)), "kd"):
            reads.add("kd")
    return Touched(frozenset(reads), frozenset(writes))


def _sentinel(name: str, block: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    if name == "kind":
        return np.where(block != 0.0, 0.0, 1.0)
    return block * (1.0 + 0.5 * rng.uniform(0.1, 1.0, size=block.shape)) + rng.uniform(0.1, 1.0, size=block.shape)


def stage_discrepancies(step: Stage | PostStep, layout: Layout, buffers: Buffers, seed: int = 0) -> list[str]:
    """Differences between what ``step`` declares and what it touches (empty when they agree)."""
    seen = measure_stage(step, layout, buffers, seed)
    # (a stage that adds to a rate changes it: measured as a write)
    declared_reads, declared_writes = set(step.reads), {*step.writes, *getattr(step, "adds_to", ())}
    out = []
    for label, declared, measured in (("reads", declared_reads, seen.reads), ("writes", declared_writes, seen.writes)):
        if measured - declared:
            out.append(f"{step.name}: {label} {sorted(measured - declared)} but does not declare it")
        if declared - measured:
            out.append(f"{step.name}: declares it {label} {sorted(declared - measured)} but does not")
    return out
