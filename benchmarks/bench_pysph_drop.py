"""sphkit against PySPH 1.0b2 on PySPH's elliptical-drop example: speed at identical error.

    python benchmarks/bench_pysph_drop.py --pysph-python /path/to/pysph-venv/bin/python \
        [--nx 40 80] [--threads 1 2] [--kernel cubic_spline gaussian] [--repeat 3]
    SPHKIT_PYSPH_PYTHON=/path/to/pysph-venv/bin/python python benchmarks/bench_pysph_drop.py

For every kernel, resolution ``nx`` (lattice spacing ``dx = 1/nx``) and thread count this runs

- sphkit, in this process, with the configuration equivalent to PySPH's WCSPH
  scheme of the example (Tait EOS with c0 = 1400 and gamma = 7, continuity
  ``sum_j m_j v_ij . grad W_ij``, Monaghan viscosity alpha = 0.1, XSPH eps = 0.5,
  the explicit midpoint rule = PySPH's EPEC) with PySPH's own time-step criterion
  (``signal="pysph"`` of :class:`sphkit.numerics.timestep.TimestepControl`: the pair signal
  speed with c0, CFL 0.3 on both limits, the 50-step start-up ramp), so that both
  codes take the same steps (``--timestep sphkit`` uses sphkit's ``c + |v|``), and
- PySPH, in a subprocess of the PySPH interpreter (its own venv: PySPH is not a
  dependency of sphkit; see benchmarks/README_pysph.md), with OpenMP: the shipped
  example for ``gaussian`` (it sets ``Gaussian(dim=2)``) and, for ``cubic_spline``,
  a copy of the installed example written to a temporary directory with
  ``CubicSpline(dim=2)`` instead.

The PySPH interpreter comes from ``--pysph-python`` or the environment variable
``SPHKIT_PYSPH_PYTHON``; without either, only sphkit's columns are printed.

Time ratios, not times: the machine is shared, so the two codes run alternately
(sphkit first in odd repeats, PySPH first in even ones), ``--repeat`` times per
case, and the table gives the median and the range of the per-repeat ratios of
wall time and of throughput (particle-steps per second), with the error of the
semi-major axis ``b = max(y)`` at t = 0.0076 s of both codes against ``1/a`` from
the example's own ``exact_solution(tf)``. Both codes get the same thread count.
OpenMP's wait policy is each code's best on this machine: sphkit runs with its default
(libgomp's spin-then-sleep, with fewer threads while other processes are busy:
``sphkit.contract.cores``) unless ``OMP_WAIT_POLICY`` is set; PySPH with
``--pysph-wait-policy`` (default ``PASSIVE``, its fastest here: ``default`` leaves the
variable unset, libgomp's spin-then-sleep, and ``ACTIVE`` always spins).
sphkit's run time excludes assembly, JIT compilation and the first evaluation
(reported as start-up); PySPH's is its "Run took".
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import statistics
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

T_END = 0.0076
REPO = Path(__file__).resolve().parent.parent
PYSPH_ENV = "SPHKIT_PYSPH_PYTHON"

#: sphkit's kernel name -> PySPH's kernel class
PYSPH_KERNELS = {"gaussian": "Gaussian", "cubic_spline": "CubicSpline"}

STUDY = """\
study: bench_pysph_drop
description: PySPH's WCSPH elliptical drop (pysph.examples.elliptical_drop), nx = {nx}
scene:
  name: elliptical_drop
  radius: 1.0
  rho0: 1.0
  omega: 100.0
  layout: {{kind: lattice, dx: {dx!r}}}
scheme:
  kernel: {kernel}
  h_factor: 1.3
  eos: {{name: tait, c0: 1400.0, gamma: 7.0}}
  formulation: {{name: symmetric, continuity_weights: mass, continuity_velocity: raw}}
  viscosity: {{name: monaghan_artificial, alpha: 0.1, beta: 0.0}}
  corrections: [{{name: xsph, eps: 0.5}}]
  integrator: midpoint
  timestep: {{mode: adaptive, cfl: 0.3, force_factor: 0.3{signal}}}
run:
  t_end: {t_end!r}
  output_times: [{t_end!r}]
  series_interval: {t_end!r}
outputs:
  dir: results/bench_pysph_drop
