"""The Python API: studies and their results from a notebook or a script.

::

    import sphkit

    if __name__ == "__main__":   # the cases run in worker processes that import this file
        study = sphkit.load_study("studies/paper_elliptical_drop.yaml")
        results = sphkit.run_study(study, "results/drop", workers=2)   # resumes if run before

    results = sphkit.open_results("results/drop")   # read back, runs nothing
    summary = results.summary                       # a pandas DataFrame, one row per case
    summary["ab_error_extent@0.008"]                # float64, NaN where a case did not get there
    case = results.variant("corrected")[0]
    case.series                                     # a DataFrame: one row per recorded time
    case.snapshot(-1).x, case.mesh(-1)              # the last particles: [n, dim] array, meshio.Mesh
    results.to_xarray()                             # case x time x particle, as an xarray Dataset;
                                                    # the swept values are coordinates along case

Everything here is a thin layer over :mod:`sphkit.study`, :mod:`sphkit.run`
and the files a run writes; see ``docs/python_api.md``.
"""

from __future__ import annotations

import csv
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pandas as pd
import yaml

from sphkit.contract.errors import SphkitError
from sphkit.contract.output import read_json, read_mesh, read_table, read_vtu
from sphkit.contract.registry import build_registry, import_plugin_modules
from sphkit.results.report import write_report
from sphkit.results.verdicts import is_seed
from sphkit.run.case import run_case as _run_case
from sphkit.run.casedir import PROVENANCE_FILE, STATUS_FILE, case_directory
from sphkit.run.progress import StudyProgress
from sphkit.run.scheduler import run_study as _run
from sphkit.study import instantiate, read_yaml
from sphkit.study import load_study as _load
from sphkit.study.axes import sweep_leaves
from sphkit.study.diagnostics import did_you_mean

__all__ = [
    "CaseResults",
    "Snapshot",
    "StudyResults",
    "load_study",
    "open_results",
    "run_case",
    "run_study",
]


# -- snapshots ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class Snapshot:
    """The particles of a case at one output time.

    ``points`` is ``[n, 3]`` as stored (2D runs have z = 0); ``x`` is the
    positions in the case's dimension; ``data`` holds the point arrays as stored
    (``velocity [n, 3]``, ``density``, ``pressure``, ``mass``, ``h``, ``id`` and the
    fields the scheme's components add, e.g. ``c``, ``volume``, ``gradv [n, dim * dim]``),
    also reachable as ``snapshot["density"]``.
    """

    t: float
    file: Path
    points: np.ndarray
    data: dict[str, np.ndarray]
    dim: int

    @property
    def x(self) -> np.ndarray:
        return self.points[:, : self.dim]

    @property
    def v(self) -> np.ndarray:
        return self.data["velocity"][:, : self.dim]

    @property
    def n(self) -> int:
        return self.points.shape[0]

    def __getitem__(self, name: str) -> np.ndarray:
        return self.data[name]


#: Stored point arrays that take another name in a Dataset (``points`` are the positions);
#: ``id`` is not a variable: it numbers the particles, as the ``particle`` coordinate does.
_RENAMED = {"points": "x", "velocity": "v"}
_NOT_VARIABLES = frozenset({"id"})

#: Unit and description of the fields sphkit's own components store, by variable name (the
#: snapshots do not record them). Mass and volume are per metre of depth in 2D (per square
#: metre of cross-section in 1D): see :func:`_variable_attrs`.
_FIELDS: dict[str, tuple[str, str]] = {
    "x": ("m", "position"),
    "v": ("m/s", "velocity"),
    "density": ("kg/m^3", "density"),
    "pressure": ("Pa", "pressure"),
    "mass": ("kg", "mass"),
    "volume": ("m^3", "particle volume m / rho of the last evaluation"),
    "h": ("m", "smoothing length"),
    "c": ("m/s", "sound speed"),
    "vstar": ("m/s", "filtered advection velocity (XSPH)"),
    "gradv": ("1/s", "velocity gradient dv_a/dx_b (dim: a, dim2: b)"),
    "tau": ("Pa", "viscous stress"),
    "p_over_rho2": ("m^5/(kg s^2)", "p / rho^2 of the last evaluation"),
    "rho_summation": ("kg/m^3", "kernel sum of the masses, before it replaces the density"),
    "rho_shepard": ("kg/m^3", "Shepard-filtered density, before it replaces the density"),
    "dv_transport": ("m/s", "transport velocity less the velocity"),
}
#: Per particle and per metre of depth (2D) or square metre of cross-section (1D).
_EXTENSIVE = {"mass": ("kg/m^2", "kg/m", "kg"), "volume": ("m", "m^2", "m^3")}


