"""PySPH's elliptical drop as reference points for the cost study's error-cost figure.

    python benchmarks/pysph_pareto_points.py --pysph-python /path/to/pysph-venv/bin/python \
        [--nx 20 40 80] [--threads 1] [--out results/pysph_drop_points.csv]
    SPHKIT_PYSPH_PYTHON=/path/to/pysph-venv/bin/python python benchmarks/pysph_pareto_points.py

Runs PySPH 1.0b2's elliptical-drop example (its WCSPH scheme with the cubic spline, as in
``bench_pysph_drop.py``: Tait c0 = 1400, gamma = 7, alpha = 0.1, XSPH 0.5, EPEC, CFL 0.3)
on its lattice at each ``--nx`` (dx = 1/nx) up to t = 8 ms, the time at which
``studies/elliptical_drop_cost.yaml`` measures, and writes one line per run to a CSV file
that the study reads (``report.reference_points``): the code, the layout, the particle
count, PySPH's own "Run took" wall time (start-up and compilation excluded, as sphkit's
case wall time excludes them) and ``ab_error_extent`` measured from PySPH's last output as
sphkit's ``semi_axes`` metric measures it: ``a = (max x - min x)/2``,
``b = (max y - min y)/2`` against the exact ``a b = R^2 = 1`` (the unit drop keeps its
area). Also written: PySPH's own b error (``max y`` against ``1/a`` of its
``exact_solution``), the steps, the threads and the command.

One thread by default: ``sphkit study run`` gives each case ``cores // workers`` threads,
one per case with its default of one worker per core. The runs here are made one after
another, alone on the machine (a study run has two cases at once on two cores): the
times are not alternated with the study's, so the report compares them roughly.
"""

from __future__ import annotations

import argparse
import csv
import datetime as _dt
import os
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_pysph_drop import PYSPH_ENV, PysphBench  # noqa: E402

T_END = 0.008

COLUMNS = ["method", "group", "particles", "wall_time", "ab_error_extent", "b_error_max_y", "t", "steps", "threads", "load", "command"]


def run_one(bench: PysphBench, nx: int, threads: int) -> dict[str, object]:
    run = bench.run(nx, "cubic_spline", threads, t_end=T_END)
    return {
        "method": f"PySPH {bench.version} (WCSPH example)",
        "group": "lattice",
        "particles": run.n,
        "wall_time": run.timing.wall,
        "ab_error_extent": run.a_extent * run.b_extent - 1.0,
        "b_error_max_y": run.max_y / run.b_exact - 1.0,
        "t": run.t,
        "steps": run.steps,
        "threads": threads,
        "load": run.timing.load_before,
        "command": " ".join(run.command),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pysph-python", type=Path, default=None, help=f"the PySPH venv's interpreter (default: ${PYSPH_ENV})")
    ap.add_argument("--nx", type=int, nargs="+", default=[20, 40, 80], help="lattice resolutions, dx = 1/nx (default 20 40 80)")
    ap.add_argument("--threads", type=int, default=1, help="OpenMP threads of PySPH (default 1, as a case of a study run)")
    ap.add_argument("--out", type=Path, default=Path("results/pysph_drop_points.csv"), help="the CSV file to write")
    args = ap.parse_args(argv)
    python = args.pysph_python or (Path(os.environ[PYSPH_ENV]) if os.environ.get(PYSPH_ENV) else None)
    if python is None:
        raise SystemExit(f"pysph_pareto_points: give the PySPH interpreter with --pysph-python or ${PYSPH_ENV}")
    if not python.exists():
        raise SystemExit(f"pysph_pareto_points: {python}: no such interpreter")
    with tempfile.TemporaryDirectory(prefix="sphkit_pysph_points_") as tmp:
        bench = PysphBench(python, Path(tmp), ["--pfreq", "1000000"])
        rows = []
        for nx in args.nx:
            try:
                row = run_one(bench, nx, args.threads)
            except RuntimeError as exc:  # PySPH failed or its output does not match the run
                raise SystemExit(f"pysph_pareto_points: nx = {nx}: {exc}") from None
            print(
                f"nx = {nx}: {row['particles']} particles, {row['steps']} steps, {row['wall_time']:.3g} s, "
                f"ab - 1 = {100 * row['ab_error_extent']:+.3f} %, b error (max y) {100 * row['b_error_max_y']:+.3f} %",
                flush=True,
            )
            rows.append(row)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp_out = args.out.with_suffix(args.out.suffix + ".tmp")
    with tmp_out.open("w", newline="") as fh:
        fh.write(f"# PySPH {bench.version}'s elliptical drop at t = {T_END} s, made {_dt.datetime.now():%Y-%m-%d %H:%M} by benchmarks/pysph_pareto_points.py\n")
        fh.write(f"# on {os.cpu_count()} cores; one run after another, not alternated with the study's cases\n")
        writer = csv.DictWriter(fh, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    tmp_out.replace(args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
