"""A run restarted from a checkpoint takes the very same steps as an uninterrupted one."""

from __future__ import annotations

import numpy as np
import pytest

import sphkit
from sphkit.run.case import build_simulation
from sphkit.engine.simulation import Checkpointing
from sphkit.study import load_study_text

DROP = """
study: restart
scene: {{name: elliptical_drop, layout: {{kind: lattice, dx: 0.1}}}}
scheme:
  kernel: cubic_spline
  eos: {{name: tait, B: 285.714e6}}
  formulation: stress_divergence
  viscosity: {{name: newtonian, mu: 1.0e-3}}
  corrections: [kernel_renormalisation, gradient_correction]
  integrator: {integrator}
  timestep: {{cfl: 0.3}}
  neighbours: {{skin: 0.2}}
run: {{t_end: 4.0e-4, output_times: [2.0e-4, 4.0e-4], series_interval: 5.0e-5}}
"""

TANK = """
study: restart_tank
scene: {name: hydrostatic_tank, width: 0.5, depth: 0.5, dx: 0.05}
scheme:
  kernel: cubic_spline
  eos: {name: tait, c0: 22.0}
  formulation: {name: symmetric, continuity_weights: mass, continuity_velocity: raw}
  viscosity: {name: monaghan_artificial, alpha: 0.1}
  corrections: [{name: shepard_reinit, every: 7}]
  integrator: leapfrog
  boundaries: [dynamic_boundary]
  body_forces: [gravity]
run: {t_end: 0.05, output_times: [0.05], series_interval: 0.01}
"""


def _case(text):
    registry = sphkit.build_registry()
    return registry, load_study_text(text, registry).cases()[0]


@pytest.mark.parametrize(
    "text",
    [DROP.format(integrator=i) for i in ("predictor_corrector", "leapfrog", "rk4", "symplectic")] + [TANK],
    ids=["predictor_corrector", "leapfrog", "rk4", "symplectic", "tank-walls-shepard"],
)
def test_restart_equals_the_uninterrupted_run(tmp_path, text):
    registry, case = _case(text)
    run = case.run
    whole = build_simulation(case, registry).run(run.t_end, run.output_times, run.series_interval)
    assert whole.status == "completed"

    path = tmp_path / "checkpoint.npz"
    first = build_simulation(case, registry)
    plan = Checkpointing(path, run.t_end / 4)
    cut = first.run(run.t_end, run.output_times, run.series_interval, max_steps=whole.steps // 2, checkpoint=plan)
    assert cut.status == "stopped" and path.exists()

    second = build_simulation(case, registry)
    rest = second.resume(path, checkpoint=plan)
    assert rest.status == "completed"
    assert rest.steps == whole.steps
    a, b = whole.snapshots[-1][1], rest.snapshots[-1][1]
    for name in ("x", "v", "rho", "p"):
        np.testing.assert_array_equal(getattr(b, name), getattr(a, name))
    assert [r["t"] for r in rest.series] == [r["t"] for r in whole.series]
    assert [t for t, _ in rest.snapshots] == [t for t, _ in whole.snapshots]


def test_a_checkpoint_of_another_configuration_is_refused(tmp_path):
    registry, case = _case(DROP.format(integrator="leapfrog"))
    path = tmp_path / "c.npz"
    sim = build_simulation(case, registry)
    sim.run(case.run.t_end, case.run.output_times, max_steps=20, checkpoint=Checkpointing(path, 1e-5))
    _, other = _case(DROP.format(integrator="predictor_corrector"))
    with pytest.raises(sphkit.SphkitError, match="different configuration"):
        build_simulation(other, registry).resume(path)


def test_study_run_resume_continues_a_killed_case_from_its_checkpoint(tmp_path):
    """Kill `sphkit study run` mid-case; `--resume` continues from the checkpoint and the
    result equals an uninterrupted run's."""
    import json
    import os
    import signal
    import subprocess
    import sys
    import time

    from sphkit.contract.output import read_vtu

    text = TANK.replace(
        "run: {t_end: 0.05, output_times: [0.05], series_interval: 0.01}",
        # long enough that the kill lands mid-case on a fast machine: the first checkpoint
        # comes at 0.02 s of 4 s
        "run: {t_end: 4.0, output_times: [4.0], series_interval: 0.1, checkpoint_interval: 0.02}",
    )
    study = tmp_path / "s.yaml"
    study.write_text(text)
    sphkit_bin = os.path.join(os.path.dirname(sys.executable), "sphkit")
    clean = tmp_path / "clean"
    subprocess.run([sphkit_bin, "study", "run", str(study), "-o", str(clean), "--no-report", "--no-progress"], check=True, capture_output=True)

    out = tmp_path / "killed"
    proc = subprocess.Popen(
        [sphkit_bin, "study", "run", str(study), "-o", str(out), "--no-report", "--no-progress"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    checkpoint = out / "base" / "checkpoint.npz"
    deadline = time.time() + 120
    while not checkpoint.exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
    time.sleep(0.1)
    assert proc.poll() is None, "the case finished before it could be killed; make it longer"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert checkpoint.exists(), "the case finished before it could be killed; make it longer"
    assert not (out / "base" / "status.json").exists()

    subprocess.run(
        [sphkit_bin, "study", "run", str(study), "-o", str(out), "--no-report", "--no-progress", "--resume"],
        check=True,
        capture_output=True,
    )
    log = (out / "base" / "log.txt").read_text()
    assert "resumed from checkpoint.npz" in log
    a = json.loads((clean / "base" / "status.json").read_text())
    b = json.loads((out / "base" / "status.json").read_text())
    assert b["status"] == "completed" and b["steps"] == a["steps"]
    assert not checkpoint.exists()
    pa, da = read_vtu(sorted((clean / "base" / "snapshots").glob("*.vtu"))[-1])
    pb, db = read_vtu(sorted((out / "base" / "snapshots").glob("*.vtu"))[-1])
    np.testing.assert_array_equal(pb, pa)
    np.testing.assert_array_equal(db["density"], da["density"])
