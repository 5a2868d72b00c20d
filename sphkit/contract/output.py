"""Files a case writes: atomic text files, CSV time series, VTK XML particle snapshots,
and the readers of the tables (pandas) and snapshots (meshio).

Every file is written to a temporary name in the same directory and renamed
into place, so a killed run never leaves a half-written file under its final
name. Snapshots are VTK XML unstructured grids (``.vtu``, one vertex cell per
particle, its time as the field datum ``TimeValue``, the arrays compressed by zlib and
appended raw) collected in a ``.pvd`` file, which ParaView opens as a time series.

What is written by hand and what by a library: tables are written by the standard
library's :mod:`csv` (floats by ``repr``, so they read back exactly) and read by
pandas (:func:`read_table`); snapshots are read by meshio (:func:`read_vtu`,
:func:`read_mesh`), which reads any ``.vtu``. The ``.vtu`` writer stays our own (80
lines, checked against meshio as an independent reader in ``tests/test_vtu.py``):
meshio writes only to a path, not through the atomic write every result file takes,
and it has no ``.pvd`` collection writer.
"""

from __future__ import annotations

import csv
import errno
import io
import json
import math
import os
import re
import tempfile
import zlib
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from sphkit.contract.errors import ExitCode, SphkitError

#: Error numbers that put the fault on the machine, not on the path asked for: a full disk
#: or quota, a read-only or failing file system, no permission, no memory.
MACHINE_FAULTS = frozenset(
    {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EIO, errno.EACCES, errno.EPERM, errno.EFBIG, errno.ENOMEM}
)


class OutputError(SphkitError):
    """A result file could not be written (permissions, disk full, ...).

    ``errno`` is the operating system's error number, when there was one. A fault of the
    machine (:data:`MACHINE_FAULTS`) ends a command with exit code 1 and stops a study at
    once (every case after it would fail the same way); any other (a path that is not a
    directory, a name too long) is the input's: exit code 2.
    """

    def __init__(self, message: str, errno: int | None = None) -> None:
        super().__init__(message)
        self.errno = errno
        self.exit_code = ExitCode.CASES_FAILED if self.machine_fault else ExitCode.USAGE_ERROR

    def __reduce__(self) -> tuple[Any, ...]:  # raised in worker processes, re-raised here
        return (type(self), (str(self), self.errno))

    @property
    def machine_fault(self) -> bool:
        return self.errno in MACHINE_FAULTS


