"""sphkit against PySPH 1.0b2 on PySPH's viscous examples, both measured by sphkit's metrics.

    python benchmarks/bench_pysph_viscous.py --pysph-python /path/to/pysph-venv/bin/python
    SPHKIT_PYSPH_PYTHON=/path/to/python python benchmarks/bench_pysph_viscous.py --case poiseuille \
        [--variant standard_morris transport] [--n-across 60 40] [--threads 2]
    python benchmarks/bench_pysph_viscous.py --case cavity --variant transport --nx 50 --skip-pysph
    python benchmarks/bench_pysph_viscous.py --t-scale 0.01     # a quick check of the pipeline

Two examples, each run by both codes in this one invocation (time ratios only within it):

- ``poiseuille``: PySPH's ``pysph.examples.poiseuille`` (transport-velocity scheme, 60
  particles across a channel ``L = 1`` wide, ``nu = 0.01``, ``F = 1e-5``, ``Re = 0.0125``,
  to ``t = 100``, i.e. ``t nu / L^2 = 1``) against the cases of ``studies/poiseuille.yaml``
  (Morris's SI units, ``L = 1e-3 m``, ``nu = 1e-6 m^2/s``, to ``t = 1 s``: the same
  dimensionless problem) at ``--n-across`` particles across (default 60 and 40);
- ``cavity``: PySPH's ``pysph.examples.cavity`` (TVF, ``Re = 100``, to ``t = 10 L/U``) at
  ``--nx`` (default 50) against the cases of ``studies/lid_driven_cavity.yaml`` at the same
  ``nx``.

PySPH runs in a subprocess of its own interpreter (its own venv, not a dependency of
sphkit: benchmarks/README_pysph.md), from ``--pysph-python`` or ``SPHKIT_PYSPH_PYTHON``,
with ``--openmp`` and ``OMP_NUM_THREADS = --threads``. A small driver runs the example's
own ``Application`` class (``app.setup(argv)``, ``app.solve()``), not its ``__main__``: the
example's ``post_process`` only draws figures and fails without matplotlib. A reader then
loads the output files (``pysph.solver.utils.load``) and prints the fluid's arrays as JSON.

The same measure for both codes: PySPH's fluid particles are handed to sphkit's own metric
(``channel_profile`` or ``cavity_profiles``, with the parameters the study gives it),
evaluated on the sphkit scene built in PySPH's units (the example's ``L``, ``nu``, ``F`` or
``U``, ``Re``, its spacing), so the numbers are those sphkit's cases record at their last
row: ``u_error_linf`` and ``u_error_rms`` of ``(u - u_exact) / u_max`` against the series
solution (:func:`sphkit_builtins.channels.poiseuille_velocity`); ``u_rms_error``,
``v_rms_error`` and the worst point ``profile_max_error`` against Ghia et al. at their
centreline points (:func:`sphkit_builtins.cavity.interpolate_quadratic`'s fit), at the
last output and (the metric's summary, ``*_avg``) of the profiles averaged over the
outputs of the last ``average_window`` ``L/U``: for that PySPH also writes an output at
each time of the study's series in that window. (PySPH's own ``post_process`` of the
cavity averages five outputs on a grid instead.)

sphkit runs each case in this process through the Python API (``sphkit.load_study``,
``sphkit.run_case``) with ``numba.set_num_threads(--threads)``. Times: sphkit's run time
excludes assembly, compilation and the first evaluation (its start-up, given apart);
PySPH's is its "Run took" (its "Setup took" includes the compilation of the generated
extension the first time, then a cache load from ``~/.pysph/source``).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import textwrap
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import machine_line  # noqa: E402
from bench_pysph_drop import PYSPH_ENV, CpuWatch, PysphBench, _git_state, loadavg  # noqa: E402

REPO = Path(__file__).resolve().parent.parent

#: Run by the PySPH interpreter: the example's Application class without its plotting
#: post-process (``app.run`` is ``setup`` then ``solve``), with extra output times (a JSON
#: list; the solver shortens the step before each to land on it); writes the app's and the
#: module's numbers (and the solver's) as JSON.
PYSPH_DRIVER = textwrap.dedent(
    """
    import importlib, json, sys

    module, app_class, fname, params_file, output_times = sys.argv[1:6]
    mod = importlib.import_module(module)
    app = getattr(mod, app_class)(fname=fname)
    app.setup(sys.argv[6:])
    dt = float(app.solver.dt)  # before the steps shortened to land on output times
    if json.loads(output_times):
        app.solver.set_output_at_times(json.loads(output_times))
    app.solve()

    def numbers(ns):
        return {k: float(v) for k, v in vars(ns).items()
                if isinstance(v, (int, float)) and not isinstance(v, bool) and not k.startswith("_")}

    solver = app.solver
    with open(params_file, "w") as fh:
        json.dump({"app": numbers(app), "module": numbers(mod),
                   "solver": {"tf": float(solver.tf), "dt": dt,
                              "kernel": type(solver.kernel).__name__,
                              "integrator": type(solver.integrator).__name__},
                   "scheme": type(getattr(app.scheme, "scheme", app.scheme)).__name__}, fh)
    """
)

#: Run by the PySPH interpreter on a run directory: the fluid of every output file, in
#: order, and the particle counts of the last, as JSON.
PYSPH_READER = textwrap.dedent(
    """
    import json, os, sys
    from pysph.solver.utils import get_files, load

    files = get_files(sys.argv[1])
    outputs = []
    for f in files:
        data = load(f)
        sd, fluid = data["solver_data"], data["arrays"]["fluid"]
        out = {"file": os.path.basename(f), "t": float(sd["t"]), "count": int(sd["count"]), "dt": float(sd["dt"])}
        out.update({k: getattr(fluid, k).tolist() for k in ("x", "y", "u", "v", "m", "rho", "p")})
        outputs.append(out)
    arrays = {name: int(pa.get_number_of_particles()) for name, pa in data["arrays"].items()}
    print("FLUID " + json.dumps({"outputs": outputs, "arrays": arrays}))
    """
)


# -- the two examples -------------------------------------------------------------------------


def _poiseuille_scene(p: Mapping[str, Any]) -> dict[str, Any]:
    app, mod = p["app"], p["module"]
    return {
        "name": "poiseuille",
        "width": app["Ly"],
        "n_across": round(app["Ly"] / mod["dx"]),
        "length": app["Lx"],
        "nu": app["nu"],
        "force": app["fx"],
        "rho0": app["rho0"],
        # the rows of channel particles on each side (the example asks for 5 dx of them)
        "wall_layers": round(p["arrays"]["channel"] / (2 * round(app["Lx"] / mod["dx"]))),
    }


def _couette_scene(p: Mapping[str, Any]) -> dict[str, Any]:
    mod = p["module"]  # the Couette example keeps its numbers at module level
    return {
        "name": "couette",
        "width": mod["Ly"],
        "n_across": round(mod["Ly"] / mod["dx"]),
        "length": mod["Lx"],
        "nu": mod["nu"],
        "wall_speed": mod["Vmax"],
        "rho0": mod["rho0"],
        "wall_layers": round(p["arrays"]["channel"] / (2 * round(mod["Lx"] / mod["dx"]))),
    }


def _cavity_scene(p: Mapping[str, Any]) -> dict[str, Any]:
    app, mod = p["app"], p["module"]
    nx = round(mod["L"] / app["dx"])
    return {
        "name": "lid_driven_cavity",
        "nx": nx,
        "re": app["re"],
        "size": mod["L"],
        "lid_speed": mod["Umax"],
        "rho0": mod["rho0"],
        # the frame's thickness: its ghost_extent = 5 dx, and np.arange's end point gives one row more
        "wall_layers": round((math.sqrt(p["arrays"]["solid"] + nx * nx) - nx) / 2),
    }


@dataclass(frozen=True)
class Example:
    """One of PySPH's examples and the sphkit study that runs the same problem."""

    name: str
    module: str
    app_class: str
    #: the example's own end time (its ``tf``), in its units
    pysph_tf: float
    study: Path
    sweep_key: str
    default_variant: str
    default_resolutions: tuple[int, ...]
    #: the example's option for the resolution; None: fixed in the module
    pysph_resolution_option: str | None
    #: the example's fixed resolution when there is no option
    pysph_fixed_resolution: int | None
    metric: str
    #: (where, metric column, table header): ``row`` the metric's row at the last output,
    #: ``summary`` its summary over the run (:meth:`~sphkit.contract.components.Metric.summarise`)
    columns: tuple[tuple[str, str, str], ...]
    #: PySPH's run (its numbers from the driver) as a sphkit scene spec
    scene_spec: Callable[[Mapping[str, Any]], dict[str, Any]]
    #: the end time in the problem's own unit, from the scene's ``reference(0)`` and t
    dimensionless: Callable[[Mapping[str, float], float], float]
    time_unit: str
    resolution_name: str
    #: the metric's averaging window (its ``average_window`` parameter, in the example's
    #: time unit, which is 1 in PySPH's units): PySPH then writes the outputs that the
    #: study's series has in it (every ``series_interval``), so the summary sees the same rows
    averaged: bool = False


