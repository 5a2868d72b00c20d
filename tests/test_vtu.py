"""ParaView snapshots: the VTK XML files sphkit writes, read back by meshio (an independent reader)."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest
from tiny_study import one_thread, write_study  # noqa: F401 - one_thread is a fixture

from sphkit.contract.output import read_vtu, write_pvd, write_vtu

meshio = pytest.importorskip("meshio")

pytestmark = pytest.mark.usefixtures("one_thread")


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_meshio_reads_back_the_arrays_written(tmp_path, dim):
    rng = np.random.default_rng(dim)
    n = 57
    x = rng.normal(size=(n, dim))
    data = {
        "velocity": rng.normal(size=(n, dim)),
        "density": 1000 + rng.random(n),
        "pressure": rng.normal(size=n) * 1e5,
        "id": np.arange(n, dtype=np.int64),
        "kind": rng.integers(0, 2, n).astype(np.int32),
    }
    path = tmp_path / "p.vtu"
    write_vtu(path, x, data)
    mesh = meshio.read(path)
    padded = np.zeros((n, 3))
    padded[:, :dim] = x
    np.testing.assert_array_equal(mesh.points, padded)
    velocity = np.zeros((n, 3))
    velocity[:, :dim] = data["velocity"]
    np.testing.assert_array_equal(mesh.point_data["velocity"], velocity)
    for name in ("density", "pressure", "id", "kind"):
        np.testing.assert_array_equal(np.asarray(mesh.point_data[name]).reshape(n), data[name])
        assert np.asarray(mesh.point_data[name]).dtype == data[name].dtype
    assert mesh.cells[0].type == "vertex" and len(mesh.cells[0].data) == n
    ours, ours_data = read_vtu(path)  # sphkit's own reader agrees
    np.testing.assert_array_equal(ours, mesh.points)
    np.testing.assert_array_equal(ours_data["density"], data["density"])


def test_a_cases_snapshots_parse_back_to_its_particles(tmp_path):
    import sphkit

    study = write_study(tmp_path, name="vtu", t_end=2.0e-4, sweep=None)
    case = sphkit.run_case(study, "standard", tmp_path / "out")
    assert case.status == "completed"
    pvd = ET.parse(case.directory / "snapshots" / "case.pvd").getroot()
    entries = [(float(d.get("timestep")), d.get("file")) for d in pvd.iter("DataSet")]
    assert [t for t, _ in entries] == [0.0, 1.0e-4, 2.0e-4]
    for (t, file), snap in zip(entries, case.snapshots()):
        mesh = meshio.read(case.directory / "snapshots" / file)
        assert snap.t == t and mesh.points.shape == (snap.n, 3)
        np.testing.assert_array_equal(mesh.points[:, :2], snap.x)
        np.testing.assert_array_equal(mesh.point_data["density"], snap["density"])
        np.testing.assert_array_equal(mesh.point_data["velocity"][:, :2], snap.v)
        assert np.all(mesh.points[:, 2] == 0.0)
    first = case.snapshot(0)
    np.testing.assert_allclose(first.v[:, 0], -100.0 * first.x[:, 0])  # the drop's initial velocity field
    mass = meshio.read(case.directory / "snapshots" / entries[-1][1]).point_data["mass"]
    assert np.isclose(mass.sum(), 1000.0 * 0.1**2 * snap.n)


def test_a_pvd_collection_lists_its_files_in_time_order(tmp_path):
    write_pvd(tmp_path / "c.pvd", [(0.0, "a.vtu"), (2.5e-4, "b.vtu")])
    root = ET.parse(tmp_path / "c.pvd").getroot()
    assert root.get("type") == "Collection"
    assert [(d.get("timestep"), d.get("file")) for d in root.iter("DataSet")] == [("0.0", "a.vtu"), ("0.00025", "b.vtu")]