def _variable_attrs(name: str, dim: int) -> dict[str, str]:
    """``units`` and ``description`` of a variable, where sphkit knows them (``{}`` else).

    A 2D run's particle is a prism of unit depth: its mass is in kg/m and its volume in m^2,
    so that ``mass / volume`` is a density in kg/m^3 in every dimension.
    """
    if name not in _FIELDS:
        return {}
    units, description = _FIELDS[name]
    if name in _EXTENSIVE and dim < 3:
        units = _EXTENSIVE[name][dim - 1]
        description += " (per metre of depth)" if dim == 2 else " (per square metre of cross-section)"
    return {"units": units, "description": description}


#: What a stored point array is, as a component's :class:`~sphkit.contract.components.FieldSpec`
#: declares it: ``"scalar"``, ``"vector"`` (``dim`` columns), ``"tensor"`` (``dim * dim``,
#: row-major) or a number of columns.
_FieldShape = Literal["scalar", "vector", "tensor"] | int


def _stored_shape(name: str, arr: np.ndarray, dim: int) -> _FieldShape:
    """The shape of a stored array: a vector of a 2D or 1D run is padded to 3 components
    (zero past ``dim``: a 3-column array with other values there is 3 columns of its own),
    a tensor has ``dim * dim``."""
    if name == "points":
        return "vector"
    width = 1 if arr.ndim == 1 else int(np.prod(arr.shape[1:]))
    if width == 1:
        return "scalar"
    if dim > 1 and width == dim * dim:
        return "tensor"
    if width == dim or (width == 3 and not np.any(arr.reshape(len(arr), -1)[:, dim:])):
        return "vector"
    return width


@dataclass(frozen=True)
class _Variable:
    """How a stored point array becomes a variable ``(time, particle, ...)`` of a Dataset."""

    source: str
    name: str
    shape: _FieldShape

    @property
    def dims(self) -> tuple[str, ...]:
        """The dimensions after ``(time, particle)``."""
        if isinstance(self.shape, int):
            return (f"{self.name}_component",)
        return {"scalar": (), "vector": ("dim",), "tensor": ("dim", "dim2")}[self.shape]

    def sizes(self, dim: int) -> tuple[int, ...]:
        """The sizes of :attr:`dims` in a run of dimension ``dim``."""
        if isinstance(self.shape, int):
            return (self.shape,)
        return {"scalar": (), "vector": (dim,), "tensor": (dim, dim)}[self.shape]

    def values(self, snap: Snapshot) -> np.ndarray | None:
        """The array of ``snap`` in this variable's trailing shape (NaN past what it stores);
        ``None`` when the snapshot does not hold it."""
        arr = snap.points if self.source == "points" else snap.data.get(self.source)
        if arr is None:
            return None
        flat = np.asarray(arr, dtype=np.float64).reshape(len(arr), -1)
        sizes = self.sizes(snap.dim)
        width = int(np.prod(sizes))  # a vector's first dim columns, of the 3 stored
        out = np.full((len(arr), width), np.nan)
        out[:, : min(width, flat.shape[1])] = flat[:, :width]
        return out.reshape(len(arr), *sizes)