EXAMPLES = {
    "poiseuille": Example(
        name="poiseuille",
        module="pysph.examples.poiseuille",
        app_class="PoiseuilleFlow",
        pysph_tf=100.0,
        study=REPO / "studies" / "poiseuille.yaml",
        sweep_key="scene.n_across",
        default_variant="standard_morris",
        default_resolutions=(60, 40),
        pysph_resolution_option=None,
        pysph_fixed_resolution=60,  # dx = 1/60 at module level in the example
        metric="channel_profile",
        columns=(
            ("row", "u_error_linf", "L∞ (u - u_exact)/u_max"),
            ("row", "u_error_rms", "RMS (u - u_exact)/u_max"),
            ("row", "v_cross_max", "max abs(v)/u_max"),
        ),
        scene_spec=_poiseuille_scene,
        dimensionless=lambda ref, t: t / ref["viscous_time"],
        time_unit="t nu/L^2",
        resolution_name="n across",
    ),
    "couette": Example(
        name="couette",
        module="pysph.examples.couette",
        app_class="CouetteFlow",
        pysph_tf=100.0,
        study=REPO / "studies" / "couette.yaml",
        sweep_key="scene.n_across",
        default_variant="standard_morris",
        default_resolutions=(20,),
        pysph_resolution_option=None,
        pysph_fixed_resolution=20,  # dx = 0.05 at module level in the example
        metric="channel_profile",
        columns=(
            ("row", "u_error_linf", "L∞ (u - u_exact)/U"),
            ("row", "u_error_rms", "RMS (u - u_exact)/U"),
            ("row", "v_cross_max", "max abs(v)/U"),
        ),
        scene_spec=_couette_scene,
        dimensionless=lambda ref, t: t / ref["viscous_time"],
        time_unit="t nu/L^2",
        resolution_name="n across",
    ),
    "cavity": Example(
        name="cavity",
        module="pysph.examples.cavity",
        app_class="LidDrivenCavity",
        pysph_tf=10.0,
        study=REPO / "studies" / "lid_driven_cavity.yaml",
        sweep_key="scene.nx",
        default_variant="transport",
        default_resolutions=(50,),
        pysph_resolution_option="--nx",
        pysph_fixed_resolution=None,
        metric="cavity_profiles",
        columns=(
            ("row", "u_rms_error", "u RMS / U, last"),
            ("row", "v_rms_error", "v RMS / U, last"),
            ("row", "profile_max_error", "worst / U, last"),
            ("summary", "u_rms_error_avg", "u RMS / U, avg"),
            ("summary", "v_rms_error_avg", "v RMS / U, avg"),
            ("summary", "profile_max_error_avg", "worst / U, avg"),
            ("row", "ke", "ke, last"),
        ),
        scene_spec=_cavity_scene,
        dimensionless=lambda ref, t: t * ref["U"] / ref["size"],
        time_unit="t U/L",
        resolution_name="nx",
        averaged=True,
    ),
}


