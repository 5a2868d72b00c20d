"""End to end: a short elliptical-drop study from YAML through `sphkit study run` to its report."""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path

import pytest

from sphkit.cli import main
from sphkit.contract.output import read_vtu

ROOT = Path(__file__).resolve().parents[1]

SHORT_STUDY = """
study: short_drop
scene: {name: elliptical_drop, layout: {kind: lattice, dx: 0.05}}
scheme:
  kernel: cubic_spline
  h_factor: 1.3
  eos: {name: tait, B: 285.714e6, gamma: 7}
  formulation: symmetric
  viscosity: {name: monaghan_artificial, alpha: 0.01}
  corrections: [xsph]
  integrator: predictor_corrector
  timestep: {mode: adaptive, cfl: 0.3}
variants:
  standard: {}
  corrected:
    formulation: stress_divergence
    viscosity: {name: newtonian, mu: 1.0e-3}
    corrections: [kernel_renormalisation, gradient_correction]
  standard_corrected:
    corrections: [kernel_renormalisation, gradient_correction]
run: {t_end: 1.0e-3, output_times: [5.0e-4, 1.0e-3], series_interval: 1.0e-4}
"""


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("study")
    study = tmp / "short.yaml"
    study.write_text(SHORT_STUDY)
    out = tmp / "results"
    code = main(["study", "run", str(study), "--output", str(out)])
    return code, out


def test_every_paper_variant_completes_and_keeps_the_area(results):
    code, out = results
    assert code == 0
    rows = list(csv.DictReader(open(out / "summary.csv")))
    assert sorted(r["variant"] for r in rows) == ["corrected", "standard", "standard_corrected"]
    for row in rows:
        assert row["status"] == "completed"
        # an incompressible drop keeps ab = 1; after 1 ms (a = 0.905) each method stays within 0.5 %
        assert abs(float(row["ab_error_extent@0.001"])) < 5e-3, row
        assert abs(float(row["b_error_extent@0.001"])) < 5e-3, row
        assert int(row["particles"]) == 1257


def test_each_case_writes_its_results(results):
    _, out = results
    cases = [p for p in out.iterdir() if p.is_dir() and (p / "status.json").exists()]
    assert len(cases) == 3
    for case in cases:
        for name in ("config.yaml", "series.csv", "metrics.json", "log.txt", "snapshots/case.pvd"):
            assert (case / name).exists(), (case, name)
        status = json.loads((case / "status.json").read_text())
        assert status["status"] == "completed" and status["steps"] > 0
        pts, data = read_vtu(sorted((case / "snapshots").glob("*.vtu"))[-1])
        assert pts.shape == (1257, 3) and data["density"].shape == (1257,)


def test_the_report_has_the_papers_figures(results):
    _, out = results
    text = (out / "report.md").read_text()
    assert "fig1_initial_and_error.png" in text and "fig2_particles.png" in text and "speed_vs_error.png" in text
    images = re.findall(r"\]\((figures/[^)]+\.png)\)", text)
    assert len(images) >= 4
    assert all((out / image).exists() for image in images)
    assert "| standard |" in text and "| corrected |" in text


def test_report_regenerates_from_stored_results(results, capsys):
    _, out = results
    (out / "report.md").unlink()
    assert main(["report", str(out)]) == 0
    assert (out / "report.md").exists()


def test_the_paper_study_validates_and_explains(capsys):
    study = ROOT / "studies" / "paper_elliptical_drop.yaml"
    assert main(["study", "validate", str(study)]) == 0
    assert main(["study", "explain", str(study)]) == 0
    out = capsys.readouterr().out
    assert "gradient_correction" in out and "not computed" in out
    # every variant says whether its pair work balances, with the measured residual
    verdicts = dict(re.findall(r"^variant (\S+) .*?\n  energy balance: residual (\S+)", out, flags=re.M | re.S))
    assert set(verdicts) >= {"standard", "corrected", "standard_corrected", "standard_corrected_consistent"}
    assert float(verdicts["corrected"]) < 1e-12 and float(verdicts["standard_corrected_consistent"]) < 1e-12
    assert float(verdicts["standard_corrected"]) > 1e-4


UNSTABLE_STUDY = """
study: too_large_a_step
scene: {name: elliptical_drop, layout: {kind: lattice, dx: 0.05}}
scheme:
  kernel: cubic_spline
  eos: {name: tait, B: 285.714e6}
  formulation: symmetric
  integrator: predictor_corrector
  timestep: {mode: fixed, dt: 2.0e-4}   # about 20 times the acoustic limit
run: {t_end: 1.0e-2}
"""