def _variables(snaps: Iterable[Snapshot]) -> list[_Variable]:
    """The variables the stored arrays of ``snaps`` make, in the order they are stored.

    An array read as a vector in one snapshot and as three columns in another is three
    columns; other disagreements (cases of different dimensions) keep the first reading.
    """
    shapes: dict[str, _FieldShape] = {}
    for snap in snaps:
        for source, arr in [("points", snap.points), *snap.data.items()]:
            if source in _NOT_VARIABLES:
                continue
            shape = _stored_shape(source, arr, snap.dim)
            before = shapes.setdefault(source, shape)
            if before != shape and isinstance(shape, int):
                shapes[source] = max(shape, before) if isinstance(before, int) else shape
    return [_Variable(source, _RENAMED.get(source, source), shape) for source, shape in shapes.items()]


def _snapshot_dataset(
    snaps: Sequence[Snapshot], times: Sequence[float] | None = None, variables: Sequence[_Variable] | None = None
) -> Any:
    """The snapshots of one case as an xarray Dataset ``(time, particle, ...)``, one variable
    per stored array (:func:`_variables`, or ``variables``: NaN where the case does not store
    one); with ``times``, on those times (NaN where the case has no snapshot)."""
    import xarray as xr  # here: xarray takes half a second to import and only these views need it

    dim = snaps[0].dim if snaps else 2
    n = snaps[0].n if snaps else 0
    times = [s.t for s in snaps] if times is None else list(times)
    variables = _variables(snaps) if variables is None else variables
    by_time = {_time_key(s.t): s for s in snaps}
    arrays: dict[str, Any] = {}
    for var in variables:
        values = np.full((len(times), n, *var.sizes(dim)), np.nan)
        for k, t in enumerate(times):
            snap = by_time.get(_time_key(t))
            stored = var.values(snap) if snap is not None else None
            if stored is not None:
                values[k] = stored
        arrays[var.name] = (("time", "particle", *var.dims), values, _variable_attrs(var.name, dim))
    axis = list("xyz"[:dim])
    coords: dict[str, Any] = {"time": np.asarray(times, dtype=np.float64), "particle": np.arange(n), "dim": axis}
    if any(var.shape == "tensor" for var in variables):
        coords["dim2"] = axis
    for var in variables:
        if isinstance(var.shape, int):
            coords[var.dims[0]] = np.arange(var.shape)
    return xr.Dataset(arrays, coords=coords)


def _time_key(t: float) -> float:
    return round(float(t), 12)


def _sweep_coordinates(records: Sequence[Mapping[str, Any]]) -> dict[str, tuple[np.ndarray, dict[str, Any]]]:
    """One coordinate per leaf of the cases' sweeps (status records), by dotted path: its
    values, one per record, and its ``attrs``.

    Numbers keep their dtype when every case has them and are ``float64`` with NaN for the
    cases without; anything else is text, ``""`` for the cases without. ``attrs`` are
    ``description``, ``seed`` (1 for a seed, 0 for an axis) and, where the parameter declares
    one, ``units`` (:func:`sphkit.study.axes.sweep_axes`). In results written before the
    axes were recorded, a leaf named ``seed`` is a seed and no leaf has a unit.
    """
    leaves = [sweep_leaves(r.get("sweep") or {}) for r in records]
    axes = [r.get("axes") or {} for r in records]
    out: dict[str, tuple[np.ndarray, dict[str, Any]]] = {}
    for path in dict.fromkeys(p for case in leaves for p in case):
        recorded = [a[path] for a in axes if path in a]
        seed = any(is_seed(path, a) for a in axes if path in a) if recorded else is_seed(path, {})
        attrs: dict[str, Any] = {
            "description": next((str(a["description"]) for a in recorded if a.get("description")), ""),
            "seed": int(seed),
        }
        unit = next((str(a["unit"]) for a in recorded if a.get("unit")), None)
        if unit is not None:
            attrs["units"] = unit
        out[path] = (_coordinate_values([case.get(path) for case in leaves]), attrs)
    return out