# -- the measure ------------------------------------------------------------------------------


def metric_spec(study: Any, name: str) -> Any:
    """The study's spec of metric ``name`` (with its parameters), or the bare name."""
    return next((m for m in study.metrics if m.name == name), name)


def measure(
    registry: Any, scene_spec: Mapping[str, Any], metric: Any, outputs: list[Mapping[str, Any]]
) -> tuple[dict[str, float], dict[str, float], Any]:
    """sphkit's metric on particles from elsewhere (``outputs``: the fluid's ``x, y, u, v, m,
    rho, p`` at times ``t``, in order): the row it records at the last output, its summary
    over the rows of all of them, and the scene's set-up it was evaluated on."""
    from sphkit.contract.scene import StateView
    from sphkit.study import instantiate

    setup = instantiate(registry, "scene", dict(scene_spec)).build()
    component = instantiate(registry, "metric", metric)
    rows = []
    for out in outputs:
        x = np.column_stack((out["x"], out["y"]))
        v = np.column_stack((out["u"], out["v"]))
        view = StateView(out["t"], x, v, np.asarray(out["rho"]), np.asarray(out["m"]), np.asarray(out["p"]))
        rows.append({"t": out["t"], **component.compute(view, setup, out["t"])})
    return rows[-1], component.summarise(rows, setup), setup


