"""What a parallel region costs to start, by OpenMP wait policy.

    python benchmarks/bench_regions.py [--n 5000] [--repeat 2000]

Runs a tiny parallel loop (``n`` additions on the machine's threads) back to back and
with 1 ms of serial work between the calls (a time step's Python and serial passes),
in a fresh process per policy: ``PASSIVE`` (workers sleep at once), libgomp's default
(spin for a while, then sleep), ``GOMP_SPINCOUNT=10000`` and ``ACTIVE`` (always spin).
The difference to the loop's own work is the cost of waking the workers.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys

CHILD = r"""
import sys, time
import numba, numpy as np

@numba.njit(parallel=True)
def touch(a):
    for i in numba.prange(a.size):
        a[i] += 1.0

n, repeat = int(sys.argv[1]), int(sys.argv[2])
a = np.zeros(n)
touch(a)
out = []
for gap in (0.0, 1e-3):
    t0 = time.perf_counter()
    for _ in range(repeat):
        touch(a)
        if gap:
            t1 = time.perf_counter()
            while time.perf_counter() - t1 < gap:
                pass
    out.append((time.perf_counter() - t0) / repeat - gap)
print(" ".join(f"{v:.9f}" for v in out))
"""

POLICIES = (
    ("OMP_WAIT_POLICY=PASSIVE", {"OMP_WAIT_POLICY": "PASSIVE"}),
    ("libgomp default (sphkit's)", {}),
    ("GOMP_SPINCOUNT=10000", {"GOMP_SPINCOUNT": "10000"}),
    ("OMP_WAIT_POLICY=ACTIVE", {"OMP_WAIT_POLICY": "ACTIVE"}),
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=5000)
    ap.add_argument("--repeat", type=int, default=2000)
    args = ap.parse_args()
    print(f"machine: {os.cpu_count()} cores; load average {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    print()
    print("| wait policy | back to back [us per region] | after 1 ms of serial work [us per region] |")
    print("|---|---:|---:|")
    for label, extra in POLICIES:
        env = {k: v for k, v in os.environ.items() if k not in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT")}
        env.update(extra)
        res = subprocess.run(
            [sys.executable, "-c", CHILD, str(args.n), str(args.repeat)], env=env, capture_output=True, text=True, check=True
        )
        back, gap = (float(v) for v in res.stdout.split())
        print(f"| {label} | {back * 1e6:.1f} | {gap * 1e6:.1f} |")


if __name__ == "__main__":
    main()
