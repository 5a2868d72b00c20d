"""The corrected scheme's cost per particle-step over the standard scheme's, side by side.

    python benchmarks/bench_corrected_cost.py [--n-side 100 1000] [--dim 2] [--steps 15]

For each size, the standard and the corrected schemes of ``_common.py`` (block of
fluid, predictor-corrector, fixed dt) are built in this process and stepped
alternately, one step each in turn, so that both see the same load of a shared
machine; every stage of both pipelines is timed the same way. Printed: the
median and the minimum of the per-step times, the corrected/standard ratio of
both, and the per-stage medians (neighbour-list rebuilds fall where they fall:
with the 0.2 h skin about every tenth step).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import block_case, machine_line  # noqa: E402

from sphkit.engine.assembly import Buffers  # noqa: E402
from sphkit.run.case import build_simulation  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n-side", type=int, nargs="+", default=[100, 1000])
    ap.add_argument("--dim", type=int, default=2)
    ap.add_argument("--steps", type=int, default=15)
    args = ap.parse_args()
    print(machine_line())
    for side in args.n_side:
        sims = {}
        for scheme in ("standard", "corrected"):
            reg, case = block_case(args.dim, side, scheme)
            sim = build_simulation(case, reg)
            sim.system.evaluate()
            sim.stepper.step(1e-7)
            sims[scheme] = sim
        steps: dict[str, list[float]] = {k: [] for k in sims}
        stages: dict[str, dict[str, list[float]]] = {k: {} for k in sims}
        for _ in range(args.steps):
            for scheme, sim in sims.items():
                t = time.perf_counter()
                sim.stepper.step(1e-7)
                steps[scheme].append(time.perf_counter() - t)
                nl = sim.search.update(np.ascontiguousarray(sim.P[:, : args.dim]))
                b = Buffers(sim.P, sim.system.R, nl.offsets, nl.indices, sim.kd, sim.h, sim.fallbacks)
                for stage in sim.pipeline.stages:
                    t = time.perf_counter()
                    stage.run(b)
                    stages[scheme].setdefault(stage.name, []).append(time.perf_counter() - t)
        n = sims["standard"].setup.n
        print(f"\n### {n:,} particles in {args.dim}D, {args.steps} alternating steps each\n")
        print("| scheme | step, median [ns per particle] | step, minimum [ns per particle] |")
        print("|---|---:|---:|")
        med = {k: statistics.median(v) / n * 1e9 for k, v in steps.items()}
        low = {k: min(v) / n * 1e9 for k, v in steps.items()}
        for k in sims:
            print(f"| {k} | {med[k]:.0f} | {low[k]:.0f} |")
        print(f"| **corrected / standard** | **{med['corrected'] / med['standard']:.2f}** | **{low['corrected'] / low['standard']:.2f}** |")
        print("\n| scheme | stage | median [ms] |\n|---|---|---:|")
        for k, by_stage in stages.items():
            for name, ts in by_stage.items():
                print(f"| {k} | {name} | {statistics.median(ts) * 1e3:.3f} |")


if __name__ == "__main__":
    main()
