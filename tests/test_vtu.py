"""ParaView snapshots: the VTK XML files sphkit writes, read back by meshio (an independent reader)."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest
from tiny_study import one_thread, tiny_study, write_study  # noqa: F401 - one_thread is a fixture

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
    write_vtu(path, x, data, time=2.5e-4)
    mesh = meshio.read(path)
    assert mesh.field_data["TimeValue"].tolist() == [2.5e-4]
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
        assert mesh.field_data["TimeValue"].tolist() == [t]
        np.testing.assert_array_equal(mesh.point_data["h"], np.full(snap.n, case.status_record["h"]))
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


def test_the_arrays_are_appended_compressed_in_vtks_layout(tmp_path):
    """What ParaView's reader expects: ``<AppendedData encoding="raw">``, then ``_``, then one
    block per array (VTK's UInt64 compression header, then zlib data), each ``DataArray``
    pointing at its block by an offset counted from just after the underscore."""
    import zlib

    n = 1257
    rng = np.random.default_rng(0)
    x = rng.random((n, 2))
    data = {"density": np.full(n, 1000.0), "id": np.arange(n, dtype=np.int64)}
    path = tmp_path / "p.vtu"
    write_vtu(path, x, data, time=1.0e-3)
    raw = path.read_bytes()
    head, rest = raw.split(b'<AppendedData encoding="raw">', 1)
    blocks = rest[rest.index(b"_") + 1 :]
    root = ET.fromstring(head + b"</VTKFile>")
    assert root.get("compressor") == "vtkZLibDataCompressor" and root.get("header_type") == "UInt64"
    arrays = list(root.iter("DataArray"))
    assert {a.get("format") for a in arrays} == {"appended"}
    offsets = [int(a.get("offset")) for a in arrays]
    assert offsets[-1] == 0 and offsets == sorted(offsets, reverse=True)  # blocks in reverse order (meshio)
    for a, offset in zip(arrays, offsets):
        n_blocks, size, last, packed = np.frombuffer(blocks[offset : offset + 32], dtype="<u8")
        assert (n_blocks, last) == (1, 0)
        values = zlib.decompress(blocks[offset + 32 : offset + 32 + packed])
        assert len(values) == size
        if a.get("Name") == "id":
            np.testing.assert_array_equal(np.frombuffer(values, dtype="<i8"), data["id"])
    field = root.find("UnstructuredGrid/FieldData/DataArray")
    assert field.get("Name") == "TimeValue" and field.get("NumberOfTuples") == "1"


def test_compressed_snapshots_are_smaller_than_the_inline_base64_ones(tmp_path):
    """A 1,257-particle drop: its snapshot is under half the size of the same arrays as
    inline base64 (what sphkit wrote before: 245 KB)."""
    import sphkit

    study = tmp_path / "drop.yaml"
    study.write_text(tiny_study("drop", t_end=2.0e-5, sweep=None).replace("dx: 0.1", "dx: 0.05"))
    case = sphkit.run_case(study, "standard", tmp_path / "out")
    assert case.status == "completed"
    path = case.directory / "snapshots" / "particles_0002.vtu"
    mesh = meshio.read(path)
    assert len(mesh.points) == 1257
    arrays = [mesh.points, *mesh.point_data.values(), *(np.asarray(c.data) for c in mesh.cells)]
    inline = sum(4 * -(-(np.asarray(a).nbytes + 8) // 3) for a in arrays)  # base64 of header + data
    assert path.stat().st_size < inline / 2, (path.stat().st_size, inline)


def test_meshio_reads_every_array_whatever_their_compressed_sizes(tmp_path):
    """meshio looks a raw block's tag up by an offset it has rewritten in the tags before:
    the layout must keep the two from meeting (see ``sphkit.contract.output._Appended``).
    A drop's arrays at many particle counts give many different compressed sizes."""
    for n in range(1, 400, 2):
        rng = np.random.default_rng(n)
        x = rng.random((n, 2))
        data = {
            "velocity": -100.0 * x * [1, -1],
            "density": 1000.0 + 1e-3 * rng.random(n),
            "pressure": rng.random(n) * 1e3,
            "mass": np.full(n, 10.0),
            "h": np.full(n, 0.13),
            "id": np.arange(n, dtype=np.int64),
            "c": np.full(n, 1400.0) + rng.random(n),
            "volume": np.full(n, 0.01),
            "vstar": rng.random((n, 2)),
        }
        path = tmp_path / f"p{n}.vtu"
        write_vtu(path, x, data, time=0.1 * n)
        mesh = meshio.read(path)
        for name, values in data.items():
            np.testing.assert_array_equal(np.asarray(mesh.point_data[name])[:, :2] if values.ndim == 2 else mesh.point_data[name], values)