def _coordinate_values(values: Sequence[Any]) -> np.ndarray:
    """``values`` (``None`` where a case has none) as one array: see :func:`_sweep_coordinates`."""
    present = [v for v in values if v is not None]
    if all(isinstance(v, int | float | np.number) for v in present):
        if len(present) == len(values):
            return np.asarray(present)
        return np.array([np.nan if v is None else float(v) for v in values])
    return np.array(["" if v is None else _coordinate_text(v) for v in values], dtype=str)


def _coordinate_text(value: Any) -> str:
    """A swept value as text: a list (e.g. of corrections) in YAML's flow style."""
    if isinstance(value, list | tuple | Mapping):
        return str(yaml.safe_dump(value, default_flow_style=True, sort_keys=False, width=10**6)).strip()
    return str(value)


# -- results of one case and of a study ------------------------------------------------------------


@dataclass
class CaseResults:
    """What a case stored: status, configuration, provenance, series, metrics, snapshots.

    Everything is read from the case directory when first asked for.
    """

    directory: Path
    _cache: dict[str, Any] = field(default_factory=dict, repr=False)

    def _read(self, name: str, reader: Any, default: Any = None) -> Any:
        if name not in self._cache:
            path = self.directory / name
            self._cache[name] = reader(path) if path.exists() else default
        return self._cache[name]

    @property
    def id(self) -> str:
        return self.directory.name

    @property
    def status_record(self) -> dict[str, Any]:
        return self._read(STATUS_FILE, read_json, {}) or {}

    @property
    def status(self) -> str:
        """``completed``, ``unstable``, ``stopped``, ``failed`` or ``incomplete`` (no status file)."""
        return str(self.status_record.get("status", "incomplete"))

    @property
    def reason(self) -> str:
        return str(self.status_record.get("reason", ""))

    @property
    def variant(self) -> str:
        return str(self.status_record.get("variant") or self.config.get("variant", ""))

    @property
    def config(self) -> dict[str, Any]:
        """The resolved configuration (``config.yaml``)."""
        return self._read("config.yaml", read_yaml, {}) or {}

    @property
    def provenance(self) -> dict[str, Any]:
        return self._read(PROVENANCE_FILE, read_json, {}) or {}

    @property
    def series(self) -> pd.DataFrame:
        """The time series (``series.csv``) as a pandas DataFrame: one row per recorded
        time, numbers as ``float64`` (see :func:`sphkit.contract.output.read_table`)."""
        return self._read("series.csv", read_table, pd.DataFrame())

    @property
    def metrics(self) -> dict[float, dict[str, float]]:
        """Metrics at every output time (time -> name -> value)."""
        outputs = (self._read("metrics.json", read_json, {}) or {}).get("outputs", {})
        return {float(t): dict(values) for t, values in outputs.items()}

    @property
    def run_summary(self) -> dict[str, float]:
        """The whole-run numbers of the metrics (``metrics.json``'s ``summary``, e.g. ``E_drift_max``)."""
        return dict((self._read("metrics.json", read_json, {}) or {}).get("summary", {}))

    def _collection(self) -> list[tuple[float, Path]]:
        pvd = self.directory / "snapshots" / "case.pvd"
        if not pvd.exists():
            return []
        root = ET.parse(pvd).getroot()
        return [
            (float(ds.get("timestep", "nan")), pvd.parent / ds.get("file", ""))
            for ds in root.iter("DataSet")
        ]

    @property
    def snapshot_times(self) -> list[float]:
        """The times of the stored snapshots: 0, every output time reached and, for a case the
        watchdog stopped, the last good state."""
        return [t for t, _ in self._collection()]

    def _entry(self, which: int | float) -> tuple[float, Path]:
        entries = self._collection()
        if not entries:
            raise SphkitError(f"case {self.id} has no snapshots in {self.directory / 'snapshots'}")
        if isinstance(which, float):
            t, path = min(entries, key=lambda e: abs(e[0] - which))
            if abs(t - which) > 1e-9 * max(1.0, abs(which)):
                times = ", ".join(f"{e[0]:g}" for e in entries)
                raise SphkitError(f"case {self.id} has no snapshot at t = {which:g}; it has t = {times}")
            return t, path
        try:
            return entries[which]
        except IndexError:
            raise SphkitError(f"case {self.id} has {len(entries)} snapshots; there is no snapshot {which}") from None

    def snapshot(self, which: int | float = -1) -> Snapshot:
        """A snapshot by position (``int``: 0 is the initial state, -1 the last) or by time (``float``)."""
        return _read_snapshot(*self._entry(which))

    def snapshots(self) -> list[Snapshot]:
        return [_read_snapshot(t, path) for t, path in self._collection()]

    def mesh(self, which: int | float = -1) -> Any:
        """A snapshot as a :class:`meshio.Mesh` (``which`` as for :meth:`snapshot`): points
        ``[n, 3]``, one vertex cell per particle, the point arrays in ``point_data``."""
        return read_mesh(self._entry(which)[1])

    def to_xarray(self) -> Any:
        """Every snapshot of the case as an xarray Dataset with dimensions ``time``,
        ``particle`` and ``dim``: one variable per stored point array, ``x`` and ``v``
        ``(time, particle, dim)``, ``density``, ``pressure``, ``mass``, ``h``, ``c``, ...
        ``(time, particle)``, a tensor such as ``gradv`` ``(time, particle, dim, dim2)``,
        with ``units`` in their ``attrs`` where known.

        Each swept value of the case is a scalar coordinate named by its dotted path
        (``scene.layout.dx``), with ``units``, ``description`` and ``seed`` in its ``attrs``,
        so that ``xr.concat(datasets, "case")`` makes them coordinates along ``case``;
        ``case``, ``variant`` and ``status`` are in the Dataset's ``attrs``.
        """
        ds = _snapshot_dataset(self.snapshots())
        swept = {name: ((), values[0], attrs) for name, (values, attrs) in _sweep_coordinates([self.status_record]).items()}
        return ds.assign_coords(swept).assign_attrs(case=self.id, variant=self.variant, status=self.status)

    def __repr__(self) -> str:
        return f"CaseResults({self.id!r}, status={self.status!r})"


