"""The corrected schemes' moment pass against another version of it, in one process.

    git worktree add /tmp/before HEAD~1
    python benchmarks/bench_moment_pass.py --against /tmp/before/sphkit/numerics/chain.py [--dim 2 3] [--threads 1 2]

Builds the corrected scheme of ``_common.py`` on a block of fluid (``--n-side``, default
100 in 2D and 22 in 3D, about 10^4 particles), then the moment pass of the installed
sphkit and the one of the ``chain.py`` given, on the same chain, columns and neighbour
list. Checks that both give the same correction data and velocity gradient (to
round-off: printed), then times them alternately (the minimum of 3 x 10 calls, five
times each) so that both see the same load of a shared machine. Printed: both times and
the median [range] of the five ratios.
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import block_case, machine_line  # noqa: E402

from sphkit.numerics.chain import make_moment_pass  # noqa: E402
from sphkit.run.case import build_simulation  # noqa: E402


def best_of(fn, repeats: int = 3, inner: int = 10) -> float:
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        for _ in range(inner):
            fn()
        best = min(best, (time.perf_counter() - t) / inner)
    return best


def load_module(path: str):
    spec = importlib.util.spec_from_file_location("chain_against", path)
    if spec is None or spec.loader is None:
        raise SystemExit(f"bench_moment_pass: cannot load {path!r} as a Python module")
    module = importlib.util.module_from_spec(spec)
    sys.modules["chain_against"] = module  # (dataclasses look their module up)
    spec.loader.exec_module(module)
    return module


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--against", required=True, help="path of the other chain.py")
    ap.add_argument("--dim", type=int, nargs="+", default=[2, 3])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--n-side", type=int, default=None, help="particles per side (default: 100 in 2D, 22 in 3D)")
    args = ap.parse_args()
    if not Path(args.against).is_file():
        raise SystemExit(f"bench_moment_pass: --against {args.against!r}: no such file")
    other = load_module(args.against)
    print(machine_line())
    print("\n| dim | particles | listed pairs | threads | this [ms] | other [ms] | other / this, median [range] |")
    print("|---:|---:|---:|---:|---:|---:|---|")
    for dim in args.dim:
        side = args.n_side or {1: 10000, 2: 100, 3: 22}[dim]
        registry, case = block_case(dim, side, "corrected")
        sim = build_simulation(case, registry)
        sim.system.evaluate()
        nl = sim.search.update(np.ascontiguousarray(sim.P[:, :dim]))
        pipeline = sim.pipeline
        lay = pipeline.layout
        columns = (lay.offset("m"), lay.offset("rho"), lay.offset("v"), lay.offset("gradv"))
        this = make_moment_pass(pipeline.chain, pipeline.context.separation, *columns)
        that = other.make_moment_pass(pipeline.chain, pipeline.context.separation, *columns)
        P1, P2 = sim.P.copy(), sim.P.copy()
        kd1, kd2 = sim.kd.copy(), sim.kd.copy()
        f1 = np.zeros(sim.P.shape[0], dtype=np.int32)
        f2 = f1.copy()
        this(P1, nl.offsets, nl.indices, kd1, sim.h, f1)
        that(P2, nl.offsets, nl.indices, kd2, sim.h, f2)
        scale = max(np.abs(kd2).max(), 1e-300)
        print(
            f"<!-- {dim}D: correction data differ by {np.abs(kd1 - kd2).max() / scale:.1e} of their largest, "
            f"the particle array by {np.abs(P1 - P2).max():.1e}, fallbacks {int(f1.sum())} / {int(f2.sum())} -->"
        )
        for threads in args.threads:
            numba.set_num_threads(threads)
            mine, theirs = [], []
            for _ in range(5):
                mine.append(best_of(lambda: this(P1, nl.offsets, nl.indices, kd1, sim.h, f1)))
                theirs.append(best_of(lambda: that(P2, nl.offsets, nl.indices, kd2, sim.h, f2)))
            ratios = sorted(b / a for a, b in zip(mine, theirs))
            print(
                f"| {dim} | {sim.P.shape[0]:,} | {nl.indices.shape[0]:,} | {threads} | {min(mine) * 1e3:.3f} | "
                f"{min(theirs) * 1e3:.3f} | **{ratios[2]:.2f}** [{ratios[0]:.2f}-{ratios[-1]:.2f}] |"
            )


if __name__ == "__main__":
    main()
