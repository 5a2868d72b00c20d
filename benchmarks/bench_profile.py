"""Per-stage profile of one rate evaluation and one step.

    python benchmarks/bench_profile.py [--n-side 200] [--dim 2]

Times every stage of the assembled pipeline (median of repeats, neighbour list
built once), a fresh neighbour search, the integrator's own work (a step minus its
evaluations) and a whole predictor-corrector step, for the standard and the
corrected schemes on a block of fluid.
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


def median_time(fn, repeats: int) -> float:
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n-side", type=int, default=200)
    ap.add_argument("--dim", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=15)
    args = ap.parse_args()
    print(machine_line())
    for scheme in ("standard", "corrected"):
        reg, case = block_case(args.dim, args.n_side, scheme)
        sim = build_simulation(case, reg)
        sim.system.evaluate()
        x = np.ascontiguousarray(sim.P[:, : args.dim])
        nl = sim.search.update(x, force=True)
        b = Buffers(sim.P, sim.system.R, nl.offsets, nl.indices, sim.kd, sim.h, sim.fallbacks)
        print()
        print(f"### {scheme}: {sim.setup.n:,} particles in {args.dim}D, {nl.indices.size / sim.setup.n:.1f} listed pairs per particle (skin {sim.search.skin / sim.h:g} h)")
        print()
        print("| stage | loop | time [ms] | ns per listed pair |")
        print("|---|---|---:|---:|")
        total = 0.0
        t_nb = median_time(lambda: sim.search.update(np.ascontiguousarray(sim.P[:, : args.dim]), force=True), args.repeats)
        print(f"| neighbour search (fresh build) | pairs | {t_nb * 1e3:.3f} | {t_nb / nl.indices.size * 1e9:.2f} |")
        for stage in sim.pipeline.stages:
            t = median_time(lambda: stage.run(b), args.repeats)
            total += t
            print(f"| {stage.name} | {stage.loop} | {t * 1e3:.3f} | {t / nl.indices.size * 1e9:.2f} |")
        print(f"| **one evaluation (stages)** | | {total * 1e3:.3f} | {total / nl.indices.size * 1e9:.2f} |")
        sim.stepper.step(1e-7)
        evals0 = sim.system.evaluations
        builds0 = sim.search.builds
        n_steps = args.repeats
        t = median_time(lambda: sim.stepper.step(1e-7), n_steps)
        evals = (sim.system.evaluations - evals0) / n_steps
        builds = (sim.search.builds - builds0) / n_steps
        print(f"| **one step ({sim.integrator.name}, {evals:.0f} evaluation(s), {builds:.2f} rebuilds)** | | {t * 1e3:.3f} | |")
        print(f"| integrator update + overhead (step - evaluations - rebuilds) | | {(t - evals * total - builds * t_nb) * 1e3:.3f} | |")


if __name__ == "__main__":
    main()