def current_umask() -> int:
    """The process's file-creation mask (read without changing it where the system allows)."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file renamed into place, with the
    permissions a plain ``open`` would give (``0666`` less the umask)."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        try:
            os.fchmod(fd, 0o666 & ~current_umask())  # mkstemp makes it 0600
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, path)
        except BaseException:
            try:
                os.unlink(tmp)
            except OSError:
                pass
            raise
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}", exc.errno) from None


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


def write_json(path: Path, data: Any) -> None:
    atomic_write_text(path, json.dumps(_jsonable(data), indent=2, sort_keys=False) + "\n")


def read_json(path: Path) -> Any:
    with open(path, encoding="utf-8") as fh:
        return json.load(fh)


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, Mapping):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return str(obj)
    return obj


def write_csv(path: Path, rows: Sequence[Mapping[str, Any]], columns: Sequence[str] | None = None) -> None:
    if columns is None:
        seen: dict[str, None] = {}
        for row in rows:
            for key in row:
                seen.setdefault(key, None)
        columns = list(seen)
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(columns), extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: _csv_value(row.get(k, "")) for k in columns})
    atomic_write_text(path, buf.getvalue())


def _csv_value(v: Any) -> Any:
    if isinstance(v, float):
        return repr(v)
    return v


#: Columns of sphkit's tables that hold text (besides ``sweep:*`` values that are not numbers).
TEXT_COLUMNS = frozenset({"case", "variant", "status", "reason", "criterion"})
#: Columns that count (steps, particles): integers when no cell is empty.
COUNT_COLUMNS = frozenset({"particles", "steps", "evaluations", "step", "fallbacks"})
#: The statuses a case can have, in the order tables sort them.
STATUSES = ("completed", "unstable", "stopped", "failed", "incomplete")


def read_table(path: Path) -> Any:
    """A CSV table sphkit wrote (``summary.csv``, ``series.csv``) as a pandas DataFrame,
    each column typed from the whole table.

    A column whose every non-empty cell is a number is ``float64`` with NaN for
    empty cells (``int64`` for the counts of :data:`COUNT_COLUMNS` when none is
    empty), so any subset of rows has the same types. ``status`` and ``variant``
    are categoricals (the statuses in :data:`STATUSES` order, the variants in the
    order they first appear); any other column is text, with ``""`` for empty cells.
    """
    import pandas as pd

    raw = pd.read_csv(path, dtype=str, keep_default_na=False)
    out = {}
    for name in raw.columns:
        text = raw[name]
        filled = text != ""
        numeric = name not in TEXT_COLUMNS and all(_is_number(v) for v in text[filled].unique())
        if numeric:
            numbers = pd.Series([float(v) if v else math.nan for v in text], index=raw.index)
        if numeric and name in COUNT_COLUMNS and filled.all():
            out[name] = numbers.astype("int64")
        elif numeric:
            out[name] = numbers.astype("float64")
        elif name == "status":
            known = [s for s in STATUSES] + sorted(set(text) - set(STATUSES))
            out[name] = pd.Categorical(text, categories=known)
        elif name == "variant":
            out[name] = pd.Categorical(text, categories=list(dict.fromkeys(text)))
        else:
            out[name] = text.astype(object)
    return pd.DataFrame(out, index=raw.index)


def _is_number(text: str) -> bool:
    try:
        float(text)  # also "nan", "inf", "-inf": how non-finite values are written
    except ValueError:
        return False
    return True


# -- VTK XML ---------------------------------------------------------------------------

_VTK_TYPES = {np.dtype(np.float64): "Float64", np.dtype(np.float32): "Float32", np.dtype(np.int64): "Int64", np.dtype(np.int32): "Int32", np.dtype(np.uint8): "UInt8"}


class _Appended:
    """The arrays of one ``.vtu``, each a zlib-compressed block appended raw after the XML.

    A block is VTK's compression header (``header_type="UInt64"``: the number of blocks, 1;
    the uncompressed size of a block; that of a partial last block, 0 as there is none; the
    compressed size of each block) followed by the compressed bytes; a ``DataArray`` tag names
    its block by its ``offset``, counted in bytes from just after the ``_`` that opens the
    appended data.

    The blocks are laid out in the reverse order of their tags (the format allows any order).
    meshio (5.3) reads raw appended data by rewriting each tag's offset into a base64 string it
    builds and then looking up the next block's tag by its offset, first match in the file: in
    the tags' own order a rewritten offset can equal a later block's and take its place (the
    velocity read as the pressure); in reverse order every tag still to be read comes first.
    """

    _MARK = "\x00"  # placeholder around a block's number in a tag (no XML text holds it)

    def __init__(self) -> None:
        self.blocks: list[bytes] = []

    def array(self, name: str, values: np.ndarray, components: int, indent: int = 8, tuples: int | None = None) -> str:
        raw = np.ascontiguousarray(values).tobytes()
        packed = zlib.compress(raw)
        self.blocks.append(np.array([1, len(raw), 0, len(packed)], dtype="<u8").tobytes() + packed)
        ncomp = f' NumberOfComponents="{components}"' if components > 1 else ""
        ntuples = f' NumberOfTuples="{tuples}"' if tuples is not None else ""
        vtk_type = _VTK_TYPES[np.asarray(values).dtype]
        mark = f"{self._MARK}{len(self.blocks) - 1}{self._MARK}"
        return f'{" " * indent}<DataArray type="{vtk_type}" Name="{name}"{ncomp}{ntuples} format="appended" offset="{mark}"/>\n'

    def join(self, xml: str) -> bytes:
        """``xml`` with every tag's offset filled in, followed by the blocks."""
        offsets, at = [0] * len(self.blocks), 0
        for k in reversed(range(len(self.blocks))):
            offsets[k], at = at, at + len(self.blocks[k])
        xml = re.sub(f"{self._MARK}(\\d+){self._MARK}", lambda m: str(offsets[int(m.group(1))]), xml)
        return xml.encode() + b"".join(reversed(self.blocks))