def averaging_times(tf: float, window: float, interval: float) -> list[float]:
    """The times ``tf - k interval`` (``k >= 1``) after ``tf - window`` and after 0, ascending:
    the series rows of a run to ``tf`` in its last ``window`` before ``tf`` itself."""
    n = round(window / interval)
    return [round(tf - k * interval, 12) for k in range(n, 0, -1) if tf - k * interval > 1e-9 * tf]


# -- the runs ---------------------------------------------------------------------------------


@dataclass
class Run:
    code: str
    scheme: str
    resolution: int
    particles: int
    steps: int
    run_time: float
    startup: float
    others: float
    load: str
    t_end: float
    t_dimensionless: float
    #: the metric's row at the last output and its summary over the run
    row: dict[str, float]
    summary: dict[str, float]
    notes: list[str] = field(default_factory=list)

    def value(self, where: str, column: str) -> float:
        return float((self.row if where == "row" else self.summary).get(column, math.nan))


class PysphViscous(PysphBench):
    """PySPH's examples through the driver; the environment and interpreter handling of
    the drop benchmark's :class:`PysphBench`."""

    def __init__(self, python: Path, scratch: Path, extra_args: list[str], wait_policy: str, threads: int):
        super().__init__(python, scratch, extra_args, wait_policy)
        self.threads = threads
        self.driver = scratch / "pysph_example_driver.py"
        self.driver.write_text(PYSPH_DRIVER)
        self.reader = scratch / "pysph_read_fluid.py"
        self.reader.write_text(PYSPH_READER)
        self.commands: list[str] = []

    def run_example(self, ex: Example, resolution: int, t_scale: float, registry: Any, metric: Any, output_times: list[float]) -> Run:
        out = self.scratch / f"pysph_{ex.name}_{resolution}"
        shutil.rmtree(out, ignore_errors=True)
        params_file = self.scratch / f"pysph_{ex.name}_{resolution}_params.json"
        fname = ex.module.rsplit(".", 1)[-1]
        args = ["--openmp", "-d", str(out), "-q", *self.extra_args]
        if ex.pysph_resolution_option is not None:
            args += [ex.pysph_resolution_option, str(resolution)]
        elif resolution != ex.pysph_fixed_resolution:
            raise ValueError(f"PySPH's {ex.module} has a fixed resolution of {ex.pysph_fixed_resolution}")
        if t_scale != 1.0:
            args += ["--tf", repr(t_scale * ex.pysph_tf)]
        cmd = [self.python, str(self.driver), ex.module, ex.app_class, fname, str(params_file), json.dumps(output_times), *args]
        self.commands.append(f"OMP_NUM_THREADS={self.threads} " + shlex.join(cmd))
        load = loadavg()
        watch = CpuWatch()
        env = dict(self.env, OMP_NUM_THREADS=str(self.threads))
        proc = subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=self.scratch)
        others = watch.stop()
        log = proc.stdout + proc.stderr + "".join(f.read_text(errors="replace") for f in sorted(out.glob("*.log")))
        if proc.returncode != 0:
            raise RuntimeError(f"PySPH {ex.name} failed ({' '.join(cmd)}):\n{log[-3000:]}")

        def grab(pattern: str) -> float:
            m = re.search(pattern, log)
            if m is None:
                raise RuntimeError(f"PySPH's output lacks {pattern!r}:\n{log[-3000:]}")
            return float(m.group(1))

        setup_took = grab(r"Setup took: ([0-9.eE+-]+) secs")
        run_took = grab(r"Run took: ([0-9.eE+-]+) secs")
        params = json.loads(params_file.read_text())
        if t_scale == 1.0 and not math.isclose(params["solver"]["tf"], ex.pysph_tf):
            raise RuntimeError(f"{ex.module} runs to tf = {params['solver']['tf']}, not {ex.pysph_tf}: the example changed")
        read = subprocess.run([self.python, str(self.reader), str(out)], env=self.env, capture_output=True, text=True)
        line = next((ln for ln in read.stdout.splitlines() if ln.startswith("FLUID ")), None)
        if read.returncode != 0 or line is None:
            raise RuntimeError(f"reading PySPH's output in {out} failed:\n{read.stderr[-3000:]}")
        read_out = json.loads(line[len("FLUID ") :])
        arrays, outputs = read_out["arrays"], read_out["outputs"]
        last = outputs[-1]
        if abs(last["t"] - params["solver"]["tf"]) > 1e-9 * params["solver"]["tf"]:
            raise RuntimeError(f"PySPH's last output {last['file']} is at t = {last['t']}, not tf = {params['solver']['tf']}")
        missing = [t for t in output_times if not any(abs(o["t"] - t) <= 1e-9 * max(t, 1.0) for o in outputs)]
        if missing:
            raise RuntimeError(f"PySPH wrote no output at t = {missing[:5]} (of {len(output_times)} asked for)")
        spec = ex.scene_spec({**params, "arrays": arrays})
        row, summary, setup = measure(registry, spec, metric, outputs)
        n = arrays["fluid"]
        notes = [
            f"arrays in the last output: {arrays}; {len(outputs)} output files ({outputs[0]['file']} ... {last['file']}), "
            f"last at t = {last['t']:g} after {last['count']} iterations, fixed dt = {params['solver']['dt']:.6g}",
            f"start-up ('Setup took') {setup_took:.1f} s",
            f"measured on sphkit's scene {spec}",
        ]
        if setup.n != n:
            notes.append(f"sphkit's scene in PySPH's units has {setup.n} fluid particles, PySPH {n}: the lattices differ")
        scheme = f"{params['scheme']} ({params['solver']['kernel']}, h = {params['module'].get('hdx', math.nan):g} dx, {params['solver']['integrator']})"
        t_dim = ex.dimensionless(setup.reference(0.0), last["t"])
        return Run("PySPH", scheme, resolution, n, last["count"], run_took, setup_took, others, load, last["t"], t_dim, row, summary, notes)