"""

# Runs in the PySPH interpreter: the final output of a run directory, and the
# example's own exact solution at its time.
PYSPH_READER = r"""
import json, sys
from pysph.solver.utils import get_files, load
from pysph.examples.elliptical_drop import exact_solution
files = get_files(sys.argv[1])
data = load(files[-1])
fluid = data['arrays']['fluid']
sd = data['solver_data']
t = float(sd['t'])
a = exact_solution(t)[0]
print(json.dumps({'file': files[-1], 't': t, 'count': int(sd['count']),
                  'n': int(fluid.get_number_of_particles()),
                  'max_y': float(fluid.y.max()), 'b_exact': float(1.0 / a),
                  'a_extent': 0.5 * float(fluid.x.max() - fluid.x.min()),
                  'b_extent': 0.5 * float(fluid.y.max() - fluid.y.min())}))
"""


# -- the machine ----------------------------------------------------------------------


def loadavg() -> str:
    try:
        return " ".join(f"{v:.2f}" for v in os.getloadavg())
    except OSError:
        return "n/a"


class CpuWatch:
    """CPU used by other processes (in cores) between construction and :meth:`stop`."""

    def __init__(self) -> None:
        from sphkit.contract.cores import machine_busy, own_cpu

        self._busy, self._own = machine_busy, own_cpu
        self.t0 = time.perf_counter()
        self.j0 = machine_busy()
        self.own0 = own_cpu(children=True)

    def stop(self) -> float:
        wall = time.perf_counter() - self.t0
        j1 = self._busy()
        if self.j0 is None or j1 is None or wall <= 0.0:
            return math.nan
        return max(0.0, ((j1 - self.j0) - (self._own(children=True) - self.own0)) / wall)


@dataclass
class Timing:
    wall: float
    startup: float
    others: float
    load_before: str


# -- sphkit ---------------------------------------------------------------------------


@dataclass
class SphkitRun:
    n: int
    steps: int
    evaluations: int
    timing: Timing
    max_y: float
    b_exact: float


class SphkitBench:
    def __init__(self, timestep: str):
        import sphkit
        from sphkit.run.case import build_simulation
        from sphkit.study import load_study_text

        self.registry = sphkit.build_registry()
        self._load = load_study_text
        self._build = build_simulation
        self.timestep = timestep
        self.first_startup: dict[str, float] = {}

    def simulation(self, nx: int, kernel: str, t_end: float = T_END):
        # PySPH's WCSPH criterion: CFL 0.3 on the pair signal (with c0, from the EOS) and on
        # the force limit, its n_damp = 50 start-up ramp
        signal = ", signal: pysph, ramp_steps: 50" if self.timestep == "pysph" else ""
        text = STUDY.format(nx=nx, dx=1.0 / nx, kernel=kernel, t_end=t_end, signal=signal)
        (case,) = self._load(text, self.registry, file="<bench_pysph_drop>").cases()
        return case, self._build(case, self.registry)

    def warm_up(self, kernel: str) -> float:
        """Compile (or load from the cache) everything the run loop calls, untimed: at a
        size below and one above the particle count from which sphkit's per-particle
        loops run in parallel (``sphkit.contract.jit.PARTICLE_LOOPS_PARALLEL_FROM``), on every
        thread count."""
        import numba

        t0 = time.perf_counter()
        for nx in (10, 60):
            for threads in sorted({1, numba.config.NUMBA_NUM_THREADS}):
                numba.set_num_threads(threads)
                case, sim = self.simulation(nx, kernel, t_end=2e-5)
                out = sim.run(case.run.t_end, case.run.output_times, case.run.series_interval)
                if out.status != "completed":
                    raise RuntimeError(f"sphkit warm-up failed: {out.status} {out.reason}")
        self.first_startup[kernel] = time.perf_counter() - t0
        return self.first_startup[kernel]

    def run(self, nx: int, kernel: str, threads: int) -> SphkitRun:
        import numba

        numba.set_num_threads(threads)
        t0 = time.perf_counter()
        case, sim = self.simulation(nx, kernel)
        startup = time.perf_counter() - t0
        load = loadavg()
        watch = CpuWatch()
        out = sim.run(case.run.t_end, case.run.output_times, case.run.series_interval)
        others = watch.stop()
        if out.status != "completed":
            raise RuntimeError(f"sphkit nx={nx} {kernel}: {out.status} {out.reason}")
        view = sim.view()
        final = out.series[-1]
        return SphkitRun(
            n=sim.setup.n,
            steps=out.steps,
            evaluations=out.evaluations,
            timing=Timing(out.wall_time, startup, others, load),
            max_y=float(view.x[:, 1].max()),
            b_exact=float(final.get("b_exact", math.nan)),
        )


# -- PySPH ----------------------------------------------------------------------------


@dataclass
class PysphRun:
    n: int
    steps: int
    timing: Timing
    max_y: float
    b_exact: float
    t: float
    command: list[str] = field(default_factory=list)
    #: half the extents of the last output, ``(max - min) / 2`` in x and in y
    a_extent: float = math.nan
    b_extent: float = math.nan


class PysphBench:
    def __init__(self, python: Path, scratch: Path, extra_args: list[str], wait_policy: str = "PASSIVE"):
        self.python = str(python)
        self.scratch = scratch
        self.extra_args = extra_args
        self.wait_policy = wait_policy
        self.env = {k: v for k, v in os.environ.items() if k not in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT", "PYTHONPATH")}
        if wait_policy != "default":
            self.env["OMP_WAIT_POLICY"] = wait_policy
        self._scripts: dict[str, list[str]] = {}
        self.version = self._py("import pysph; print(pysph.__version__)").strip()

    def _py(self, code: str, *args: str) -> str:
        out = subprocess.run([self.python, "-c", code, *args], env=self.env, capture_output=True, text=True)
        if out.returncode != 0:
            raise RuntimeError(f"{self.python} failed:\n{out.stderr}")
        return out.stdout

    def example(self, kernel: str) -> list[str]:
        """The command prefix that runs the example with ``kernel``."""
        if kernel in self._scripts:
            return self._scripts[kernel]
        if kernel == "gaussian":
            cmd = [self.python, "-m", "pysph.examples.elliptical_drop"]  # the shipped example
        else:
            src_path = self._py("import pysph.examples.elliptical_drop as m; print(m.__file__)").strip()
            text = Path(src_path).read_text()
            cls = PYSPH_KERNELS[kernel]
            replaced = text.replace("from pysph.base.kernels import Gaussian", f"from pysph.base.kernels import {cls}")
            replaced = replaced.replace("kernel = Gaussian(dim=2)", f"kernel = {cls}(dim=2)")
            if replaced.count(f"{cls}(dim=2)") != 1 or "Gaussian(" in replaced:
                raise RuntimeError(f"could not switch the kernel of {src_path} to {cls}: the example changed")
            script = self.scratch / f"elliptical_drop_{kernel}.py"
            script.write_text(replaced)
            cmd = [self.python, str(script)]
        self._scripts[kernel] = cmd
        return cmd

    def run(self, nx: int, kernel: str, threads: int, t_end: float = T_END) -> PysphRun:
        out = self.scratch / f"pysph_{kernel}_{nx}"
        shutil.rmtree(out, ignore_errors=True)
        until = [] if t_end == T_END else ["--tf", repr(t_end)]  # (T_END is the example's own tf)
        cmd = [*self.example(kernel), "--openmp", "--nx", str(nx), *until, "-d", str(out), "-q", *self.extra_args]
        load = loadavg()
        watch = CpuWatch()
        env = dict(self.env, OMP_NUM_THREADS=str(threads))
        proc = subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=self.scratch)
        others = watch.stop()
        log = proc.stdout + proc.stderr
        # with -q the timings go only to the log file in the output directory
        log += "".join(f.read_text(errors="replace") for f in sorted(out.glob("*.log")))
        if proc.returncode != 0:
            raise RuntimeError(f"PySPH nx={nx} {kernel} failed ({' '.join(cmd)}):\n{log[-3000:]}")

        def grab(pattern: str) -> str:
            m = re.search(pattern, log)
            if m is None:
                raise RuntimeError(f"PySPH output lacks {pattern!r}:\n{log[-3000:]}")
            return m.group(1)

        n = int(grab(r"Elliptical drop :: (\d+) particles"))
        setup = float(grab(r"Setup took: ([0-9.eE+-]+) secs"))
        run = float(grab(r"Run took: ([0-9.eE+-]+) secs"))
        final = json.loads(self._py(PYSPH_READER, str(out)).strip().splitlines()[-1])
        if final["n"] != n or abs(final["t"] - t_end) > 1e-9:
            raise RuntimeError(f"PySPH final output {final} does not match the run ({n} particles, t = {t_end})")
        timing = Timing(run, setup, others, load)
        return PysphRun(
            n, final["count"], timing, final["max_y"], final["b_exact"], final["t"], cmd, final["a_extent"], final["b_extent"]
        )


# -- the table ------------------------------------------------------------------------


def _fmt_err(x: float) -> str:
    return f"{100.0 * x:+.3f} %"


def _rate(n: int, steps: int, wall: float) -> float:
    return n * steps / wall if wall > 0 else math.nan


def _spread(values: list[float]) -> str:
    return f"{statistics.median(values):.2f} [{min(values):.2f}-{max(values):.2f}]"


@dataclass
class Row:
    nx: int
    threads: int
    sphkit: list[SphkitRun]
    pysph: list[PysphRun]


def table(rows: list[Row]) -> str:
    have_pysph = any(r.pysph for r in rows)
    if not have_pysph:
        head = "| nx | threads | particles | steps | sphkit run [s] median [range] | particle-steps/s | error of b |"
        lines = [head, "|---:|---:|---:|---:|---|---:|---:|"]
        for r in rows:
            s0 = r.sphkit[0]
            walls = [s.timing.wall for s in r.sphkit]
            err = s0.max_y / s0.b_exact - 1.0
            lines.append(
                f"| {r.nx} | {r.threads} | {s0.n} | {s0.steps} | {_spread(walls)} | {_rate(s0.n, s0.steps, statistics.median(walls)):.3g} | {_fmt_err(err)} |"
            )
        return "\n".join(lines)
    head = (
        "| nx | threads | particles | steps sphkit / PySPH | sphkit run [s] | PySPH run [s] "
        "| time ratio PySPH/sphkit, median [range] | throughput ratio sphkit/PySPH, median [range] "
        "| error of b sphkit | error of b PySPH | others' CPU [cores] |"
    )
    lines = [head, "|---:|---:|---:|---|---:|---:|---|---|---:|---:|---:|"]
    for r in rows:
        pairs = list(zip(r.sphkit, r.pysph, strict=True))
        s0, p0 = r.sphkit[0], r.pysph[0]
        time_ratios = [p.timing.wall / s.timing.wall for s, p in pairs]
        rate_ratios = [_rate(s.n, s.steps, s.timing.wall) / _rate(p.n, p.steps, p.timing.wall) for s, p in pairs]
        others = max(max(s.timing.others, p.timing.others) for s, p in pairs)
        same_n = "" if s0.n == p0.n else " (differ!)"
        lines.append(
            f"| {r.nx} | {r.threads} | {s0.n}{same_n} | {s0.steps} / {p0.steps} "
            f"| {statistics.median(s.timing.wall for s in r.sphkit):.2f} | {statistics.median(p.timing.wall for p in r.pysph):.2f} "
            f"| {_spread(time_ratios)} | {_spread(rate_ratios)} "
            f"| {_fmt_err(s0.max_y / p0.b_exact - 1.0)} | {_fmt_err(p0.max_y / p0.b_exact - 1.0)} | {others:.2f} |"
        )
    return "\n".join(lines)


def _git_state() -> str:
    try:
        head = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(REPO), "status", "--porcelain", "--", "sphkit", "plugins"], capture_output=True, text=True).stdout.strip()
    except OSError:
        return "unknown"
    return head + (" with uncommitted changes in sphkit/ or plugins/" if dirty else "")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--nx", type=int, nargs="+", default=[40, 80], help="lattice resolutions, dx = 1/nx (default 40 80)")
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2], help="thread counts for both codes (default 1 2)")
    ap.add_argument("--kernel", nargs="+", default=["cubic_spline", "gaussian"], choices=sorted(PYSPH_KERNELS))
    ap.add_argument("--pysph-python", type=Path, default=None, help=f"the PySPH venv's interpreter (default: ${PYSPH_ENV})")
    ap.add_argument("--no-pysph", action="store_true", help="sphkit's columns only")
    ap.add_argument("--repeat", type=int, default=3, help="alternating timed runs per code and case (default 3)")
    ap.add_argument("--timestep", choices=["pysph", "sphkit"], default="pysph", help="sphkit's time-step criterion: PySPH's (default, same steps) or its own")
    ap.add_argument("--pysph-args", default="--pfreq 1000000", help="extra arguments for the PySPH example (default: '--pfreq 1000000', output at the start and end only)")
    ap.add_argument("--keep", type=Path, default=None, help="keep PySPH's run directories here (default: a temporary directory)")
    ap.add_argument(
        "--pysph-wait-policy",
        choices=["PASSIVE", "default", "ACTIVE"],
        default="PASSIVE",
        help="OMP_WAIT_POLICY for PySPH (default PASSIVE, its fastest on the 2-core machine; 'default' leaves it unset)",
    )
    args = ap.parse_args(argv)

    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    scratch = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="bench_pysph_drop_"))
    scratch.mkdir(parents=True, exist_ok=True)
    pysph_python = None if args.no_pysph else (args.pysph_python or (Path(os.environ[PYSPH_ENV]) if os.environ.get(PYSPH_ENV) else None))
    pysph = PysphBench(pysph_python, scratch, args.pysph_args.split(), args.pysph_wait_policy) if pysph_python else None

    import numba

    import sphkit
    import sphkit.contract.jit  # noqa: F401

    print(f"# sphkit vs PySPH: elliptical drop (pysph.examples.elliptical_drop), t_end = {T_END} s\n")
    print(f"- sphkit {getattr(sphkit, '__version__', '?')} at {_git_state()}; numba {numba.__version__}; time step: {args.timestep}'s criterion")
    if pysph is not None:
        print(f"- PySPH {pysph.version} ({pysph.python}), cython backend, --openmp, extra args: {' '.join(pysph.extra_args) or '-'}")
    else:
        print(f"- PySPH: not run (no --pysph-python and no ${PYSPH_ENV})")
    sphkit_policy = os.environ.get("OMP_WAIT_POLICY") or "libgomp default (spin, then sleep) with sphkit.contract.cores"
    pysph_policy = pysph.wait_policy if pysph is not None else "-"
    print(f"- machine: {os.cpu_count()} CPUs; load average at start {loadavg()}; OpenMP wait policy: sphkit {sphkit_policy}, PySPH {pysph_policy}")
    print(f"- {args.repeat} alternating runs per case; ratios are per pair of runs, median [range]\n")

    bench = SphkitBench(args.timestep)
    try:
        for kernel in args.kernel:
            log(f"[{kernel}] sphkit warm-up (compilation or cache load)")
            warm = bench.warm_up(kernel)
            if pysph is not None:
                log(f"[{kernel}] PySPH warm-up (compiles the generated extension once, untimed)")
                pysph.run(10, kernel, 1)
            rows = []
            for nx in args.nx:
                for threads in args.threads:
                    row = Row(nx, threads, [], [])
                    for rep in range(args.repeat):
                        order = ("sphkit", "pysph") if rep % 2 == 0 else ("pysph", "sphkit")
                        for code in order:
                            if code == "sphkit":
                                r = bench.run(nx, kernel, threads)
                                row.sphkit.append(r)
                            elif pysph is not None:
                                r = pysph.run(nx, kernel, threads)
                                row.pysph.append(r)
                            else:
                                continue
                            log(f"[{kernel}] nx={nx} threads={threads} #{rep + 1} {code}: {r.n} particles, {r.steps} steps, "
                                f"run {r.timing.wall:.2f} s, load {r.timing.load_before}, others {r.timing.others:.2f} cores")
                    rows.append(row)
            print(f"## kernel: {kernel}" + (f" (PySPH: {PYSPH_KERNELS[kernel]})" if pysph else ""))
            print()
            print(f"numba threading layer {numba.threading_layer()}; load average after the runs: {loadavg()}; sphkit's first start-up (JIT compilation or cache load): {warm:.2f} s\n")
            print(table(rows))
            print()
            ref = "PySPH's exact_solution(tf), 1/a" if pysph else "sphkit's ODE solution"
            print(f"- error of b: max(y) at t = {T_END} s over the exact semi-major axis ({ref}) minus 1")
            for r in rows:
                if r.pysph:
                    s0, p0 = r.sphkit[0], r.pysph[0]
                    print(f"- nx={r.nx}, {r.threads} thread(s): max(y) sphkit {s0.max_y:.10f}, PySPH {p0.max_y:.10f} (difference {s0.max_y - p0.max_y:+.2e}); "
                          f"b_exact PySPH {p0.b_exact:.10g}, sphkit {s0.b_exact:.10g}")
            print()
    finally:
        if args.keep is None:
            shutil.rmtree(scratch, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
