"""The Datasets of a study's results: every swept key a coordinate along ``case`` (with its
unit and whether it is a seed), every stored field a variable (with its unit)."""

from __future__ import annotations

import json
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import xarray as xr
from tiny_study import one_thread, tiny_study  # noqa: F401 - one_thread is a fixture

import sphkit
from sphkit.contract.output import read_vtu
from sphkit.results.api import CaseResults, StudyResults

pytestmark = pytest.mark.usefixtures("one_thread")

T_END = 1.0e-4
#: A lattice of dx = 0.2 on the unit disk has 81 particles: the random layouts have as many,
#: so that every case goes into one Dataset.
PARTICLES = 81

STUDY = tiny_study(
    "axes",
    T_END,
    sweep=None,
    dx=0.2,
    output_times=[T_END],
    extra=f"""sweep:
  product:
    scheme.h_factor: [1.2, 1.4]
    scene.layout:
      - {{kind: lattice, dx: 0.2}}
      - {{kind: random, n: {PARTICLES}, seed: 1}}
      - {{kind: random, n: {PARTICLES}, seed: 2}}
""",
)


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory, one_thread: None) -> StudyResults:  # noqa: F811
    folder = tmp_path_factory.mktemp("axes")
    (folder / "study.yaml").write_text(STUDY)
    out = sphkit.run_study(sphkit.load_study(folder / "study.yaml"), folder / "out", workers=1, report=False)
    assert len(out) == 12 and set(out.summary["status"]) == {"completed"}
    return out


@pytest.fixture(scope="module")
def ds(results: StudyResults) -> Any:
    return results.to_xarray()


def stored(case: CaseResults, t: float) -> dict[str, np.ndarray]:
    """The point arrays of a case's snapshot file at ``t``, read from the file itself."""
    pvd = case.directory / "snapshots" / "case.pvd"
    entries = {float(e.get("timestep", "nan")): e.get("file", "") for e in ET.parse(pvd).getroot().iter("DataSet")}
    return read_vtu(pvd.parent / entries[t])[1]


def layout_of(case: CaseResults) -> dict[str, Any]:
    return dict(case.config["scene"]["layout"])


def test_every_swept_key_is_a_coordinate_along_case(results: StudyResults, ds: Any) -> None:
    swept = ["scheme.h_factor", "scene.layout.kind", "scene.layout.dx", "scene.layout.n", "scene.layout.seed"]
    assert all(ds[name].dims == ("case",) for name in swept)
    assert sorted(set(ds["scheme.h_factor"].values)) == [1.2, 1.4]
    for case_id in ds["case"].values:
        case = results[str(case_id)]
        here = ds.sel(case=case_id)
        assert float(here["scheme.h_factor"]) == case.config["scheme"]["h_factor"]
        layout = layout_of(case)
        assert str(here["scene.layout.kind"].values) == layout["kind"]
        if layout["kind"] == "lattice":
            assert float(here["scene.layout.dx"]) == 0.2
            assert np.isnan(float(here["scene.layout.seed"])) and np.isnan(float(here["scene.layout.n"]))
        else:
            assert np.isnan(float(here["scene.layout.dx"]))
            assert float(here["scene.layout.seed"]) == layout["seed"] and float(here["scene.layout.n"]) == PARTICLES
    # the coordinates select: the cases of one smoothing length, the lattice ones
    assert ds.where(ds["scheme.h_factor"] == 1.4, drop=True).sizes["case"] == 6
    lattice = ds.isel(case=(ds["scene.layout.kind"] == "lattice").values)
    assert lattice.sizes["case"] == 4 and set(lattice["variant"].values) == {"standard", "corrected"}
    # what the coordinates hold along case is what the case ids say
    assert all(f"h_factor{h:g}" in str(c) for c, h in zip(ds["case"].values, ds["scheme.h_factor"].values))


def test_the_coordinates_carry_their_units_and_which_are_seeds(ds: Any) -> None:
    dx = ds["scene.layout.dx"].attrs
    assert dx["units"] == "m" and dx["seed"] == 0 and "spacing" in dx["description"]
    seed = ds["scene.layout.seed"].attrs
    assert seed["seed"] == 1 and "units" not in seed and "seed" in seed["description"]
    h_factor = ds["scheme.h_factor"].attrs
    assert h_factor["seed"] == 0 and "units" not in h_factor and "smoothing length" in h_factor["description"]
    seeds = [name for name, c in ds.coords.items() if c.attrs.get("seed")]
    assert seeds == ["scene.layout.seed"]


def test_results_written_before_the_axes_were_recorded_still_get_the_coordinates(
    results: StudyResults, tmp_path: Path
) -> None:
    old = tmp_path / "old"
    shutil.copytree(results.directory, old)
    for status in old.glob("*/status.json"):
        record = json.loads(status.read_text())
        assert record.pop("axes")
        status.write_text(json.dumps(record))
    ds = sphkit.open_results(old).to_xarray()
    assert ds["scene.layout.seed"].attrs["seed"] == 1  # by its name
    assert ds["scheme.h_factor"].attrs["seed"] == 0 and ds["scene.layout.dx"].attrs["seed"] == 0
    assert not any("units" in ds[name].attrs for name in ds["case"].coords if "." in str(name))
    now = results.to_xarray()
    for name in ("scheme.h_factor", "scene.layout.dx", "scene.layout.seed", "scene.layout.kind"):
        np.testing.assert_array_equal(ds[name].values, now[name].values)