class SphkitViscous:
    """The cases of the studies, run through the Python API in this process."""

    def __init__(self, scratch: Path, threads: int, t_scale: float):
        import sphkit

        self.sphkit = sphkit
        self.registry = sphkit.build_registry()
        self.scratch = scratch
        self.threads = threads
        self.t_scale = t_scale
        self._studies: dict[str, Any] = {}

    def study(self, ex: Example) -> Any:
        if ex.name not in self._studies:
            if self.t_scale == 1.0:
                self._studies[ex.name] = self.sphkit.load_study(ex.study, registry=self.registry)
            else:  # the same cases (their ids depend on variant and sweep only), run shorter
                from sphkit.study import dump_yaml, load_study_text, read_yaml

                doc = read_yaml(ex.study)
                run = dict(doc["run"])
                run["t_end"] = self.t_scale * run["t_end"]
                # ten rows at least, but not closer than the study's (PySPH writes the rows of an
                # averaged metric, and at most one output per step of its)
                if run.get("series_interval") is not None:
                    run["series_interval"] = min(run["series_interval"], run["t_end"] / 10)
                if run.get("checkpoint_interval") is not None:
                    run["checkpoint_interval"] = self.t_scale * run["checkpoint_interval"]
                if run.get("output_times") is not None:
                    run["output_times"] = [self.t_scale * t for t in run["output_times"]]
                doc["run"] = run
                self._studies[ex.name] = load_study_text(dump_yaml(doc), self.registry, file=str(ex.study))
        return self._studies[ex.name]

    def case(self, ex: Example, variant: str, resolution: int) -> Any:
        study = self.study(ex)
        found = [c for c in study.cases() if c.variant == variant and c.sweep.get(ex.sweep_key) == resolution]
        if not found:
            values = sorted({c.sweep.get(ex.sweep_key) for c in study.cases() if c.variant == variant}, key=str)
            raise SystemExit(
                f"{ex.study.name}: no case of variant {variant!r} with {ex.sweep_key} = {resolution}; "
                f"its variants: {', '.join(study.variants)}; {ex.sweep_key} of that variant: {values}"
            )
        return found[0]

    def run(self, ex: Example, variant: str, resolution: int) -> Run:
        import numba

        from sphkit.study import instantiate

        case = self.case(ex, variant, resolution)
        numba.set_num_threads(min(self.threads, numba.config.NUMBA_NUM_THREADS))
        load = loadavg()
        watch = CpuWatch()
        result = self.sphkit.run_case(self.study(ex), case.id, output=self.scratch / f"sphkit_{ex.name}", registry=self.registry)
        others = watch.stop()
        st = result.status_record
        if result.status != "completed":
            raise RuntimeError(f"sphkit {case.id}: {result.status}: {result.reason}")
        last = result.series.iloc[-1]
        if abs(float(last["t"]) - case.run.t_end) > 1e-9 * case.run.t_end:
            raise RuntimeError(f"sphkit {case.id}: the last series row is at t = {last['t']}, not t_end = {case.run.t_end}")
        row = {k: float(v) for k, v in last.items() if isinstance(v, int | float | np.floating)}
        s = case.scheme
        walls = ", ".join(str(b) for b in s.boundaries) or "none"
        scheme = f"{variant} ({s.formulation}, {s.viscosity}, {s.kernel} h = {s.h_factor:g} dx, {s.integrator}; walls {walls})"
        setup = instantiate(self.registry, "scene", case.scene).build()
        t_dim = ex.dimensionless(setup.reference(0.0), float(last["t"]))
        notes = [f"case {case.id}", f"start-up (assembly, compilation, first evaluation) {st['startup_time']:.1f} s"]
        return Run(
            "sphkit", scheme, resolution, int(st["particles"]), int(st["steps"]), float(st["wall_time"]),
            float(st["startup_time"]), others, load, float(last["t"]), t_dim, row, result.run_summary, notes,
        )