def write_vtu(path: Path, points: np.ndarray, point_data: Mapping[str, np.ndarray], *, time: float) -> None:
    """Write particles at ``time`` as a VTK XML unstructured grid of vertex cells.

    ``points`` is ``[n, dim]`` (padded to 3D); each ``point_data`` array is ``[n]``
    or ``[n, k]`` (vectors of a 2D run are padded to 3 components). ``time`` is the
    field datum ``TimeValue`` (what ParaView shows for a file opened on its own). The
    arrays are compressed (zlib) and appended raw after the XML, in the layout of VTK's
    own writer (``encoding="raw"``, see :class:`_Appended`), which ParaView and meshio read.
    """
    n, dim = points.shape
    pts = np.zeros((n, 3))
    pts[:, :dim] = points
    data = _Appended()
    parts = [
        '<?xml version="1.0"?>\n',
        '<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64" '
        'compressor="vtkZLibDataCompressor">\n',
        "  <UnstructuredGrid>\n",
        "    <FieldData>\n",
        data.array("TimeValue", np.array([time], dtype=np.float64), 1, indent=6, tuples=1),
        "    </FieldData>\n",
        f'    <Piece NumberOfPoints="{n}" NumberOfCells="{n}">\n',
        "      <PointData>\n",
    ]
    for name, arr in point_data.items():
        arr = np.asarray(arr)
        if arr.ndim == 2 and arr.shape[1] == dim and dim < 3:
            padded = np.zeros((n, 3), dtype=arr.dtype)
            padded[:, :dim] = arr
            arr = padded
        comps = 1 if arr.ndim == 1 else arr.shape[1]
        if arr.dtype not in _VTK_TYPES:
            arr = arr.astype(np.float64)
        parts.append(data.array(name, arr, comps))
    parts += [
        "      </PointData>\n",
        "      <Points>\n",
        data.array("Points", pts, 3),
        "      </Points>\n",
        "      <Cells>\n",
        data.array("connectivity", np.arange(n, dtype=np.int64), 1),
        data.array("offsets", np.arange(1, n + 1, dtype=np.int64), 1),
        data.array("types", np.full(n, 1, dtype=np.uint8), 1),  # VTK_VERTEX
        "      </Cells>\n",
        "    </Piece>\n",
        "  </UnstructuredGrid>\n",
        '  <AppendedData encoding="raw">\n   _',
    ]
    # the newline after the data ends it for readers that look for one (meshio)
    atomic_write_bytes(path, data.join("".join(parts)) + b"\n  </AppendedData>\n</VTKFile>\n")


def write_pvd(path: Path, entries: Iterable[tuple[float, str]]) -> None:
    """A ParaView collection of ``(time, relative .vtu path)`` entries."""
    lines = ['<?xml version="1.0"?>\n', '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n', "  <Collection>\n"]
    for t, file in entries:
        lines.append(f'    <DataSet timestep="{t!r}" group="" part="0" file="{file}"/>\n')
    lines += ["  </Collection>\n", "</VTKFile>\n"]
    atomic_write_text(path, "".join(lines))


def read_vtu(path: Path) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Points ``[n, 3]`` and point data of a VTK XML unstructured grid, read by meshio
    (any ``.vtu``: sphkit's own, or one saved again by ParaView, compressed or not)."""
    mesh = read_mesh(path)
    return np.asarray(mesh.points), {k: np.asarray(v) for k, v in mesh.point_data.items()}


def read_mesh(path: Path) -> Any:
    """A snapshot as a :class:`meshio.Mesh` (one vertex cell per particle)."""
    import meshio

    try:
        return meshio.read(path, file_format="vtu")
    except (OSError, ValueError, KeyError, SyntaxError, meshio.ReadError) as exc:  # SyntaxError: XML parse errors
        raise OutputError(f"{path}: cannot read the snapshot: {exc}") from None
