"""How cheap the corrected scheme could be with a second sweep over the pairs that does
almost nothing: the floor under the corrected/standard cost ratio.

    python benchmarks/bench_corrected_floor.py [--n-side 100] [--threads 1 2] [--rounds 15]

The corrected scheme (kernel renormalisation, gradient correction, the velocity gradient,
the stress divergence) needs the corrections of both ends of a pair before its
formulation's pass, so it sweeps the neighbour list twice: the moment pass, then the
formulation. This script builds the standard and the corrected schemes of ``_common.py``
on one block of fluid and, on the corrected one's neighbour list, two stripped-down
stand-ins for the moment pass, written in its form (a gather loop over the listed pairs,
chunks of particles across the threads, the sums reassociated):

- ``gather``: per listed pair only what any moment pass must read, the neighbour's
  position, velocity and volume, and five sums of them (no kernel, no square root);
- ``gather + kernel``: the same, and the kernel's value and gradient of the pair (its
  square root included), with five kernel-weighted sums.

Everything is timed alternately in one process (one step of each scheme, then each pass,
in turn), so that all see the same load of a shared machine. Printed: the medians, and the
corrected/standard ratio the corrected scheme would have if its moment pass cost only a
stand-in (``(corrected step - moment pass + stand-in) / standard step``), and if besides its
formulation and its other stages cost no more than the standard scheme's
(``1 + stand-in / standard step``). A third stand-in, ``each pair once + kernel``, visits
the upper half of the list and adds every pair's kernel-weighted sums to both ends (five
each): serial, so timed on one thread only.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import block_case, machine_line  # noqa: E402

from sphkit.numerics.chain import make_moment_pass  # noqa: E402
from sphkit.run.case import build_simulation  # noqa: E402


def stand_ins(dim: int, value_and_gradient, cut: float, ox: int, ov: int, om: int, orho: int):
    """The three stand-ins for the moment pass (2D: the block of ``_common.py``)."""
    if dim != 2:
        raise SystemExit("bench_corrected_floor: the stand-ins are written for --dim 2")

    @numba.njit(inline="always")
    def volumes(P):
        # V_j = m_j / rho_j once per particle, as the moment pass does
        volume = np.empty(P.shape[0])
        for i in range(P.shape[0]):
            volume[i] = P[i, om] / P[i, orho]
        return volume

    @numba.njit(inline="always")
    def row_buffers(longest):
        # xs, ys, r2s, vs, u0s, u1s, ws, fs of the longest row
        return (np.empty(longest), np.empty(longest), np.empty(longest), np.empty(longest),
                np.empty(longest), np.empty(longest), np.empty(longest), np.empty(longest))

    @numba.njit(inline="always")
    def row_with_kernel(P, indices, volume, i, k0, m, h, cut2, xs, ys, r2s, vs, u0s, u1s, ws, fs):
        # the moment pass's first two loops of a row: the gathers (separations, volumes, 0 in
        # the skin, velocity differences) into row buffers, then the kernel of the row (the
        # form in which the compiler vectorises the square roots)
        xi = P[i, ox]
        yi = P[i, ox + 1]
        ui = P[i, ov]
        wi = P[i, ov + 1]
        for a in range(m):
            j = indices[k0 + a]
            rx = xi - P[j, ox]
            ry = yi - P[j, ox + 1]
            r2 = rx * rx + ry * ry
            xs[a] = rx
            ys[a] = ry
            r2s[a] = r2
            vs[a] = 0.0 if r2 >= cut2 else volume[j]
            u0s[a] = P[j, ov] - ui
            u1s[a] = P[j, ov + 1] - wi
        for a in range(m):
            ws[a], fs[a] = value_and_gradient(math.sqrt(r2s[a]), h)

    @numba.njit(parallel=True, fastmath={"reassoc"})
    def gather(P, offsets, indices, out):
        n = P.shape[0]
        volume = volumes(P)
        nchunks = min(n, 256)
        for chunk in numba.prange(nchunks):
            for i in range(chunk * n // nchunks, (chunk + 1) * n // nchunks):
                s0 = 0.0
                s1 = 0.0
                s2 = 0.0
                s3 = 0.0
                s4 = 0.0
                xi = P[i, ox]
                yi = P[i, ox + 1]
                ui = P[i, ov]
                wi = P[i, ov + 1]
                for k in range(offsets[i], offsets[i + 1]):
                    j = indices[k]
                    vj = volume[j]
                    s0 += vj
                    s1 += (xi - P[j, ox]) * vj
                    s2 += (yi - P[j, ox + 1]) * vj
                    s3 += (P[j, ov] - ui) * vj
                    s4 += (P[j, ov + 1] - wi) * vj
                out[i, 0] = s0
                out[i, 1] = s1
                out[i, 2] = s2
                out[i, 3] = s3
                out[i, 4] = s4

    @numba.njit(parallel=True, fastmath={"reassoc"})
    def gather_kernel(P, offsets, indices, h, out):
        # the moment pass's three loops per row: gathers, kernel, sums
        n = P.shape[0]
        cut2 = (cut * h) * (cut * h)
        volume = volumes(P)
        nchunks = min(n, 256)
        for chunk in numba.prange(nchunks):
            lo = chunk * n // nchunks
            hi = (chunk + 1) * n // nchunks
            longest = 0
            for i in range(lo, hi):
                longest = max(longest, offsets[i + 1] - offsets[i])
            xs, ys, r2s, vs, u0s, u1s, ws, fs = row_buffers(longest)
            for i in range(lo, hi):
                k0 = offsets[i]
                m = offsets[i + 1] - k0
                row_with_kernel(P, indices, volume, i, k0, m, h, cut2, xs, ys, r2s, vs, u0s, u1s, ws, fs)
                s0 = 0.0
                s1 = 0.0
                s2 = 0.0
                s3 = 0.0
                s4 = 0.0
                for a in range(m):
                    vw = vs[a] * ws[a]
                    vf = vs[a] * fs[a]
                    s0 += vw
                    s1 += vf * xs[a]
                    s2 += vf * ys[a]
                    s3 += u0s[a] * vf * xs[a]
                    s4 += u1s[a] * vf * ys[a]
                out[i, 0] = s0
                out[i, 1] = s1
                out[i, 2] = s2
                out[i, 3] = s3
                out[i, 4] = s4

    @numba.njit(fastmath={"reassoc"})
    def once_kernel(P, offsets, indices, h, out):
        # each pair once (the upper half of the list, the particle itself left out), its
        # kernel evaluated once and added to both ends; serial (one thread)
        n = P.shape[0]
        cut2 = (cut * h) * (cut * h)
        volume = volumes(P)
        out[:] = 0.0
        longest = 0
        for i in range(n):
            longest = max(longest, offsets[i + 1] - offsets[i])
        xs, ys, r2s, vs, u0s, u1s, ws, fs = row_buffers(longest)
        for i in range(n):
            k0 = offsets[i]
            m = offsets[i + 1] - k0
            row_with_kernel(P, indices, volume, i, k0, m, h, cut2, xs, ys, r2s, vs, u0s, u1s, ws, fs)
            vi = volume[i]
            s0 = 0.0
            s1 = 0.0
            s2 = 0.0
            s3 = 0.0
            s4 = 0.0
            for a in range(m):
                if r2s[a] >= cut2:
                    continue
                j = indices[k0 + a]
                vj = vs[a]
                w = ws[a]
                fx = fs[a] * xs[a]
                fy = fs[a] * ys[a]
                s0 += vj * w
                s1 += vj * fx
                s2 += vj * fy
                s3 += vj * u0s[a] * fx
                s4 += vj * u1s[a] * fy
                out[j, 0] += vi * w
                out[j, 1] -= vi * fx
                out[j, 2] -= vi * fy
                out[j, 3] += vi * u0s[a] * fx
                out[j, 4] += vi * u1s[a] * fy
            out[i, 0] += s0
            out[i, 1] += s1
            out[i, 2] += s2
            out[i, 3] += s3
            out[i, 4] += s4

    return gather, gather_kernel, once_kernel


def strict_upper(offsets: np.ndarray, indices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The neighbours ``j > i`` of every particle ``i`` (each pair once, without the particle
    itself), in the list's order."""
    rows = np.repeat(np.arange(offsets.shape[0] - 1), np.diff(offsets))
    keep = indices > rows
    counts = np.bincount(rows[keep], minlength=offsets.shape[0] - 1)
    return np.concatenate(([0], np.cumsum(counts))).astype(offsets.dtype), np.ascontiguousarray(indices[keep])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n-side", type=int, default=100)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--rounds", type=int, default=15, help="alternating rounds per thread count")
    args = ap.parse_args()
    dim = 2
    print(machine_line())
    sims = {}
    for scheme in ("standard", "corrected"):
        reg, case = block_case(dim, args.n_side, scheme)
        sim = build_simulation(case, reg)
        sim.system.evaluate()
        sim.stepper.step(1e-7)
        sims[scheme] = sim
    sim = sims["corrected"]
    pipeline = sim.pipeline
    lay = pipeline.layout
    kernel = pipeline.chain.kernel
    nl = sim.search.update(np.ascontiguousarray(sim.P[:, :dim]))
    moment = make_moment_pass(pipeline.chain, pipeline.context.separation, lay.offset("m"), lay.offset("rho"), lay.offset("v"), lay.offset("gradv"))
    gather, gather_kernel, once_kernel = stand_ins(dim, kernel.value_and_gradient, kernel.support_radius_factor, lay.offset("x"), lay.offset("v"), lay.offset("m"), lay.offset("rho"))
    P = sim.P.copy()
    kd = sim.kd.copy()
    flags = np.zeros(P.shape[0], dtype=np.int32)
    out = np.zeros((P.shape[0], 5))
    passes = {
        "moment pass": lambda: moment(P, nl.offsets, nl.indices, kd, sim.h, flags),
        "gather": lambda: gather(P, nl.offsets, nl.indices, out),
        "gather + kernel": lambda: gather_kernel(P, nl.offsets, nl.indices, sim.h, out),
    }
    strict_offsets, strict_indices = strict_upper(nl.offsets, nl.indices)
    once = lambda: once_kernel(P, strict_offsets, strict_indices, sim.h, out)  # noqa: E731
    once()
    for fn in passes.values():
        fn()  # compile
    n = P.shape[0]
    print(f"\n{n:,} particles in 2D, {nl.indices.shape[0]:,} listed pairs; medians of {args.rounds} alternating rounds\n")
    print("| threads | standard step [ms] | corrected step [ms] | corrected / standard | moment pass [ms] | gather [ms] | gather + kernel [ms] | each pair once + kernel [ms] | ratio with gather | ratio with gather + kernel | ratio with each pair once + kernel | 1 + (gather + kernel) / standard | 1 + (each pair once + kernel) / standard |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for threads in args.threads:
        numba.set_num_threads(threads)
        timed = dict(passes)
        if threads == 1:
            timed["each pair once + kernel"] = once  # a serial loop: timed on one thread only
        times: dict[str, list[float]] = {}
        for _ in range(args.rounds):
            for scheme, s in sims.items():
                t = time.perf_counter()
                s.stepper.step(1e-7)
                times.setdefault(scheme, []).append(time.perf_counter() - t)
            for name, fn in timed.items():
                t = time.perf_counter()
                fn()
                times.setdefault(name, []).append(time.perf_counter() - t)
        med = {k: statistics.median(v) * 1e3 for k, v in times.items()}
        std, cor, mom = med["standard"], med["corrected"], med["moment pass"]
        g, gk = med["gather"], med["gather + kernel"]
        ok = med.get("each pair once + kernel")
        once_cells = f"{ok:.3f} | " if ok is not None else "— | "
        once_ratio = f"{(cor - mom + ok) / std:.2f} | " if ok is not None else "— | "
        once_alone = f"{1 + ok / std:.2f}" if ok is not None else "—"
        print(
            f"| {threads} | {std:.3f} | {cor:.3f} | {cor / std:.2f} | {mom:.3f} | {g:.3f} | {gk:.3f} | {once_cells}"
            f"{(cor - mom + g) / std:.2f} | {(cor - mom + gk) / std:.2f} | {once_ratio}{1 + gk / std:.2f} | {once_alone} |"
        )


if __name__ == "__main__":
    main()
