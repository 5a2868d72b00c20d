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
    results.to_xarray()                             # case x time x particle, as an xarray Dataset

Everything here is a thin layer over :mod:`sphkit.study`, :mod:`sphkit.run`
and the files a run writes; see ``docs/python_api.md``.
"""

from __future__ import annotations

import csv
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from sphkit.contract.errors import SphkitError
from sphkit.contract.output import read_json, read_mesh, read_table, read_vtu
from sphkit.contract.registry import build_registry, import_plugin_modules
from sphkit.results.report import write_report
from sphkit.run.case import run_case as _run_case
from sphkit.run.casedir import PROVENANCE_FILE, STATUS_FILE, case_directory
from sphkit.run.progress import StudyProgress
from sphkit.run.scheduler import run_study as _run
from sphkit.study import instantiate, read_yaml
from sphkit.study import load_study as _load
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
    positions in the case's dimension; ``data`` holds the point arrays
    (``velocity [n, 3]``, ``density``, ``pressure``, ``mass``, ``id``), also
    reachable as ``snapshot["density"]``.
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


#: The point arrays of a snapshot that become variables of an xarray Dataset (vectors get a
#: ``dim`` axis); ``id`` is the ``particle`` coordinate.
_DATASET_VARIABLES = {"points": "x", "velocity": "v", "density": "density", "pressure": "pressure", "mass": "mass"}


def _snapshot_dataset(snaps: Sequence[Snapshot], times: Sequence[float] | None = None) -> Any:
    """The snapshots of one case as an xarray Dataset ``(time, particle[, dim])``; with
    ``times``, on those times (NaN where the case has no snapshot)."""
    import xarray as xr  # here: xarray takes half a second to import and only these views need it

    dim = snaps[0].dim if snaps else 2
    n = snaps[0].n if snaps else 0
    times = [s.t for s in snaps] if times is None else list(times)
    by_time = {_time_key(s.t): s for s in snaps}
    arrays: dict[str, Any] = {}
    for source, name in _DATASET_VARIABLES.items():
        vector = source in ("points", "velocity")
        shape = (len(times), n, dim) if vector else (len(times), n)
        values = np.full(shape, np.nan)
        for k, t in enumerate(times):
            snap = by_time.get(_time_key(t))
            if snap is None:
                continue
            arr = snap.points if source == "points" else snap.data.get(source)
            if arr is not None:
                values[k] = arr[:, :dim] if vector else arr
        dims = ("time", "particle", "dim") if vector else ("time", "particle")
        arrays[name] = (dims, values)
    coords = {"time": np.asarray(times, dtype=np.float64), "particle": np.arange(n), "dim": list("xyz"[:dim])}
    return xr.Dataset(arrays, coords=coords)


def _time_key(t: float) -> float:
    return round(float(t), 12)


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
        ``particle`` and ``dim``: ``x`` and ``v`` ``(time, particle, dim)``, ``density``,
        ``pressure`` and ``mass`` ``(time, particle)``."""
        ds = _snapshot_dataset(self.snapshots())
        return ds.assign_attrs(case=self.id, variant=self.variant, status=self.status)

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
        :meth:`CaseResults.to_xarray`). ``variant`` and ``status`` are coordinates along
        ``case``. The cases must have the same particle count; :meth:`datasets` gives one
        Dataset per case otherwise.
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
        parts = [_snapshot_dataset(snaps[c.id], grid) for c in chosen if snaps[c.id]]
        kept = [c for c in chosen if snaps[c.id]]
        ds = xr.concat(parts, dim="case")
        return ds.assign_coords(
            case=[c.id for c in kept], variant=("case", [c.variant for c in kept]), status=("case", [c.status for c in kept])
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