# -- the table ---------------------------------------------------------------------------------


def table(ex: Example, runs: list[Run]) -> str:
    head = (
        f"| code | scheme | {ex.resolution_name} | fluid particles | steps | run [s] | per step [ms] | start-up [s] | "
        + " | ".join(h for _, _, h in ex.columns)
        + " | time PySPH / sphkit: run (run + start-up) | per step PySPH / sphkit | others' CPU [cores] |"
    )
    lines = [head, "|---|---|---:|---:|---:|---:|---:|---:|" + "---:|" * len(ex.columns) + "---|---:|---:|"]
    pysph = [r for r in runs if r.code == "PySPH"]
    for r in runs:
        ratio = per_step = "-"
        if r.code == "sphkit" and pysph:
            ref = next((p for p in pysph if p.resolution == r.resolution), pysph[0])
            against = "" if ref.resolution == r.resolution else f" (vs PySPH at {ref.resolution})"
            ratio = f"{ref.run_time / r.run_time:.2f} ({(ref.run_time + ref.startup) / (r.run_time + r.startup):.2f}){against}"
            per_step = f"{(ref.run_time / ref.steps) / (r.run_time / r.steps):.2f}"
        errs = " | ".join(f"{r.value(where, c):.3e}" for where, c, _ in ex.columns)
        lines.append(
            f"| {r.code} | {r.scheme} | {r.resolution} | {r.particles} | {r.steps} | {r.run_time:.1f} | "
            f"{1e3 * r.run_time / r.steps:.3g} | {r.startup:.1f} | {errs} | {ratio} | {per_step} | {r.others:.2f} |"
        )
    return "\n".join(lines)