def _read_snapshot(t: float, path: Path) -> Snapshot:
    points, data = read_vtu(path)
    dim = 3
    if np.all(points[:, 2] == 0.0):
        dim = 1 if np.all(points[:, 1] == 0.0) else 2
    return Snapshot(t, path, np.array(points), {k: np.array(v) for k, v in data.items()}, dim)


@dataclass
class StudyResults(Mapping[str, CaseResults]):
    """The results directory of a study: its summary and its cases, by id.

    ``results[id]`` is a :class:`CaseResults`; ``results.variant("standard")``
    the cases of one variant. ``run`` is what the :func:`run_study` call that
    returned it did (``None`` from :func:`open_results`).
    """

    directory: Path
    run: Any = None

    @property
    def summary(self) -> pd.DataFrame:
        """``summary.csv`` as a pandas DataFrame, one row per case: metric columns
        ``float64`` (NaN where a case did not reach an output time), ``status`` and
        ``variant`` categoricals (see :func:`sphkit.contract.output.read_table`)."""
        path = self.directory / "summary.csv"
        return read_table(path) if path.exists() else pd.DataFrame()

    def _case_dirs(self) -> dict[str, Path]:
        """The case directories in the study's order (that of ``summary.csv``), then any
        case the summary does not list (a study stopped before writing it) by name."""
        found = {p.name: p for p in sorted(self.directory.iterdir()) if p.is_dir() and (p / STATUS_FILE).exists()}
        order = {case: k for k, case in enumerate(self._summary_order())}
        return dict(sorted(found.items(), key=lambda item: (order.get(item[0], len(order)), item[0])))

    def _summary_order(self) -> list[str]:
        path = self.directory / "summary.csv"
        try:
            with open(path, newline="") as fh:
                return [row.get("case", "") for row in csv.DictReader(fh)]
        except (OSError, csv.Error, UnicodeDecodeError):
            return []

    def __getitem__(self, case_id: str) -> CaseResults:
        dirs = self._case_dirs()
        if case_id not in dirs:
            raise KeyError(f"no case {case_id!r} in {self.directory}{did_you_mean(case_id, list(dirs))}")
        return CaseResults(dirs[case_id])

    def __iter__(self) -> Iterator[str]:
        return iter(self._case_dirs())

    def __len__(self) -> int:
        return len(self._case_dirs())

    def variant(self, name: str) -> list[CaseResults]:
        return [CaseResults(d) for d in self._case_dirs().values() if CaseResults(d).variant == name]

    def _select(self, cases: Iterable[str] | None) -> list[CaseResults]:
        if cases is None:
            return list(self.values())
        if hasattr(cases, "columns") and "case" in cases.columns:  # rows of the summary
            cases = cases["case"]
        return [self[str(c)] for c in cases]

    def to_xarray(self, cases: Iterable[str] | None = None) -> Any:
        """The snapshots of ``cases`` (ids, or rows of :attr:`summary`; default: all) as one
        xarray Dataset with dimensions ``case``, ``time``, ``particle`` and ``dim``.

        ``time`` holds 0 and the output times of the cases; a case that did not reach a
        time has NaN there (the last good state of a stopped case is in its own
        :meth:`CaseResults.to_xarray`). The variables are the stored point arrays, as in
        :meth:`CaseResults.to_xarray`; one that some cases do not store is NaN for those.

        Coordinates along ``case``: ``variant``, ``status`` and every leaf of the cases'
        sweeps by its dotted path (``scheme.h_factor``, ``scene.layout.dx``,
        ``scene.layout.seed``), with ``attrs`` ``description``, ``seed`` (1 for a seed, 0 for
        an axis) and, where the parameter declares one, ``units``. A case that does not
        sweep a leaf has NaN there (numbers) or ``""`` (text). The cases must have the same
        particle count; :meth:`datasets` gives one Dataset per case otherwise.
        """
        import xarray as xr  # here: xarray takes half a second to import and only these views need it

        chosen = self._select(cases)
        if not chosen:
            raise SphkitError(f"{self.directory}: no cases to put in a Dataset")
        snaps = {c.id: c.snapshots() for c in chosen}
        counts = {c.id: snaps[c.id][0].n for c in chosen if snaps[c.id]}
        if len(set(counts.values())) > 1:
            by_n: dict[int, list[str]] = {}
            for case_id, n in counts.items():
                by_n.setdefault(n, []).append(case_id)
            listing = "; ".join(f"{n} particles: {len(ids)} case(s), e.g. {ids[0]}" for n, ids in sorted(by_n.items()))
            raise SphkitError(
                f"the cases have different particle counts ({listing}); select cases of one count, "
                "e.g. results.to_xarray(summary[summary.particles == N]), or use results.datasets()"
            )
        times: set[float] = {0.0}
        for c in chosen:
            times |= {_time_key(t) for t in c.config.get("run", {}).get("output_times", [])}
        grid = sorted(times)
        kept = [c for c in chosen if snaps[c.id]]
        if not kept:
            statuses = ", ".join(sorted({c.status for c in chosen}))
            raise SphkitError(f"{self.directory}: none of the {len(chosen)} case(s) has snapshots (status: {statuses})")
        variables = _variables(s for c in kept for s in snaps[c.id])
        parts = [_snapshot_dataset(snaps[c.id], grid, variables) for c in kept]
        # every part has every variable; attrs that differ between the parts (units of a
        # mass in cases of different dimensions) are dropped rather than taken from one
        ds = xr.concat(parts, dim="case", data_vars="all", coords="minimal", compat="equals", join="outer", combine_attrs="drop_conflicts")
        swept = {name: ("case", values, attrs) for name, (values, attrs) in _sweep_coordinates([c.status_record for c in kept]).items()}
        return ds.assign_coords(
            case=[c.id for c in kept], variant=("case", [c.variant for c in kept]), status=("case", [c.status for c in kept]), **swept
        )

    def datasets(self, cases: Iterable[str] | None = None) -> list[Any]:
        """One xarray Dataset per case (:meth:`CaseResults.to_xarray`), for cases of different
        particle counts; each has ``case``, ``variant`` and ``status`` in its ``attrs``."""
        return [c.to_xarray() for c in self._select(cases)]

    def __repr__(self) -> str:
        return f"StudyResults({str(self.directory)!r}, {len(self)} cases)"


