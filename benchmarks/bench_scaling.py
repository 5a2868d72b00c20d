"""Scaling: time per particle-step and peak memory from 10^4 to 10^6 particles in 2D and
in 3D, for the standard and the corrected schemes, with the corrected-to-standard cost ratio.

    python benchmarks/bench_scaling.py [--quick]

Each size runs in its own process (so its peak memory is its own): a case of about 10^4
particles is run first to compile (or load from the cache) the loops the measured case
runs (the parallel versions: a smaller warm-up runs on one thread and compiles only the
serial ones; measured, this moved the 3D corrected figure at 10^6 particles by 8 bytes
per particle only), then the measured case takes a fixed
number of predictor-corrector steps (one rate evaluation each) with a fixed dt on a
block of fluid with random smooth velocities; the time per step is the mean over the
steps after the first (neighbour-list rebuilds included as they fall). Memory per
particle is the growth of the peak resident set over the warmed-up process, divided
by the particle count.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


#: particles per side of the warm-up case: about 10^4 particles, past the thresholds above
#: which the pair loops (20,000 listed pairs) and the particle loops (8,000 particles) run
#: on all threads
WARM_SIDE = {2: 100, 3: 22}


def measure(dim: int, n_side: int, scheme: str, steps: int, warm_side: int | None = None) -> dict:
    sys.path.insert(0, str(HERE))
    import time

    from _common import block_case, machine_line, rss_bytes

    from sphkit.run.case import build_simulation

    reg, warm = block_case(dim, warm_side or WARM_SIDE[dim], scheme, steps=2)
    sim = build_simulation(warm, reg)
    sim.run(warm.run.t_end, warm.run.output_times)
    rss0, _ = rss_bytes()
    reg, case = block_case(dim, n_side, scheme, steps=steps)
    sim = build_simulation(case, reg)
    sim.system.evaluate()
    stamps: list[float] = []
    t0 = time.perf_counter()
    out = sim.run(case.run.t_end, case.run.output_times, case.run.series_interval, progress=lambda t, k: stamps.append(time.perf_counter()))
    wall = time.perf_counter() - t0
    _, peak = rss_bytes()
    n = sim.setup.n
    # the steps after the first (which pays the run's opening evaluation and neighbour build),
    # neighbour-list rebuilds included as they come
    per_step = (stamps[-1] - stamps[0]) / (len(stamps) - 1)
    nl = sim.search.update(__import__("numpy").ascontiguousarray(sim.P[:, :dim]))
    return {
        "dim": dim,
        "scheme": scheme,
        "n": n,
        "steps": out.steps,
        "wall": wall,
        "per_particle_step_ns": per_step / n * 1e9,
        "step_s": per_step,
        "bytes_per_particle": (peak - rss0) / n,
        "pairs_per_particle": nl.indices.size / n,
        "builds": out.neighbour_builds,
        "machine": machine_line(),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="only up to 10^5 (2D) and 10^4 (3D)")
    ap.add_argument("--child", nargs=4, metavar=("DIM", "NSIDE", "SCHEME", "STEPS"), help=argparse.SUPPRESS)
    ap.add_argument("--warm-side", type=int, default=None, help="particles per side of the warm-up case (default: 100 in 2D, 22 in 3D)")
    args = ap.parse_args()
    if args.child:
        dim, n_side, scheme, steps = args.child
        print(json.dumps(measure(int(dim), int(n_side), scheme, int(steps), args.warm_side)))
        return
    sizes = {2: [100, 316, 1000], 3: [22, 46, 100]}
    if args.quick:
        sizes = {2: [100, 316], 3: [22, 46]}
    rows = []
    for dim, sides in sizes.items():
        for side in sides:
            for scheme in ("standard", "corrected"):
                n = side**dim
                steps = max(21, min(200, int(2e7 / (n * 25))))
                out = subprocess.run(
                    [sys.executable, __file__, "--child", str(dim), str(side), scheme, str(steps),
                     *(["--warm-side", str(args.warm_side)] if args.warm_side else [])],
                    capture_output=True,
                    text=True,
                    check=True,
                )
                rows.append(json.loads(out.stdout.strip().splitlines()[-1]))
                r = rows[-1]
                print(f"  done {dim}D {scheme} N={r['n']}: {r['per_particle_step_ns']:.0f} ns/particle-step", file=sys.stderr)
    print(rows[-1]["machine"])
    print()
    print("| dim | scheme | particles | pairs/particle | steps | time per step [s] | time per particle-step [ns] | corrected / standard | peak memory per particle [bytes] |")
    print("|---:|---|---:|---:|---:|---:|---:|---:|---:|")
    standard = {(r["dim"], r["n"]): r["per_particle_step_ns"] for r in rows if r["scheme"] == "standard"}
    for r in rows:
        ratio = r["per_particle_step_ns"] / standard[(r["dim"], r["n"])] if r["scheme"] == "corrected" and (r["dim"], r["n"]) in standard else None
        print(
            f"| {r['dim']} | {r['scheme']} | {r['n']:,} | {r['pairs_per_particle']:.1f} | {r['steps']} | {r['step_s']:.4g} | "
            f"{r['per_particle_step_ns']:.0f} | {f'{ratio:.2f}' if ratio else ''} | {r['bytes_per_particle']:.0f} |"
        )


if __name__ == "__main__":
    main()
