"""The Python API: load a study, run it or one case, read the results back as DataFrames,
xarray Datasets, meshio meshes and arrays."""

from __future__ import annotations

import subprocess
import sys

import meshio
import numpy as np
import pandas as pd
import pytest
from tiny_study import one_thread, summary_rows, write_study  # noqa: F401 - one_thread is a fixture

import sphkit
from sphkit.contract.output import write_csv

pytestmark = pytest.mark.usefixtures("one_thread")


@pytest.fixture(scope="module")
def ran(tmp_path_factory, one_thread):
    folder = tmp_path_factory.mktemp("api")
    path = write_study(folder, name="api", t_end=2.0e-4)
    study = sphkit.load_study(path)
    results = sphkit.run_study(study, folder / "out", workers=1)
    return study, results


def test_run_study_returns_the_results_as_dataframes_and_arrays(ran):
    study, results = ran
    assert len(results) == 4 and set(results) == {c.id for c in study.cases()}
    assert results.run.ran and not results.run.skipped
    summary = results.summary
    assert isinstance(summary, pd.DataFrame) and len(summary) == 4
    assert list(summary["case"]) == [c.id for c in study.cases()]
    error = summary["ab_error_extent@0.0002"]
    assert error.dtype == np.float64 and np.all(np.abs(error) < 1e-2)
    assert isinstance(summary["status"].dtype, pd.CategoricalDtype) and set(summary["status"]) == {"completed"}
    assert list(summary["variant"].cat.categories) == ["standard", "corrected"]
    assert summary["particles"].dtype == np.int64 and set(summary["particles"]) == {317}
    assert list(summary[summary.variant == "standard"]["variant"]) == ["standard", "standard"]
    case = results.variant("corrected")[0]
    assert case.status == "completed" and case.config["scheme"]["formulation"] == "stress_divergence"
    series = case.series
    assert isinstance(series, pd.DataFrame) and series["t"].dtype == np.float64
    assert series["t"].iloc[0] == 0.0 and np.isclose(series["t"].iloc[-1], 2.0e-4) and series["ab"].notna().all()
    assert set(case.metrics) == {0.0, 1.0e-4, 2.0e-4}
    snap = case.snapshot(2.0e-4)
    assert snap.x.shape == (317, 2) and snap["density"].shape == (317,) and snap.dim == 2
    assert case.snapshot_times == [0.0, 1.0e-4, 2.0e-4]
    with pytest.raises(sphkit.SphkitError, match="no snapshot at t = 0.3"):
        case.snapshot(0.3)
    with pytest.raises(sphkit.SphkitError, match="has 3 snapshots; there is no snapshot 7"):
        case.snapshot(7)
    assert (results.directory / "report.md").exists()


def test_snapshots_as_meshio_meshes_and_xarray_datasets(ran):
    study, results = ran
    case = results.variant("standard")[0]
    mesh = case.mesh(-1)
    assert isinstance(mesh, meshio.Mesh) and mesh.points.shape == (317, 3) and mesh.cells[0].type == "vertex"
    snap = case.snapshot(-1)
    np.testing.assert_array_equal(mesh.points[:, :2], snap.x)
    np.testing.assert_array_equal(mesh.point_data["density"], snap["density"])

    one = case.to_xarray()
    assert dict(one.sizes) == {"time": 3, "particle": 317, "dim": 2} and one.attrs["variant"] == "standard"
    np.testing.assert_array_equal(one["x"].sel(time=2.0e-4).values, snap.x)
    np.testing.assert_array_equal(one["v"].isel(time=0).values, case.snapshot(0).v)

    ds = results.to_xarray()
    assert dict(ds.sizes) == {"case": 4, "time": 3, "particle": 317, "dim": 2, "dim2": 2}
    assert list(ds["case"].values) == list(results.summary["case"]) or set(ds["case"].values) == set(results)
    assert set(ds["variant"].values) == {"standard", "corrected"} and set(ds["status"].values) == {"completed"}
    np.testing.assert_array_equal(ds["density"].sel(case=case.id, time=2.0e-4).values, snap["density"])
    # mass is conserved particle by particle: the Dataset makes the check one line
    assert float(abs(ds["mass"] - ds["mass"].isel(time=0)).max()) == 0.0
    corrected = results.to_xarray(results.summary[results.summary.variant == "corrected"])
    assert list(corrected["variant"].values) == ["corrected", "corrected"]
    assert [d.attrs["case"] for d in results.datasets()] == list(results)


