"""Cold and warm start-up: the first run compiles the hot loops with numba (and
caches them on disk), the second loads them.

    python benchmarks/bench_startup.py

Runs ``sphkit study run`` twice on a one-step study of the three paper variants with
a fresh, private numba cache directory, and reports the wall time of each process and
the start-up (assembly + compilation + first evaluation) that each case logs. The
three cases run in a pool of two worker processes (the default on two cores), each
of which starts Python and imports sphkit; a last warm run of one case shows the
start without a pool.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

STUDY = """
study: startup
scene: {name: elliptical_drop, layout: {kind: lattice, dx: 0.1}}
scheme:
  kernel: cubic_spline
  eos: {name: tait, B: 285.714e6}
  formulation: symmetric
  viscosity: {name: monaghan_artificial, alpha: 0.01}
  corrections: [xsph]
  integrator: predictor_corrector
  timestep: {mode: fixed, dt: 1.0e-6}
variants:
  standard: {}
  corrected:
    formulation: stress_divergence
    viscosity: {name: newtonian, mu: 1.0e-3}
    corrections: [kernel_renormalisation, gradient_correction]
  standard_corrected:
    corrections: [kernel_renormalisation, gradient_correction]
run: {t_end: 1.0e-6}
outputs: {snapshots: none}
"""


def main() -> None:
    sphkit_bin = Path(sys.executable).with_name("sphkit")
    with tempfile.TemporaryDirectory() as tmp:
        study = Path(tmp) / "startup.yaml"
        study.write_text(STUDY)
        env = dict(os.environ, NUMBA_CACHE_DIR=str(Path(tmp) / "numba_cache"))
        print(f"load average {os.getloadavg()[0]:.2f}")
        print("| run | process wall time [s] | start-up per case [s] (standard, corrected, standard_corrected) |")
        print("|---|---:|---|")
        for label in ("cold (empty cache)", "warm (cached)", "warm again"):
            out_dir = Path(tmp) / f"out_{label.split()[0]}_{time.time_ns()}"
            t = time.perf_counter()
            subprocess.run([str(sphkit_bin), "study", "run", str(study), "-o", str(out_dir), "--no-report"], env=env, check=True, capture_output=True)
            wall = time.perf_counter() - t
            starts = []
            for name in ("standard", "corrected", "standard_corrected"):
                log = (out_dir / name / "log.txt").read_text()
                starts.append(float(re.search(r"start-up .*?: ([0-9.]+) s", log).group(1)))
            print(f"| {label} | {wall:.2f} | {', '.join(f'{s:.2f}' for s in starts)} |")
        # one case (the standard variant alone): runs in the calling process, no pool to start
        out_dir = Path(tmp) / f"out_one_{time.time_ns()}"
        t = time.perf_counter()
        subprocess.run(
            [str(sphkit_bin), "study", "run", str(study), "-o", str(out_dir), "--no-report", "--only", "standard"],
            env=env, check=True, capture_output=True,
        )
        print(f"| warm, one case (`--only standard`, no worker pool) | {time.perf_counter() - t:.2f} | - |")
        import_t = subprocess.run(
            [sys.executable, "-c", "import time; t=time.perf_counter(); import sphkit, numba, sphkit.engine.simulation; print(time.perf_counter()-t)"],
            capture_output=True, text=True, check=True, env=env,
        ).stdout.strip()
        print(f"\n`import sphkit.engine.simulation` (numba included): {float(import_t):.2f} s")


if __name__ == "__main__":
    main()