def test_an_unstable_case_is_reported_not_raised(tmp_path, capsys):
    """Unstable is an outcome of a study (exit 0, the report written); --strict makes it a failure."""
    study = tmp_path / "unstable.yaml"
    study.write_text(UNSTABLE_STUDY)
    code = main(["study", "run", str(study), "--output", str(tmp_path / "out")])
    captured = capsys.readouterr()
    assert code == 0
    assert (tmp_path / "out" / "report.md").is_file()
    assert "unstable" in captured.err
    assert main(["study", "run", str(study), "--output", str(tmp_path / "out"), "--strict", "--no-report"]) == 1
    assert "Traceback" not in captured.err + captured.out
    status = json.loads(next((tmp_path / "out").glob("*/status.json")).read_text())
    assert status["status"] == "unstable"
    assert any(why in status["reason"] for why in ("NaN", "density", "total energy grew"))
    assert status["t_reached"] < 1.0e-2
    assert "unstable" in (tmp_path / "out" / "report.md").read_text()


def test_neighbour_lists_reused_with_a_skin_give_the_fresh_search_result():
    """Reusing lists built with a skin changes nothing but the cost."""
    import numpy as np

    import sphkit
    from sphkit.run.case import build_simulation
    from sphkit.study import load_study_text

    registry = sphkit.build_registry()
    finals = {}
    builds = {}
    for skin in (0.0, 0.3):
        text = SHORT_STUDY.replace("timestep: {mode: adaptive, cfl: 0.3}", f"timestep: {{mode: fixed, dt: 2.0e-6}}\n  neighbours: {{skin: {skin}}}")
        case = next(c for c in load_study_text(text, registry).cases() if c.variant == "corrected")
        sim = build_simulation(case, registry)
        out = sim.run(1.0e-4, [1.0e-4])
        assert out.status == "completed"
        finals[skin] = out.snapshots[-1][1]
        builds[skin] = out.neighbour_builds
    assert builds[0.3] < builds[0.0] / 5
    a, b = finals[0.0], finals[0.3]
    np.testing.assert_allclose(b.x, a.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(b.v, a.v, rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(b.rho, a.rho, rtol=1e-12)


def test_the_energy_watchdog_is_set_by_the_study(tmp_path):
    """run.watchdog.energy_growth: null lets the over-large step run on (to the density band or
    a NaN), a tolerance stops it as soon as the energy grows past it."""
    from sphkit.contract.registry import build_registry
    from sphkit.run.case import build_simulation
    from sphkit.study import load_study_text

    registry = build_registry()
    reasons = {}
    for growth in ("0.01", "null"):
        text = UNSTABLE_STUDY.replace("run: {t_end: 1.0e-2}", f"run: {{t_end: 1.0e-2, watchdog: {{energy_growth: {growth}}}}}")
        case = next(iter(load_study_text(text, registry).cases()))
        outcome = build_simulation(case, registry).run(case.run.t_end, case.run.output_times)
        assert outcome.status == "unstable"
        reasons[growth] = outcome.reason
    assert reasons["0.01"].startswith("total energy grew") and "tolerance 0.01" in reasons["0.01"]
    assert "energy" not in reasons["null"]


def test_the_noise_watch_flags_by_default_and_stops_when_the_study_asks():
    """run.watchdog.noise_growth: a noise that grows by more than the factor within the window
    is flagged in the summary, the case running on; with noise_stop it ends as unstable, naming
    the noise. (The factor 1.05 is passed by any rise: the wiring is what is tested here; the
    watch's arithmetic is tested in test_drop_measures.py.)"""
    from sphkit.contract.registry import build_registry
    from sphkit.run.case import build_simulation
    from sphkit.study import load_study_text

    registry = build_registry()
    outcomes = {}
    for stop in ("false", "true"):
        text = SHORT_STUDY.replace(
            "series_interval: 1.0e-4}", f"series_interval: 1.0e-4, watchdog: {{noise_growth: 1.05, noise_stop: {stop}}}}}"
        )
        case = next(c for c in load_study_text(text, registry).cases() if c.variant == "corrected")
        outcomes[stop] = build_simulation(case, registry).run(case.run.t_end, case.run.output_times, case.run.series_interval)
    flagged = outcomes["false"]
    assert flagged.status == "completed" and flagged.summary["noise_flagged"] == 1.0
    assert flagged.summary["noise_growth"] > 1.05 and 5.0e-4 <= flagged.summary["noise_onset"] <= 1.0e-3
    stopped = outcomes["true"]
    assert stopped.status == "unstable" and stopped.reason.startswith("particle noise (noise_fraction) grew by more than 1.05")
    assert stopped.t == pytest.approx(flagged.summary["noise_onset"], abs=1e-9)
