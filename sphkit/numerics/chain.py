"""The corrected pair kernel: a compiled kernel followed by a chain of kernel
corrections.

``KernelChain.pair(kd, i, r, rx, ry, rz, h) -> (w, gx, gy, gz)`` is the kernel
value and gradient of the pair ``(i, j)`` *seen from particle i* (with
``(rx, ry, rz) = x_i - x_j``), after every correction of the chain, using the
correction data of particle ``i`` in ``kd[i]``. The same function called with
``j`` and the reversed separation gives the pair seen from ``j``: the gradient
``grad K*(r_j, x_i)`` of the paper's eqs. (8) and (15).

Without corrections, ``pair`` is the plain kernel and ``kd`` is an empty
``[n, 0]`` array; no pre-pass runs.

One pass instead of one per correction. When every correction of a chain is a
:class:`MomentCorrection` (its sums are moments of the kernel it sees, and its
``apply`` is linear in the kernel value and gradient), the corrections are
per-particle linear maps, and the sums any of them needs follow from four
moments of the *plain* kernel, summed once over the neighbours of ``i``:

.. math::
    s = \\sum_j V_j W_{ij},\\quad \\mathbf g = \\sum_j V_j \\nabla W_{ij},\\quad
    \\mathbf A = \\sum_j V_j \\nabla W_{ij} \\otimes \\mathbf d_{ij},\\quad
    \\mathbf b = \\sum_j V_j W_{ij}\\, \\mathbf d_{ij},\\qquad \\mathbf d_{ij} = \\mathbf r_j - \\mathbf r_i

Each correction in turn takes its sums from the moments
(:meth:`MomentCorrection.compile_moments`), finalises its data, and maps the
moments through its own ``apply`` (linearity: ``sum_j V_j apply(W, grad W) =
apply(sum_j V_j W, sum_j V_j grad W)``, and so for the columns of ``A``
with ``b``). The velocity gradient ``sum_j V_j (v_j - v_i) (x) grad* K*_ij``
follows the same way from ``C = sum_j V_j (v_j - v_i) (x) grad W_ij`` and
``e = sum_j V_j W_ij (v_j - v_i)``, in the same pass (:func:`make_moment_pass`).
The results equal the generic chain's to round-off (the sums are taken in
another order); a test compares the two on random clouds.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sphkit.contract.components import KernelCorrection
from sphkit.contract.jit import PARTICLE_LOOPS_PARALLEL_FROM, njit, njit_parallel, prange
from sphkit.numerics.kernel_eval import CompiledKernel, as_compiled


class MomentCorrection:
    """A mix-in for a :class:`~sphkit.contract.components.KernelCorrection` whose pre-pass can be
    fused with the others' (see the module).

    Promise, checked by the conformance kit's comparison with the generic chain:

    - ``accumulate`` sums only linear functions of the kernel value and gradient it is
      given, weighted by ``V_j`` and by the separation ``d``: so its sums follow from
      the moments ``s``, ``g``, ``A``, ``b`` of that kernel;
    - ``apply(kd, i, w, gx, gy, gz)`` is linear in ``(w, gx, gy, gz)`` jointly.
    """

    def compile_moments(self, dim: int) -> Callable[..., None]:
        """Return ``from_moments(acc, mom)`` that fills ``acc`` (zeroed, ``data_width(dim)``
        numbers) with what ``accumulate`` would have summed over all neighbours, from
        ``mom = [s, gx, gy, gz, A_xx, A_xy, A_xz, A_yx, ..., A_zz, bx, by, bz]`` (16 numbers,
        ``A[a, c] = sum_j V_j dW/dx_a d_c``; the unused components are zero)."""
        raise NotImplementedError


@dataclass(frozen=True)
class KernelChain:
    """A compiled kernel and its corrections, ready for pair loops."""

    kernel: CompiledKernel
    corrections: tuple[KernelCorrection, ...]
    width: int
    pair: Any
    #: One compiled pre-pass per correction, in chain order:
    #: ``prepass(P, offsets, indices, kd, h, flags)``.
    prepasses: tuple[Any, ...] = field(default=())
    #: ``pair_values(P, offsets, indices, kd, h, w, g)``: the corrected kernel of every
    #: listed pair seen from its row particle, into ``w[nnz]`` and ``g[nnz, 3]``.
    pair_values: Any = None
    #: ``pair_both(kd, i, j, r, rx, ry, rz, h) -> (wi, gx, gy, gz, wj, hx, hy, hz)``: the pair
    #: seen from ``i`` (``G_ij``) and from ``j`` (``G_ji``, the reversed separation). For
    #: the plain kernel ``G_ji = -G_ij`` exactly, and only one kernel evaluation is made.
    pair_both: Any = None
    #: ``apply(kd, i, w, gx, gy, gz) -> (w, gx, gy, gz)``: every correction's map in chain order.
    apply: Any = None
    #: ``fused(kd, i, mom, acc) -> fallbacks``: the corrections' data of particle ``i`` from
    #: the plain kernel's moments (``None`` unless every correction is a :class:`MomentCorrection`).
    from_moments: Any = None

    @property
    def corrected(self) -> bool:
        return bool(self.corrections)

    def allocate(self, n: int) -> np.ndarray:
        return np.zeros((n, self.width), dtype=np.float64)

    def run_prepasses(
        self, P: np.ndarray, offsets: np.ndarray, indices: np.ndarray, kd: np.ndarray, h: float
    ) -> np.ndarray:
        """Fill ``kd``; returns per-particle fallback counts (``int32[n]``)."""
        flags = np.zeros(P.shape[0], dtype=np.int32)
        for prepass in self.prepasses:
            prepass(P, offsets, indices, kd, h, flags)
        return flags


def build_chain(
    kernel: CompiledKernel,
    corrections: list[KernelCorrection],
    separation: Any,
    m_offset: int,
    rho_offset: int,
) -> KernelChain:
    """Compose ``kernel`` with ``corrections`` (in order) into a :class:`KernelChain`.

    ``separation`` is the scheme's compiled pair separation
    (:func:`sphkit.numerics.geometry.make_separation`); the offsets say where masses and
    densities sit in the packed particle array, for the pre-passes (which weigh
    neighbours by ``m_j / rho_j``).
    """
    dim = kernel.dim
    pair = _raw_pair(kernel.value_and_gradient)
    maps: Any = _identity
    fused: Any = _no_data if corrections and all(isinstance(c, MomentCorrection) for c in corrections) else None
    prepasses = []
    offset = 0
    for correction in corrections:
        width = int(correction.data_width(dim))
        accumulate, finalize, apply = (as_compiled(f) for f in correction.compile(dim, offset))
        prepasses.append(
            _make_prepass(pair, accumulate, finalize, width, separation, m_offset, rho_offset, kernel.support_radius_factor)
        )
        if fused is not None:
            from_moments = as_compiled(correction.compile_moments(dim))  # type: ignore[attr-defined]
            fused = _fuse(fused, from_moments, finalize, apply, width, dim)
        pair = _append(pair, apply)
        maps = _then(maps, apply)
        offset += width
    values = _make_pair_values(pair, separation)
    both = _both_sides(pair) if corrections else _both_sides_plain(pair)
    return KernelChain(kernel, tuple(corrections), offset, pair, tuple(prepasses), values, both, maps, fused)


@njit(inline="always")
def _identity(kd: np.ndarray, i: int, w: float, gx: float, gy: float, gz: float) -> tuple[float, float, float, float]:
    return w, gx, gy, gz


def _then(previous: Any, apply: Any) -> Any:
    @njit(inline="always")
    def maps(kd: np.ndarray, i: int, w: float, gx: float, gy: float, gz: float) -> tuple[float, float, float, float]:
        w, gx, gy, gz = previous(kd, i, w, gx, gy, gz)
        return apply(kd, i, w, gx, gy, gz)

    return maps


@njit(inline="always")
def _no_data(kd: np.ndarray, i: int, mom: np.ndarray, acc: np.ndarray) -> int:
    return 0


def _fuse(previous: Any, from_moments: Any, finalize: Any, apply: Any, width: int, dim: int) -> Any:
    """The corrections so far, then one more: its data from the moments as the earlier
    corrections left them, then the moments mapped through its ``apply``."""

    @njit(inline="always")
    def fused(kd: np.ndarray, i: int, mom: np.ndarray, acc: np.ndarray) -> int:
        flags = previous(kd, i, mom, acc)
        for a in range(width):
            acc[a] = 0.0
        from_moments(acc, mom)
        flags += finalize(acc, kd, i)
        mom[0], mom[1], mom[2], mom[3] = apply(kd, i, mom[0], mom[1], mom[2], mom[3])
        for c in range(dim):
            # column c of A with b_c: the moments weighted by d_c
            mom[13 + c], mom[4 + c], mom[7 + c], mom[10 + c] = apply(kd, i, mom[13 + c], mom[4 + c], mom[7 + c], mom[10 + c])
        return flags

    return fused


def make_moment_pass(chain: KernelChain, separation: Any, om: int, orho: int, ov: int, og: int | None) -> Any:
    """The fused pre-pass of a chain of :class:`MomentCorrection` s (see the module):
    ``moment_pass(P, offsets, indices, kd, h, flags)`` fills ``kd`` and, when ``og`` is
    given, the velocity gradient ``P[:, og:og + dim*dim]`` (row-major ``dv_a/dx_b``) as the
    generic pre-passes and velocity-gradient stage would.

    A gather loop, each row in three loops that the compiler vectorises: the row's
    separations, neighbour volumes and velocity differences gathered into buffers, the
    kernel of the whole row, then the sums (28 of them in three dimensions; the only
    fast-math flag is reassociation, for these sums: NaN and Inf still propagate). Against
    one loop over the pairs, this took 0.74x the time in 2D and 0.56x in 3D
    (docs/benchmarks.md, "Speed round five"). (Visiting every pair once, with the far end's
    15 (2D) or 28 (3D) sums in memory, was measured no faster than the one loop and takes
    336 bytes per particle more in 3D.)"""
    if chain.from_moments is None:
        raise ValueError("the chain has a correction that is not a MomentCorrection: use its pre-passes")
    dim = chain.kernel.dim
    value_and_gradient = chain.kernel.value_and_gradient
    cut = chain.kernel.support_radius_factor
    parallel_from = PARTICLE_LOOPS_PARALLEL_FROM
    fused, maps = chain.from_moments, chain.apply
    width = max(chain.width, 1)
    gradv = og is not None
    o_g = int(og) if og is not None else 0

    @njit_parallel(fastmath={"reassoc"})
    def moment_pass(P: np.ndarray, offsets: np.ndarray, indices: np.ndarray, kd: np.ndarray, h: float, flags: np.ndarray) -> None:
        n = P.shape[0]
        cut2 = (cut * h) * (cut * h)
        # V_j = m_j / rho_j once per particle, not once per pair (n divisions, not nnz)
        volume = np.empty(n)
        if n >= parallel_from:
            for i in prange(n):
                volume[i] = P[i, om] / P[i, orho]
        else:
            for i in range(n):
                volume[i] = P[i, om] / P[i, orho]
        nchunks = min(n, 256)
        for chunk in prange(nchunks):
            mom = np.empty(16)
            acc = np.empty(width)
            lo = chunk * n // nchunks
            hi = (chunk + 1) * n // nchunks
            # a row's pairs in three loops, each on vector registers: the separations, volumes
            # and velocity differences (gathers) into row buffers; the kernel of them all (the
            # square root and the division are most of a pair's cost); the sums (reassociated:
            # in another order than one pair after another, equal to round-off)
            longest = 0
            for i in range(lo, hi):
                longest = max(longest, offsets[i + 1] - offsets[i])
            xs = np.empty(longest)
            ys = np.empty(longest)
            zs = np.empty(longest)
            r2s = np.empty(longest)
            vs = np.empty(longest)
            ws = np.empty(longest)
            fs = np.empty(longest)
            u0s = np.empty(longest)
            u1s = np.empty(longest)
            u2s = np.empty(longest)
            for i in range(lo, hi):
                k0 = offsets[i]
                m = offsets[i + 1] - k0
                for a in range(m):
                    j = indices[k0 + a]
                    rx, ry, rz, _r = separation(P, i, j)  # (the root is not used here: not computed)
                    r2 = rx * rx + ry * ry + rz * rz
                    xs[a] = rx
                    ys[a] = ry
                    zs[a] = rz
                    r2s[a] = r2
                    # a pair in the list's skin weighs nothing (a NaN separation still propagates)
                    vs[a] = 0.0 if r2 >= cut2 else volume[j]
                    if gradv:
                        u0s[a] = P[j, ov] - P[i, ov]
                        if dim > 1:
                            u1s[a] = P[j, ov + 1] - P[i, ov + 1]
                        if dim > 2:
                            u2s[a] = P[j, ov + 2] - P[i, ov + 2]
                for a in range(m):
                    ws[a], fs[a] = value_and_gradient(math.sqrt(r2s[a]), h)
                s = 0.0
                g0 = 0.0
                g1 = 0.0
                g2 = 0.0
                a00 = 0.0
                a01 = 0.0
                a02 = 0.0
                a10 = 0.0
                a11 = 0.0
                a12 = 0.0
                a20 = 0.0
                a21 = 0.0
                a22 = 0.0
                b0 = 0.0
                b1 = 0.0
                b2 = 0.0
                c00 = 0.0
                c01 = 0.0
                c02 = 0.0
                c10 = 0.0
                c11 = 0.0
                c12 = 0.0
                c20 = 0.0
                c21 = 0.0
                c22 = 0.0
                e0 = 0.0
                e1 = 0.0
                e2 = 0.0
                for a in range(m):
                    vj = vs[a]
                    rx = xs[a]
                    ry = ys[a]
                    rz = zs[a]
                    f = fs[a]
                    vw = vj * ws[a]
                    vgx = vj * (f * rx)
                    vgy = vj * (f * ry)
                    vgz = vj * (f * rz)
                    # d = r_j - r_i = -(rx, ry, rz)
                    s += vw
                    g0 += vgx
                    a00 += vgx * -rx
                    b0 += vw * -rx
                    if dim > 1:
                        g1 += vgy
                        a01 += vgx * -ry
                        a10 += vgy * -rx
                        a11 += vgy * -ry
                        b1 += vw * -ry
                    if dim > 2:
                        g2 += vgz
                        a02 += vgx * -rz
                        a12 += vgy * -rz
                        a20 += vgz * -rx
                        a21 += vgz * -ry
                        a22 += vgz * -rz
                        b2 += vw * -rz
                    if gradv:
                        u0 = u0s[a]
                        c00 += u0 * vgx
                        e0 += u0 * vw
                        if dim > 1:
                            u1 = u1s[a]
                            c01 += u0 * vgy
                            c10 += u1 * vgx
                            c11 += u1 * vgy
                            e1 += u1 * vw
                        if dim > 2:
                            u2 = u2s[a]
                            c02 += u0 * vgz
                            c12 += u1 * vgz
                            c20 += u2 * vgx
                            c21 += u2 * vgy
                            c22 += u2 * vgz
                            e2 += u2 * vw
                mom[0] = s
                mom[1] = g0
                mom[2] = g1
                mom[3] = g2
                mom[4] = a00
                mom[5] = a01
                mom[6] = a02
                mom[7] = a10
                mom[8] = a11
                mom[9] = a12
                mom[10] = a20
                mom[11] = a21
                mom[12] = a22
                mom[13] = b0
                mom[14] = b1
                mom[15] = b2
                flags[i] += fused(kd, i, mom, acc)
                if gradv:
                    _w, x0, x1, x2 = maps(kd, i, e0, c00, c01, c02)
                    P[i, o_g] = x0
                    if dim > 1:
                        P[i, o_g + 1] = x1
                        _w, y0, y1, y2 = maps(kd, i, e1, c10, c11, c12)
                        P[i, o_g + dim] = y0
                        P[i, o_g + dim + 1] = y1
                    if dim > 2:
                        P[i, o_g + 2] = x2
                        P[i, o_g + 5] = y2
                        _w, z0, z1, z2 = maps(kd, i, e2, c20, c21, c22)
                        P[i, o_g + 6] = z0
                        P[i, o_g + 7] = z1
                        P[i, o_g + 8] = z2

    return moment_pass


def _raw_pair(value_and_gradient: Callable[..., tuple[float, float]]) -> Any:
    @njit(inline="always")
    def pair(kd: np.ndarray, i: int, r: float, rx: float, ry: float, rz: float, h: float) -> tuple[float, float, float, float]:
        w, f = value_and_gradient(r, h)
        return w, f * rx, f * ry, f * rz

    return pair


def _append(previous: Any, apply: Any) -> Any:
    @njit(inline="always")
    def pair(kd: np.ndarray, i: int, r: float, rx: float, ry: float, rz: float, h: float) -> tuple[float, float, float, float]:
        w, gx, gy, gz = previous(kd, i, r, rx, ry, rz, h)
        return apply(kd, i, w, gx, gy, gz)

    return pair


def _both_sides(pair: Any) -> Any:
    @njit(inline="always")
    def both(kd: np.ndarray, i: int, j: int, r: float, rx: float, ry: float, rz: float, h: float) -> tuple[float, float, float, float, float, float, float, float]:
        wi, gx, gy, gz = pair(kd, i, r, rx, ry, rz, h)
        wj, hx, hy, hz = pair(kd, j, r, -rx, -ry, -rz, h)
        return wi, gx, gy, gz, wj, hx, hy, hz

    return both


def _both_sides_plain(pair: Any) -> Any:
    @njit(inline="always")
    def both(kd: np.ndarray, i: int, j: int, r: float, rx: float, ry: float, rz: float, h: float) -> tuple[float, float, float, float, float, float, float, float]:
        w, gx, gy, gz = pair(kd, i, r, rx, ry, rz, h)
        return w, gx, gy, gz, w, -gx, -gy, -gz

    return both


def _make_prepass(
    pair: Any, accumulate: Any, finalize: Any, width: int, separation: Any, om: int, orho: int, cut: float
) -> Any:
    """A parallel pass over particles accumulating one correction's sums."""

    @njit_parallel
    def prepass(P: np.ndarray, offsets: np.ndarray, indices: np.ndarray, kd: np.ndarray, h: float, flags: np.ndarray) -> None:
        n = P.shape[0]
        nchunks = min(n, 256)
        for c in prange(nchunks):
            acc = np.empty(max(width, 1))
            for i in range(c * n // nchunks, (c + 1) * n // nchunks):
                acc[:] = 0.0
                for k in range(offsets[i], offsets[i + 1]):
                    j = indices[k]
                    rx, ry, rz, r = separation(P, i, j)
                    if r >= cut * h:
                        continue  # in the list's skin, outside the support
                    w, gx, gy, gz = pair(kd, i, r, rx, ry, rz, h)
                    accumulate(acc, w, gx, gy, gz, -rx, -ry, -rz, P[j, om] / P[j, orho])
                flags[i] += finalize(acc, kd, i)

    return prepass


def _make_pair_values(pair: Any, separation: Any) -> Any:
    @njit_parallel
    def pair_values(P: np.ndarray, offsets: np.ndarray, indices: np.ndarray, kd: np.ndarray, h: float, w_out: np.ndarray, g_out: np.ndarray) -> None:
        for i in prange(P.shape[0]):
            for k in range(offsets[i], offsets[i + 1]):
                rx, ry, rz, r = separation(P, i, indices[k])
                w, gx, gy, gz = pair(kd, i, r, rx, ry, rz, h)
                w_out[k] = w
                g_out[k, 0] = gx
                g_out[k, 1] = gy
                g_out[k, 2] = gz

    return pair_values