def test_summary_columns_are_typed_from_the_whole_table(tmp_path):
    """A variant whose every case stopped early has empty cells in the error columns; any
    subset of rows keeps float64 columns with NaN there (never strings)."""
    rows = [
        {"case": "a-1", "variant": "a", "status": "completed", "reason": "", "particles": 10, "err@0.1": 0.01, "err@0.2": -0.02},
        {"case": "b-1", "variant": "b", "status": "unstable", "reason": "density left the band", "particles": 10, "err@0.1": 0.5},
        {"case": "b-2", "variant": "b", "status": "unstable", "reason": "energy grew", "particles": 10, "err@0.1": float("nan")},
    ]
    write_csv(tmp_path / "summary.csv", rows)
    summary = sphkit.open_results(tmp_path).summary
    only_b = summary[summary.variant == "b"]
    assert only_b["err@0.2"].dtype == np.float64 and only_b["err@0.2"].isna().all()
    assert only_b["err@0.1"].dtype == np.float64 and np.isnan(only_b["err@0.1"].iloc[1])
    assert abs(only_b["err@0.1"]).max() == 0.5  # the docs' abs() on a subset works
    assert list(summary["reason"]) == ["", "density left the band", "energy grew"]
    assert list(summary["status"].cat.categories)[:3] == ["completed", "unstable", "stopped"]


def test_each_case_records_its_provenance(ran):
    _, results = ran
    case = next(iter(results.values()))
    prov = case.provenance
    assert prov["sphkit"] == sphkit.__version__ and "sphkit" in prov["plugins"]
    assert prov["configuration"]["case"] == case.id and len(prov["config_sha256"]) == 64
    assert prov["components"]["kernel/cubic_spline"].startswith("sphkit:")
    assert prov["wall_time_s"] > 0 and prov["started_utc"].endswith("+00:00")
    machine = prov["machine"]
    assert machine["cores"] >= 1 and machine["python"] == sys.version.split()[0]
    assert machine["numpy"] == np.__version__ and machine["numba"] and machine["numba_threads"] == 1


def test_seeds_are_recorded(tmp_path):
    from sphkit.run.provenance import find_seeds

    config = {"scene": {"layout": {"kind": "random", "seed": 3}}, "scheme": {"noise_seed": 1, "corrections": [{"seed": 2}]}}
    assert find_seeds(config) == {"scene.layout.seed": 3, "scheme.noise_seed": 1, "scheme.corrections[0].seed": 2}


def test_a_second_run_skips_everything_and_open_results_reads_the_same(ran):
    study, results = ran
    again = sphkit.run_study(study, results.directory, workers=1)
    assert not again.run.ran and len(again.run.skipped) == 4
    opened = sphkit.open_results(results.directory)
    assert summary_rows(opened.directory) == summary_rows(results.directory)
    assert opened.run is None and repr(opened).startswith("StudyResults(")


def test_run_case_runs_one_case_again(ran):
    study, results = ran
    case_id = study.cases()[0].id
    before = results[case_id].provenance["started_utc"]
    case = sphkit.run_case(study, case_id, results.directory)
    assert case.status == "completed" and case.id == case_id
    assert case.provenance["executor"] == "python api, in this process"
    assert case.provenance["started_utc"] >= before


def test_import_sphkit_stays_light():
    code = "import sys, sphkit; print('sphkit.results.api' in sys.modules, 'numba' in sys.modules); sphkit.open_results; print('sphkit.results.api' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["False", "False", "True"]



def test_the_cases_come_in_the_studys_order(ran):
    """``list(results)`` follows the study (the summary's rows), not the directory names
    (the tiny study's standard cases come before its corrected ones: not alphabetical)."""
    study, results = ran
    in_study = [c.id for c in study.cases()]
    assert in_study != sorted(in_study)
    assert list(results) == in_study == list(results.summary["case"])
