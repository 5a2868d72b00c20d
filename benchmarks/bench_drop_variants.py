"""Variants of a drop study side by side: the cost of each to reach the study's end time.

    python benchmarks/bench_drop_variants.py studies/elliptical_drop_convergence.yaml \
        --variants corrected corrected_h2_delta --dx 0.0125 [--steps 20] [--threads 1]

For one layout (a lattice of spacing ``--dx``), each variant's case of the study is built in
this process, and the variants are stepped alternately, one step each in turn, with the
time step each one's own control gives, so that all see the same load of a shared machine.
A variant with a longer smoothing length pays more per step (more neighbours) and takes
fewer steps (the acoustic limit grows with h): what matters is the product. Printed per
variant: the median time of a step, the time step, the steps to the study's ``t_end`` at
that step (``t_end / dt``; the adaptive step changes little on the drop), their product,
and the ratio of each product to the first variant's.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import machine_line  # noqa: E402

import numba  # noqa: E402

import sphkit  # noqa: E402
from sphkit.run.case import build_simulation  # noqa: E402
from sphkit.study import load_study  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("study", type=Path)
    ap.add_argument("--variants", nargs="+", required=True)
    ap.add_argument("--dx", type=float, required=True, help="the lattice spacing of the layout to compare on")
    ap.add_argument("--steps", type=int, default=20, help="alternating steps of each variant")
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args()
    numba.set_num_threads(args.threads)
    registry = sphkit.build_registry()
    study = load_study(args.study, registry)
    sims = {}
    for case in study.cases():
        layout = case.scene.params.get("layout") or {}
        if case.variant in args.variants and math.isclose(float(layout.get("dx", math.nan)), args.dx):
            sims[case.variant] = (case, build_simulation(case, registry))
    missing = [v for v in args.variants if v not in sims]
    if missing:
        sys.exit(f"bench_drop_variants: no case of {missing} on a lattice of dx = {args.dx} in {args.study}")
    t_end = next(iter(sims.values()))[0].run.t_end
    dts, times = {}, {v: [] for v in args.variants}
    for v in args.variants:
        _, sim = sims[v]
        sim.system.evaluate()
        dt, _ = sim.timestep.compute(sim.P, sim.system.R, sim.layout, sim.h, sim.nu, None, 0)
        dts[v] = dt
        sim.stepper.step(dt)  # the first step after compilation, untimed
    for _ in range(args.steps):
        for v in args.variants:
            sim = sims[v][1]
            t = time.perf_counter()
            sim.stepper.step(dts[v])
            times[v].append(time.perf_counter() - t)
    n = next(iter(sims.values()))[1].setup.n
    print(machine_line())
    print(f"\n### {args.study.name}: lattice dx = {args.dx:g} ({n:,} particles), {args.threads} thread(s), {args.steps} alternating steps each\n")
    print("| variant | h/dx | step [ms] (median) | dt [s] | steps to t_end | cost to t_end [s] | ratio |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    first = None
    for v in args.variants:
        case, sim = sims[v]
        step = statistics.median(times[v])
        steps = t_end / dts[v]
        cost = step * steps
        first = first or cost
        print(f"| {v} | {case.scheme.h_factor:g} | {step * 1e3:.2f} | {dts[v]:.3g} | {steps:,.0f} | {cost:.1f} | {cost / first:.2f} |")


if __name__ == "__main__":
    main()
