"""A loop that visits every pair of neighbours once and adds to both ends.

A formulation written as a gather loop (for each particle, for each neighbour) evaluates
every pair twice: the separation, the kernel (corrected: from both sides) and every
pair term. :func:`pairwise_loop` builds the loop that evaluates each unordered pair
``i <= j`` once and adds its contributions to the sums of ``i`` and of ``j``. On the
elliptical drop of the speed benchmark this halves the cost of a rate evaluation (see
docs/benchmarks.md); results differ from the gather loop's by the order of the sums
(round-off).

Threads. The particles are split into contiguous chunks, one per thread of the call. A
pair whose two ends are in the chunk being worked on is added to the shared sums
directly (no other thread writes there); the end of a pair that lies in a later chunk
goes to the chunk's own spill buffer, added in the final pass. Particles are in spatial
order (``sphkit.numerics.neighbours.spatial_order``), so few pairs cross chunks: one thread
pays nothing, two threads pay a spill buffer of the upper half of the rows.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol

import numba
import numpy as np

from sphkit.contract.jit import PARTICLE_LOOPS_PARALLEL_FROM, njit, njit_parallel, njit_particles, prange

if TYPE_CHECKING:
    from sphkit.contract.components import ParticleFunction, Separation


class PairAccumulator(Protocol):
    """``body(P, kd, i, j, rx, ry, rz, r, h, S, T, tj) -> None``: add a pair's contributions
    to ``S[i, :width]`` (those of ``i``) and ``T[tj, :width]`` (those of ``j``)."""

    def __call__(
        self, P: np.ndarray, kd: np.ndarray, i: int, j: int, rx: float, ry: float, rz: float, r: float, h: float,
        S: np.ndarray, T: np.ndarray, tj: np.int64, /,
    ) -> None: ...


class RowFinish(Protocol):
    """``finish(P, R, kd, i, s, work) -> None``: write row ``i`` of the rates from its sums ``s``."""

    def __call__(self, P: np.ndarray, R: np.ndarray, kd: np.ndarray, i: int, s: np.ndarray, work: np.ndarray, /) -> None: ...


class RatesFunction(Protocol):
    """``rates(P, R, offsets, indices, kd, h) -> float``: a rate evaluation's loop over the
    pairs, writing ``R``; it returns PySPH's time-step signal when it measures it, else 0."""

    def __call__(
        self, P: np.ndarray, R: np.ndarray, offsets: np.ndarray, indices: np.ndarray, kd: np.ndarray, h: float, /
    ) -> float: ...


def prepare_pass(prepare: ParticleFunction | None) -> Any:
    """``prepare_all(P)``: ``prepare(P, i)`` for every particle (in parallel from
    :data:`~sphkit.contract.jit.PARTICLE_LOOPS_PARALLEL_FROM` particles), or nothing; inlined into
    a particle or pair loop, which then needs no pass of its own."""
    has_prepare = prepare is not None
    prep = prepare if prepare is not None else _nothing
    parallel_from = PARTICLE_LOOPS_PARALLEL_FROM

    @njit(inline="always")
    def prepare_all(P: np.ndarray) -> None:
        if has_prepare:
            n = P.shape[0]
            if n >= parallel_from:
                for i in prange(n):
                    prep(P, i)
            else:
                for i in range(n):
                    prep(P, i)

    return prepare_all


def approach_signal(approach: tuple[int, int] | None) -> Any:
    """``signal(P, i, j, rx, ry, rz, r2, best) -> best``: the running maximum of PySPH's
    time-step signal ``|v_ij . r_ij| / r_ij^2`` with the pair ``i, j`` (``approach`` is
    ``(column of v, dimension)``; coincident particles are left out)."""
    ov, dim = (int(a) for a in approach) if approach is not None else (0, 1)

    @njit(inline="always")
    def signal(P: np.ndarray, i: int, j: int, rx: float, ry: float, rz: float, r2: float, best: float) -> float:
        vr = (P[i, ov] - P[j, ov]) * rx
        if dim > 1:
            vr += (P[i, ov + 1] - P[j, ov + 1]) * ry
        if dim > 2:
            vr += (P[i, ov + 2] - P[j, ov + 2]) * rz
        if abs(vr) > best * r2 and r2 > 1e-12:
            return abs(vr) / r2
        return best

    return signal