def _brief(ex: Example, run: Run) -> str:
    return ", ".join(f"{c} {run.value(where, c):.4g}" for where, c, _ in ex.columns)


def pysph_output_times(ex: Example, study: Any, metric: Any, registry: Any, t_scale: float) -> list[float]:
    """The outputs PySPH writes besides its first and last: for an averaged metric, those of
    the study's series in the metric's averaging window (the study's ``series_interval``;
    without the study file, 1/100 of the end time)."""
    if not ex.averaged:
        return []
    from sphkit.study import instantiate

    window = float(instantiate(registry, "metric", metric).params.average_window)
    tf = t_scale * ex.pysph_tf
    if study is not None:
        run = study.run
        interval = float(run.series_interval) * tf / run.t_end  # in PySPH's time
    else:
        interval = tf / 100
    return averaging_times(tf, min(window, tf), interval)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--case", nargs="+", choices=sorted(EXAMPLES), default=["poiseuille", "cavity"], help="which examples (default both)")
    ap.add_argument(
        "--variant", nargs="+", default=None,
        help="sphkit variants, run in every chosen example whose study has them "
        "(default: standard_morris for poiseuille, transport for cavity)",
    )
    ap.add_argument("--n-across", type=int, nargs="+", default=None, help="poiseuille: sphkit's particles across (default 60 40; PySPH's is fixed at 60)")
    ap.add_argument("--nx", type=int, nargs="+", default=None, help="cavity: particles across, both codes (default 50)")
    ap.add_argument("--threads", type=int, default=2, help="threads for both codes (default 2)")
    ap.add_argument("--pysph-python", type=Path, default=None, help=f"the PySPH venv's interpreter (default: ${PYSPH_ENV})")
    ap.add_argument("--skip-pysph", action="store_true", help="sphkit's rows only")
    ap.add_argument("--skip-sphkit", action="store_true", help="PySPH's rows only (measured by sphkit's metrics)")
    ap.add_argument("--scratch", type=Path, default=None, help="keep the run directories here (default: a temporary directory, removed)")
    ap.add_argument("--t-scale", type=float, default=1.0, help="run both codes to this fraction of their end time (a quick check; default 1)")
    ap.add_argument("--pysph-args", default="--pfreq 1000000", help="extra arguments for the PySPH examples (default: '--pfreq 1000000', output at the start and end only)")
    ap.add_argument(
        "--pysph-wait-policy", choices=["PASSIVE", "default", "ACTIVE"], default="PASSIVE",
        help="OMP_WAIT_POLICY for PySPH (default PASSIVE, as in bench_pysph_drop.py)",
    )
    args = ap.parse_args(argv)
    if not 0.0 < args.t_scale <= 1.0:
        ap.error("--t-scale must be in (0, 1]")

    def log(msg: str) -> None:
        print(f"# {msg}", file=sys.stderr, flush=True)

    pysph_python = None if args.skip_pysph else (args.pysph_python or (Path(os.environ[PYSPH_ENV]) if os.environ.get(PYSPH_ENV) else None))
    if not args.skip_pysph and pysph_python is None:
        ap.error(f"give the PySPH interpreter with --pysph-python or ${PYSPH_ENV} (or --skip-pysph)")
    examples = [EXAMPLES[name] for name in args.case]
    variants: dict[str, list[str]] = {}
    resolutions = {"poiseuille": args.n_across, "couette": args.n_across, "cavity": args.nx}
    scratch = args.scratch or Path(tempfile.mkdtemp(prefix="bench_pysph_viscous_"))
    scratch.mkdir(parents=True, exist_ok=True)

    import sphkit

    bench = SphkitViscous(scratch, args.threads, args.t_scale)
    registry = bench.registry
    # the studies give the metrics' parameters and the series' interval to PySPH's side too
    studies = {ex.name: bench.study(ex) if ex.study.exists() else None for ex in examples}
    if not args.skip_sphkit:
        wanted = args.variant
        for ex in examples:
            if studies[ex.name] is None:
                raise SystemExit(f"{ex.study.relative_to(REPO)} does not exist (run with --skip-sphkit for PySPH's rows only)")
            have = list(studies[ex.name].variants)
            variants[ex.name] = [ex.default_variant] if wanted is None else [v for v in wanted if v in have]
        if wanted is not None:
            unknown = [v for v in wanted if not any(v in studies[ex.name].variants for ex in examples)]
            if unknown:
                listing = "; ".join(f"{ex.study.name}: {', '.join(studies[ex.name].variants)}" for ex in examples)
                raise SystemExit(f"no chosen study has the variant(s) {', '.join(unknown)}; {listing}")
    pysph = PysphViscous(pysph_python, scratch, args.pysph_args.split(), args.pysph_wait_policy, args.threads) if pysph_python else None

    print("# sphkit vs PySPH: viscous examples (Poiseuille flow, lid-driven cavity)\n")
    print(f"- sphkit {getattr(sphkit, '__version__', '?')} at {_git_state()}; {args.threads} thread(s) for both codes"
          + ("" if args.t_scale == 1.0 else f"; end times scaled by {args.t_scale:g} (a check, not the benchmark)"))
    print(f"- PySPH {pysph.version}, cython backend, --openmp, OMP_WAIT_POLICY {pysph.wait_policy}, extra args: {' '.join(pysph.extra_args) or '-'}"
          if pysph is not None else "- PySPH: not run")
    print(f"- {machine_line()} (at the start)")
    try:
        tables: list[str] = []
        for ex in examples:
            runs: list[Run] = []
            study = studies[ex.name]
            metric = metric_spec(study, ex.metric) if study is not None else ex.metric
            chosen = resolutions[ex.name] or list(ex.default_resolutions)
            if pysph is not None:
                output_times = pysph_output_times(ex, study, metric, registry, args.t_scale)
                for res in ([ex.pysph_fixed_resolution] if ex.pysph_fixed_resolution else chosen):
                    log(f"PySPH {ex.name} at {ex.resolution_name} = {res}")
                    runs.append(pysph.run_example(ex, res, args.t_scale, registry, metric, output_times))
                    log(f"  {runs[-1].steps} steps, run {runs[-1].run_time:.1f} s, {_brief(ex, runs[-1])}")
            for variant in variants.get(ex.name, []):
                for res in chosen:
                    log(f"sphkit {ex.name} {variant} at {ex.resolution_name} = {res}")
                    runs.append(bench.run(ex, variant, res))
                    log(f"  {runs[-1].steps} steps, run {runs[-1].run_time:.1f} s, {_brief(ex, runs[-1])}")
            lines = [f"## {ex.name}: PySPH's {ex.module} and {ex.study.relative_to(REPO)}", ""]
            lines += [table(ex, runs), ""]
            lines.append(f"- measure: sphkit's metric {metric}: its row at each code's last output"
                         + (", and its summary's profiles averaged over the outputs of the last average_window (rows: "
                            + ", ".join(f"{r.code} {r.summary.get('average_rows', math.nan):.0f}" for r in runs) + ")"
                            if ex.averaged else "")
                         + f"; end times {ex.time_unit} = " + ", ".join(f"{r.code} {r.t_dimensionless:.6g}" for r in runs))
            lines += [f"- {r.code} {ex.resolution_name} {r.resolution}: load before {r.load}; " + "; ".join(r.notes) for r in runs]
            tables.append("\n".join(lines))
        print("\n\n".join(tables))
        if pysph is not None:
            print("\nPySPH commands:\n")
            print("\n".join(f"    {c}" for c in pysph.commands))
        print(f"\n- {machine_line()} (at the end)")
    finally:
        if args.scratch is None:
            shutil.rmtree(scratch, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
