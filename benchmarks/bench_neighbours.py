"""Time the cell-list neighbour search on uniform random points in the unit square.

Run as ``python benchmarks/bench_neighbours.py [--sizes 1e4 1e5 1e6] [--repeats 5]``.
For N points the spacing is ``dx = 1 / sqrt(N)`` and the radius ``2 * 1.3 * dx``
(about 21 neighbours plus self). Times are medians over the repeats after one
warm-up call that compiles (or loads the compiled code from the cache); the
last column is the same search after reordering the points by
:func:`sphkit.numerics.neighbours.spatial_order`. Prints a Markdown table. (Clouds of
fewer than 2000 points are searched on one thread.)
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections.abc import Callable
from functools import partial

import numba
import numpy as np

from sphkit.numerics.neighbours import NeighbourList, build_neighbours, spatial_order


def median_time(func: Callable[[], object], repeats: int) -> float:
    func()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        func()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def csr_bytes(nl: NeighbourList) -> int:
    return nl.offsets.nbytes + nl.indices.nbytes


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=float, nargs="+", default=[1e4, 1e5, 1e6], help="particle counts")
    parser.add_argument("--repeats", type=int, default=5, help="timed repeats per size")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    rng = np.random.default_rng(args.seed)
    build_neighbours(rng.random((10_000, 2)), 0.02)  # compile (or load) and start the thread pool
    print(f"numba threads: {numba.get_num_threads()}, threading layer: {numba.threading_layer()}")
    print(f"load average before the run: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    print()
    columns = ["N", "dim", "radius", "build (ms)", "pairs (nnz)", "pairs/s", "CSR bytes/particle"]
    columns.append("build, spatially sorted (ms)")
    print("| " + " | ".join(columns) + " |")
    print("|" + "---:|" * len(columns))
    for size in args.sizes:
        n = int(size)
        x = rng.random((n, 2))
        radius = 2 * 1.3 / np.sqrt(n)
        seconds = median_time(partial(build_neighbours, x, radius), args.repeats)
        nl = build_neighbours(x, radius)
        x_sorted = x[spatial_order(x, radius)]
        seconds_sorted = median_time(partial(build_neighbours, x_sorted, radius), args.repeats)
        print(
            f"| {n:,} | 2 | {radius:.3g} | {seconds * 1e3:.2f} | {nl.nnz:,} | {nl.nnz / seconds:.3g} "
            f"| {csr_bytes(nl) / n:.1f} | {seconds_sorted * 1e3:.2f} |"
        )


if __name__ == "__main__":
    main()