def test_every_stored_field_is_a_variable_with_the_values_of_the_snapshot_files(results: StudyResults, ds: Any) -> None:
    assert {"x", "v", "density", "pressure", "mass", "h", "c", "volume"} <= set(ds.data_vars)
    assert "id" not in ds.data_vars  # the particle numbers are the particle coordinate
    for name in ("c", "h", "volume", "density"):
        assert ds[name].dims == ("case", "time", "particle")
    units = {name: ds[name].attrs.get("units") for name in ds.data_vars}
    assert units["c"] == "m/s" and units["h"] == "m" and units["x"] == "m" and units["v"] == "m/s"
    assert units["density"] == "kg/m^3" and units["pressure"] == "Pa"
    assert units["mass"] == "kg/m" and units["volume"] == "m^2"  # 2D: per metre of depth
    for case_id in ds["case"].values:
        case = results[str(case_id)]
        for t in (0.0, T_END):
            files = stored(case, t)
            here = ds.sel(case=case_id, time=t)
            for name in ("c", "h", "volume", "pressure"):
                np.testing.assert_array_equal(here[name].values, files[name])
    # h is the h_factor times the spacing: a coordinate and a variable of the same Dataset agree
    lattice = ds.isel(case=(ds["scene.layout.kind"] == "lattice").values)
    np.testing.assert_allclose(lattice["h"].max(["time", "particle"]), lattice["scheme.h_factor"] * lattice["scene.layout.dx"])
    np.testing.assert_allclose(lattice["h"].min(["time", "particle"]), lattice["scheme.h_factor"] * lattice["scene.layout.dx"])


def test_a_field_only_some_cases_store_is_nan_in_the_others(results: StudyResults, ds: Any) -> None:
    standard = (ds["variant"] == "standard").values
    # the standard scheme's XSPH velocity (a vector), the corrected one's stresses (tensors)
    assert ds["vstar"].dims == ("case", "time", "particle", "dim") and ds["vstar"].attrs["units"] == "m/s"
    assert ds["gradv"].dims == ("case", "time", "particle", "dim", "dim2") and ds["gradv"].attrs["units"] == "1/s"
    assert ds["tau"].attrs["units"] == "Pa"
    assert standard.sum() == 6
    assert bool(ds["vstar"].isel(case=standard).notnull().all()) and bool(ds["vstar"].isel(case=~standard).isnull().all())
    assert bool(ds["gradv"].isel(case=standard).isnull().all()) and bool(ds["gradv"].isel(case=~standard).notnull().all())
    case = results.variant("corrected")[0]
    files = stored(case, T_END)
    gradv = ds["gradv"].sel(case=case.id, time=T_END)
    assert files["gradv"].shape == (PARTICLES, 4)  # row-major dv_a/dx_b
    np.testing.assert_array_equal(gradv.sel(dim="x", dim2="y").values, files["gradv"][:, 1])
    np.testing.assert_array_equal(gradv.sel(dim="y", dim2="x").values, files["gradv"][:, 2])
    case = results.variant("standard")[0]
    np.testing.assert_array_equal(ds["vstar"].sel(case=case.id, time=T_END).values, stored(case, T_END)["vstar"][:, :2])


def test_one_case_carries_its_sweep_as_scalar_coordinates(results: StudyResults, ds: Any) -> None:
    cases = [c for c in results.variant("standard") if layout_of(c)["kind"] == "random"]
    one = cases[0].to_xarray()
    assert one["scheme.h_factor"].dims == () and float(one["scheme.h_factor"]) == cases[0].config["scheme"]["h_factor"]
    assert one["scene.layout.seed"].attrs["seed"] == 1 and int(one["scene.layout.seed"]) == layout_of(cases[0])["seed"]
    assert "scene.layout.dx" not in one.coords  # a random layout has no spacing
    assert {"c", "h", "vstar"} <= set(one.data_vars) and "gradv" not in one.data_vars
    assert one["c"].attrs["units"] == "m/s"
    # the scalar coordinates become coordinates along case when the Datasets are joined
    joined = xr.concat([c.to_xarray() for c in cases], dim="case", coords="different", compat="equals", join="outer")
    assert list(joined["scene.layout.seed"].values) == [layout_of(c)["seed"] for c in cases]
    assert joined["scene.layout.seed"].attrs["seed"] == 1
    np.testing.assert_array_equal(joined["c"].values, ds["c"].sel(case=[c.id for c in cases]).values)


def test_the_dataset_is_written_to_netcdf_with_its_attributes(ds: Any, tmp_path: Path) -> None:
    pytest.importorskip("scipy")  # xarray's netCDF 3 writer
    ds.to_netcdf(tmp_path / "axes.nc", engine="scipy")
    with xr.open_dataset(tmp_path / "axes.nc", engine="scipy") as back:
        assert back["scene.layout.dx"].attrs["units"] == "m" and int(back["scene.layout.seed"].attrs["seed"]) == 1
        assert list(back["scene.layout.kind"].values) == list(ds["scene.layout.kind"].values)
        np.testing.assert_array_equal(back["c"].values, ds["c"].values)
        assert back["h"].attrs["units"] == "m"