# -- loading and running ------------------------------------------------------------------------------


def _registry(registry: Any, plugins: Sequence[str]) -> Any:
    if registry is not None:
        return registry
    return build_registry(plugins=import_plugin_modules(plugins))


def load_study(path: str | Path, *, registry: Any = None, plugins: Sequence[str] = ()) -> Any:
    """Read and validate a study file (every problem at once, as a :class:`~sphkit.contract.errors.ConfigError`).

    ``registry`` defaults to the installed plugins plus the importable modules
    ``plugins``; give :func:`run_study` the same ``plugins``.
    """
    return _load(path, _registry(registry, plugins))


def _study_and_registry(study: Any, registry: Any, plugins: Sequence[str]) -> tuple[Any, Any, tuple[str, ...]]:
    reg = _registry(registry, plugins)
    if isinstance(study, str | Path):
        study = load_study(study, registry=reg)
    return study, reg, tuple(plugins)


def run_study(
    study: Any,
    output: str | Path | None = None,
    *,
    workers: int | None = None,
    executor: str = "local",
    address: str | None = None,
    only: Sequence[str] | None = None,
    rerun_failed: bool = False,
    replace: bool = False,
    progress: bool = False,
    report: bool = True,
    registry: Any = None,
    plugins: Sequence[str] = (),
) -> StudyResults:
    """Run a study (a path or a loaded study) and return its results.

    Cases already complete in ``output`` are skipped (resume); cases recorded for another
    configuration are run again only with ``replace`` (else
    :class:`~sphkit.run.scheduler.ChangedResults` names them). ``workers`` and
    ``executor``/``address`` are as on the command line (``--workers``,
    ``--executor dask --address tcp://...``). An interrupt (the notebook's stop
    button) aborts the running cases; those finished stay recorded.
    """
    study, reg, plugins = _study_and_registry(study, registry, plugins)
    spec: dict[str, Any] = {"name": executor}
    if workers is not None:
        spec["workers"] = workers
    if address is not None:
        spec["address"] = address
    ex = instantiate(reg, "executor", spec)
    root = Path(output) if output is not None else Path(study.outputs.dir)
    quiet = StudyProgress(0, echo=lambda _text: None, live=False)
    run = _run(
        study,
        reg,
        root,
        only=only,
        executor=ex,
        rerun_failed=rerun_failed,
        replace=replace,
        plugins=plugins,
        progress=None if progress else quiet,
        echo=print if progress else (lambda _text: None),
    )
    if report and run.results:
        report_of = study.report
        write_report(root, reg, title=report_of.title, claim=report_of.claim, reference_points=report_of.reference_points)
    return StudyResults(root, run)


def run_case(
    study: Any,
    case_id: str,
    output: str | Path | None = None,
    *,
    registry: Any = None,
    plugins: Sequence[str] = (),
) -> CaseResults:
    """Run one case of a study in this process (always, even if it was run before) and return its results."""
    study, reg, _ = _study_and_registry(study, registry, plugins)
    case = study.case(case_id)
    root = Path(output) if output is not None else Path(study.outputs.dir)
    directory = case_directory(root, case.id)
    _run_case(case, reg, directory, study.outputs.snapshots, executor="python api, in this process")
    return CaseResults(directory)


def open_results(directory: str | Path) -> StudyResults:
    """The stored results of a study (runs nothing)."""
    root = Path(directory)
    if not root.is_dir():
        raise SphkitError(f"{root}: no such results directory")
    return StudyResults(root)
