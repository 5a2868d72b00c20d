"""Dam break side by side: PySPH 1.0b2's ``dam_break_2d`` and sphkit at the same resolutions.

Both codes collapse a water column twice as high as wide (Martin & Moyce's n^2 = 2) and the
surge front is read the same way from each: the water's edge, the leading fluid particle
plus half a spacing, over the column's own initial width W (so Z(0) = 1), against
T = t sqrt(2 g / W). The table gives, per resolution L/dx, the fronts at T = 1.0 ... 3.0,
their relative difference, the mean relative error against Martin & Moyce (1952) over the
measured points up to T = 3, and the change of the front from the next coarser resolution.

PySPH is not a dependency of sphkit: it runs in its own virtual environment, whose
interpreter is given with ``--pysph-python`` or the environment variable
``SPHKIT_PYSPH_PYTHON`` (see benchmarks/README_pysph.md for the installation). Its
example sets the particle mass and h from module constants (dx = 0.03) whatever ``--dx``
says; the driver this script writes sets them from the resolution, m = rho0 dx^2 and
h = 1.3 dx, and changes nothing else (WCSPHScheme: Tait, c0 = 10 sqrt(2 g 2L), alpha = 0.1,
XSPH, Hughes-Graham wall correction, variable h, Wendland C2 kernel, PEC integrator,
column 1 m wide in a 4 m tank, so the front reaches the far wall at Z = 4, T = 3.3).

sphkit runs the ``pysph_wcsph`` and ``standard`` variants of ``studies/dam_break.yaml`` at
the same L/dx (or reads them from a finished run of that study, ``--sphkit-results``).

    python benchmarks/bench_pysph_dam_break.py --pysph-python /path/to/pysph-venv/bin/python
    SPHKIT_PYSPH_PYTHON=/path/to/python python benchmarks/bench_pysph_dam_break.py --resolution 20 40
    python benchmarks/bench_pysph_dam_break.py --sphkit-results results/dam_break --no-pysph
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "studies" / "dam_break.yaml"
DATA = ROOT / "plugins" / "sphkit_builtins" / "data" / "martin_moyce_1952_n2_2.csv"
#: Where both fronts are compared (the PySPH tank ends at Z = 4, reached at T = 3.3).
T_COMPARE = (1.0, 1.5, 2.0, 2.5, 3.0)
T_END = 3.2
VARIANTS = ("pysph_wcsph", "standard")

#: Run by the PySPH interpreter: the example with mass and h from the resolution.
PYSPH_DRIVER = textwrap.dedent(
    """
    from pysph.examples import dam_break_2d as example


    class DamBreakAtResolution(example.DamBreak2D):
        # the example builds its particles with the module's m and h (dx = 0.03)
        def create_particles(self):
            arrays = super().create_particles()
            for pa in arrays:
                pa.m[:] = example.ro * self.dx * self.dx
                pa.h[:] = self.hdx * self.dx
            return arrays


    if __name__ == "__main__":
        DamBreakAtResolution().run()
    """
)

#: Run by the PySPH interpreter on a run directory (also after a failed run): the leading
#: and trailing fluid particle of every output file, as one JSON line.
PYSPH_READER = textwrap.dedent(
    """
    import json, sys
    from pysph.solver.utils import get_files, iter_output

    rows = [(float(sd["t"]), float(pa.x.max()), float(pa.x.min())) for sd, pa in iter_output(get_files(sys.argv[1]), "fluid")]
    print("FRONTS " + json.dumps({"rows": rows}))
    """
)


def martin_moyce() -> tuple[np.ndarray, np.ndarray]:
    rows = [ln for ln in DATA.read_text().splitlines() if ln and not ln.startswith("#")][1:]
    data = np.array([[float(c) for c in ln.split(",")[:2]] for ln in rows])
    return data[:, 0], data[:, 1]


def experiment_error(T: np.ndarray, Z: np.ndarray, until: float = 3.0) -> float:
    """Mean of |Z - Z_exp| / Z_exp over the measured points with T <= until (and within the run)."""
    Te, Ze = martin_moyce()
    keep = (Te <= until) & (Te <= T.max())
    return float(np.mean(np.abs(np.interp(Te[keep], T, Z) - Ze[keep]) / Ze[keep]))


# -- PySPH --------------------------------------------------------------------------------


def run_pysph(python: str, resolution: int, scratch: Path, threads: int, log) -> dict:
    """The PySPH front ``(T, Z)`` at ``dx = 1 m / resolution``, to T_END (a run kept in
    ``scratch`` from before is read back, not repeated)."""
    driver = scratch / "dam_break_at_resolution.py"
    driver.write_text(PYSPH_DRIVER)
    out = scratch / f"pysph_{resolution}"
    saved = out / "fronts.json"
    if saved.exists():
        log(f"PySPH L/dx = {resolution}: read from {saved}")
        return _pysph_fronts(json.loads(saved.read_text()))
    width = 1.0  # the example's fluid_column_width
    tf = T_END * math.sqrt(width / (2.0 * 9.81))
    dx = width / resolution
    cmd = [python, str(driver), "--dx", repr(dx), "--tf", repr(tf), "--pfreq", "100", "-d", str(out), "-q"]
    if threads > 1:
        cmd.insert(2, "--openmp")
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    log(f"PySPH L/dx = {resolution}: {' '.join(cmd)}")
    start = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=scratch)
    wall = time.perf_counter() - start
    status = "completed" if done.returncode == 0 else f"failed (exit {done.returncode})"
    if done.returncode != 0:
        log(f"PySPH L/dx = {resolution} {status}; its output files up to then are used. stderr: {done.stderr[-500:]}")
    reader = scratch / "read_fronts.py"
    reader.write_text(PYSPH_READER)
    read = subprocess.run([python, str(reader), str(out)], capture_output=True, text=True, check=True)
    line = next(ln for ln in read.stdout.splitlines() if ln.startswith("FRONTS "))
    info = json.loads(line[len("FRONTS ") :])
    info.update(dx=dx, wall=wall, status=status)
    saved.write_text(json.dumps(info))
    return _pysph_fronts(info)


def _pysph_fronts(info: dict) -> dict:
    dx = info["dx"]
    rows = sorted(info["rows"])
    # the column's own width and left edge from its initial particles
    W = rows[0][1] - rows[0][2] + dx
    left = rows[0][2] - 0.5 * dx
    t = np.array([r[0] for r in rows])
    front = np.array([r[1] for r in rows]) + 0.5 * dx
    T = t * math.sqrt(2.0 * 9.81 / W)
    status = info["status"] if info["status"] == "completed" else f"{info['status']} at T = {T.max():.2f}"
    return {"T": T, "Z": (front - left) / W, "wall": info["wall"], "width": W, "status": status}


# -- sphkit -------------------------------------------------------------------------------


def run_sphkit(variant: str, resolution: int, threads: int, log) -> dict:
    import numba

    from sphkit.contract.registry import build_registry
    from sphkit.run.case import build_simulation
    from sphkit.study import dump_yaml, load_study_text, read_yaml

    doc = read_yaml(STUDY)
    L, g = doc["scene"]["width"], 9.81
    t_end = T_END * math.sqrt(L / (2.0 * g))
    doc["run"] = {"t_end": t_end, "series_interval": 0.05 * math.sqrt(L / (2.0 * g))}
    doc["sweep"] = {"product": {"scene.resolution": [resolution]}}
    doc["outputs"] = {"snapshots": "none"}
    registry = build_registry()
    case = next(c for c in load_study_text(dump_yaml(doc), registry).cases() if c.variant == variant)
    numba.set_num_threads(threads)
    sim = build_simulation(case, registry)
    log(f"sphkit {variant} L/dx = {resolution}: {sim.setup.summary}")
    start = time.perf_counter()
    outcome = sim.run(t_end, [], series_interval=0.05 * math.sqrt(L / (2.0 * g)))
    wall = time.perf_counter() - start
    if outcome.status != "completed":
        raise RuntimeError(f"sphkit {variant} at L/dx = {resolution}: {outcome.status}: {outcome.reason}")
    return {
        "T": np.array([r["T"] for r in outcome.series]),
        "Z": np.array([r["Z_front"] for r in outcome.series]),
        "wall": wall,
    }


def read_sphkit(results: Path, variant: str, resolution: int) -> dict | None:
    """The front of a finished case of studies/dam_break.yaml (its ``status.json`` and ``series.csv``)."""
    for status_file in sorted(results.glob("*/status.json")):
        status = json.loads(status_file.read_text())
        if status.get("variant") != variant or status.get("sweep", {}).get("scene.resolution") != resolution:
            continue
        if status.get("status") != "completed":
            return None
        series = list(csv.DictReader((status_file.parent / "series.csv").open()))
        return {
            "T": np.array([float(r["T"]) for r in series]),
            "Z": np.array([float(r["Z_front"]) for r in series]),
            "wall": float(status.get("wall_time", math.nan)),
        }
    return None


# -- the table ----------------------------------------------------------------------------


def at(run: dict | None, T: float) -> float:
    if run is None or T > run["T"].max() + 1e-9:
        return math.nan
    return float(np.interp(T, run["T"], run["Z"]))


def table(resolutions: list[int], runs: dict[tuple[str, int], dict | None]) -> str:
    codes = ["pysph", *VARIANTS]
    label = {"pysph": "PySPH dam_break_2d", "pysph_wcsph": "sphkit pysph_wcsph", "standard": "sphkit standard"}
    lines = [
        "| L/dx | code | " + " | ".join(f"Z(T={T:g})" for T in T_COMPARE)
        + " | mean rel. error vs Martin & Moyce (T <= 3) | max change from coarser (T <= 3) | wall [s] | status |",
        "|---|---|" + "---:|" * (len(T_COMPARE) + 3) + "---|",
    ]
    for k, res in enumerate(resolutions):
        for code in codes:
            run = runs.get((code, res))
            if run is None:
                continue
            coarser = runs.get((code, resolutions[k - 1])) if k > 0 else None
            change = max((abs(at(run, T) - at(coarser, T)) for T in T_COMPARE), default=math.nan) if coarser else math.nan
            lines.append(
                f"| {res} | {label[code]} | " + " | ".join(f"{at(run, T):.3f}" for T in T_COMPARE)
                + f" | {experiment_error(run['T'], run['Z']):.3f} | {change:.3f} | {run['wall']:.0f} | {run.get('status', 'completed')} |"
            )
    lines.append("")
    lines.append("sphkit against PySPH at the same L/dx, (Z_sphkit - Z_PySPH) / Z_PySPH:")
    lines.append("")
    lines.append("| L/dx | variant | " + " | ".join(f"T={T:g}" for T in T_COMPARE) + " | mean |abs| |")
    lines.append("|---|---|" + "---:|" * (len(T_COMPARE) + 1))
    for res in resolutions:
        ref = runs.get(("pysph", res))
        for variant in VARIANTS:
            run = runs.get((variant, res))
            if ref is None or run is None:
                continue
            rel = [(at(run, T) - at(ref, T)) / at(ref, T) for T in T_COMPARE]
            lines.append(f"| {res} | {variant} | " + " | ".join(f"{r:+.3f}" for r in rel) + f" | {np.nanmean(np.abs(rel)):.3f} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--resolution", type=int, nargs="+", default=[20, 40, 80], help="L/dx (default 20 40 80)")
    ap.add_argument("--pysph-python", default=os.environ.get("SPHKIT_PYSPH_PYTHON"),
                    help="the PySPH venv's interpreter (default: $SPHKIT_PYSPH_PYTHON)")
    ap.add_argument("--no-pysph", action="store_true", help="sphkit's rows only")
    ap.add_argument("--no-sphkit", action="store_true", help="PySPH's rows only")
    ap.add_argument("--sphkit-results", type=Path, default=None,
                    help="read sphkit's fronts from a finished run of studies/dam_break.yaml instead of running them")
    ap.add_argument("--threads", type=int, default=1, help="threads per run, both codes (default 1)")
    ap.add_argument("--keep", type=Path, default=None,
                    help="keep PySPH's run directories here; a run found there is read back instead of repeated")
    args = ap.parse_args(argv)

    def log(msg: str) -> None:
        print(f"# {msg}", file=sys.stderr, flush=True)

    if not args.no_pysph and not args.pysph_python:
        ap.error("give the PySPH interpreter with --pysph-python or SPHKIT_PYSPH_PYTHON (or --no-pysph)")
    runs: dict[tuple[str, int], dict | None] = {}
    scratch_dir = args.keep or Path(tempfile.mkdtemp(prefix="bench_pysph_dam_break_"))
    scratch_dir.mkdir(parents=True, exist_ok=True)
    for res in args.resolution:
        if not args.no_pysph:
            runs[("pysph", res)] = run_pysph(args.pysph_python, res, scratch_dir, args.threads, log)
        for variant in () if args.no_sphkit else VARIANTS:
            if args.sphkit_results is not None:
                found = read_sphkit(args.sphkit_results, variant, res)
                if found is None:
                    log(f"sphkit {variant} L/dx = {res}: no completed case in {args.sphkit_results}")
                runs[(variant, res)] = found
            else:
                runs[(variant, res)] = run_sphkit(variant, res, args.threads, log)
    print(f"# dam break, n^2 = 2; machine: {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}; threads per run: {args.threads}")
    print(table(args.resolution, runs))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