def pairwise_loop(
    body: PairAccumulator,
    width: int,
    finish: RowFinish,
    separation: Separation,
    cut: float,
    prepare: ParticleFunction | None = None,
    scratch: int = 0,
    approach: tuple[int, int] | None = None,
) -> RatesFunction:
    """``rates(P, R, offsets, indices, kd, h) -> float`` that visits every listed pair
    ``i <= j`` closer than ``cut * h`` once: a compiled loop, called with the calling
    thread's numba thread count (one chunk of particles per thread).

    Parameters
    ----------
    body
        ``body(P, kd, i, j, rx, ry, rz, r, h, S, T, tj)`` adds the pair's contributions
        to the sums of ``i`` into ``S[i, :width]`` and those of ``j`` into
        ``T[tj, :width]``, with ``(rx, ry, rz) = x_i - x_j``. For the particle itself
        (``j == i``, ``r = 0``) ``T[tj]`` is scratch, discarded. (Rows are passed as
        array and index, not as views: a view per pair costs a reference count.)
    width
        Number of sums per particle.
    finish
        ``finish(P, R, kd, i, s, work)``: write row ``i`` of the rates (or whatever the
        loop's second argument is) from its sums ``s`` (a float array of ``width``);
        ``work`` is a scratch float array of ``scratch`` elements.
    separation
        The scheme's ``separation(P, i, j) -> (rx, ry, rz, r)``.
    cut
        Support radius in units of ``h``; listed pairs farther apart are in the skin.
    prepare
        Optional ``prepare(P, i)`` run for every particle before the pairs (per-particle
        quantities the pairs read, such as ``p / rho^2``).
    scratch
        Size of ``finish``'s scratch array.
    approach
        ``(column of the velocity, dimension)``: then ``rates`` also returns the largest
        ``|v_ij . r_ij| / r_ij^2`` over the pairs (PySPH's time-step signal, see
        :mod:`sphkit.numerics.timestep`), at no extra pass over the pairs; without, it returns 0.
    """
    prepare_all = prepare_pass(prepare)
    # the per-particle passes before and after the pairs run on one thread below this
    # (a parallel region costs more to start than they take, see sphkit.contract.jit)
    parallel_from = PARTICLE_LOOPS_PARALLEL_FROM
    work_size = max(1, int(scratch))
    observe = approach is not None
    signal = approach_signal(approach)

    @njit_parallel
    def loop(
        P: np.ndarray, R: np.ndarray, offsets: np.ndarray, indices: np.ndarray, kd: np.ndarray, h: float, chunks: int
    ) -> float:
        n = P.shape[0]
        cut2 = (cut * h) * (cut * h)  # the kernels return 0 at r >= cut * h themselves
        prepare_all(P)
        sums = np.empty((n, width))
        spill = np.empty((chunks - 1, n, width))
        discard = np.empty((chunks, width))  # j's share of the pair of a particle with itself
        fastest = np.zeros(chunks)
        for t in prange(chunks):
            lo = t * n // chunks
            hi = (t + 1) * n // chunks
            own_spill = spill[t] if t < chunks - 1 else sums
            for i in range(lo, hi):
                for c in range(width):
                    sums[i, c] = 0.0
            if t < chunks - 1:
                for i in range(hi, n):
                    for c in range(width):
                        spill[t, i, c] = 0.0
            best = 0.0
            for i in range(lo, hi):
                for k in range(offsets[i], offsets[i + 1]):
                    j = indices[k]  # j >= i: the upper half of the list
                    rx, ry, rz, r = separation(P, i, j)
                    r2 = rx * rx + ry * ry + rz * rz
                    if r2 >= cut2:
                        continue  # in the neighbour list's skin (tested before r is used: no root)
                    if observe and j != i:
                        best = signal(P, i, j, rx, ry, rz, r2, best)
                    # where j's share goes: scratch for the particle itself, the shared sums
                    # within the chunk, the chunk's spill beyond it (one call: body inlines once)
                    # (rows as int64 on every branch: the loop index may be unsigned, and numba
                    # unifies signed and unsigned integers to a float)
                    if j == i:
                        dest_of_j = discard
                        row_of_j = np.int64(t)
                    elif j < hi:
                        dest_of_j = sums
                        row_of_j = np.int64(j)
                    else:
                        dest_of_j = own_spill
                        row_of_j = np.int64(j)
                    body(P, kd, i, j, rx, ry, rz, r, h, sums, dest_of_j, row_of_j)
            fastest[t] = best
        if n >= parallel_from:
            blocks = 64
            for b in prange(blocks):
                work = np.empty(work_size)
                for i in range(b * n // blocks, (b + 1) * n // blocks):
                    _gather_sums(P, R, kd, i, sums, spill, chunks, n, width, finish, work)
        else:
            work = np.empty(work_size)
            for i in range(n):
                _gather_sums(P, R, kd, i, sums, spill, chunks, n, width, finish, work)
        return fastest.max()

    # the upper half of the last neighbour list seen (j >= i), derived once per list: the
    # search returns the same arrays until it rebuilds, as new arrays (held here, so the
    # identity test cannot mistake a new list for the old one)
    last: list[Any] = [None, None, None]

    def rates(P: np.ndarray, R: np.ndarray, offsets: np.ndarray, indices: np.ndarray, kd: np.ndarray, h: float) -> float:
        if last[0] is not indices or last[1] is not offsets:
            last[0], last[1] = indices, offsets
            last[2] = upper_half(offsets, indices)
        upper_offsets, upper_indices = last[2]
        return loop(P, R, upper_offsets, upper_indices, kd, h, max(1, numba.get_num_threads()))

    return rates


def upper_half(offsets: np.ndarray, indices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The neighbours ``j >= i`` of every particle ``i`` of a CSR list (each pair once,
    the particle itself included), in the list's order."""
    counts = np.zeros(offsets.shape[0], dtype=np.int64)
    _count_upper(counts, offsets, indices)
    upper_offsets = np.cumsum(counts)
    upper = np.empty(upper_offsets[-1], dtype=indices.dtype)
    _fill_upper(upper_offsets, offsets, indices, upper)
    return upper_offsets, upper


@njit_particles
def _count_upper(counts: np.ndarray, offsets: np.ndarray, indices: np.ndarray) -> None:
    for i in prange(offsets.shape[0] - 1):
        c = 0
        for k in range(offsets[i], offsets[i + 1]):
            c += indices[k] >= i
        counts[i + 1] = c


@njit_particles
def _fill_upper(upper_offsets: np.ndarray, offsets: np.ndarray, indices: np.ndarray, upper: np.ndarray) -> None:
    for i in prange(offsets.shape[0] - 1):
        q = upper_offsets[i]
        for k in range(offsets[i], offsets[i + 1]):
            if indices[k] >= i:
                upper[q] = indices[k]
                q += 1


@njit(inline="always")
def _gather_sums(
    P: np.ndarray, R: np.ndarray, kd: np.ndarray, i: int, sums: np.ndarray, spill: np.ndarray, chunks: int, n: int,
    width: int, finish: RowFinish, work: np.ndarray,
) -> None:
    s = sums[i]
    for t in range(chunks - 1):
        if i >= (t + 1) * n // chunks:  # particle i is in a later chunk than t's
            for c in range(width):
                s[c] += spill[t, i, c]
    finish(P, R, kd, i, s, work)


@njit(inline="always")
def _nothing(P: np.ndarray, i: int) -> None:
    return None
