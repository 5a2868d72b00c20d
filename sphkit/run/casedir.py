"""The case-directory format: what a case writes, and what counts as done.

Each case gets its own directory under the study's output root::

    <root>/<case id>/config.yaml       the fully resolved configuration
                     series.csv        metrics against time
                     metrics.json      metrics at every output time
                     snapshots/        particles at t = 0 and every output time (.vtu + case.pvd)
                     log.txt           what happened, step counts, timings
                     provenance.json   versions, configuration hash, seeds, machine, timings
                     status.json       written last: completed / unstable / stopped / failed

**Done.** A case counts as done when its ``status.json`` is readable, records
the SHA-256 of the case's resolved configuration
(:func:`sphkit.run.provenance.config_hash`) equal to the current one, and every
file it lists under ``files`` is present with the size recorded there (a
missing, truncated or replaced result file makes the case run again). Every
file is written atomically and the status file last, so a run killed at any
moment leaves nothing that counts as done.
"""

from __future__ import annotations

import re
import shutil
import warnings
import zipfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sphkit.contract.errors import SphkitError, printable
from sphkit.contract.output import OutputError, atomic_write_bytes, read_json, write_csv, write_json
from sphkit.run.provenance import config_changes, config_hash
from sphkit.study import Case, read_yaml
from sphkit.study.axes import sweep_leaves
from sphkit.study.diagnostics import show

__all__ = [
    "CHECKPOINT_FILE",
    "PROVENANCE_FILE",
    "STATUS_FILE",
    "CaseResult",
    "ResultWarning",
    "case_directory",
    "case_state",
    "collect_results",
    "pack_case_files",
    "prepare_case_directory",
    "readable_checkpoint",
    "resume_point",
    "stored_changes",
    "unpack_case_files",
    "write_status",
    "write_summary",
]

STATUS_FILE = "status.json"
CHECKPOINT_FILE = "checkpoint.npz"
PROVENANCE_FILE = "provenance.json"
SUMMARY_FILE = "summary.csv"
#: Summary columns that measure time; they differ between two runs of the same study.
#: ``wall_time_s`` is the stepping alone (the cost: the same for a first run and a re-run),
#: ``startup_s`` the assembly and first evaluation (compiling or loading what it needs), and
#: ``compile_s`` the compilation (or loading of compiled code) met later, during the stepping.
TIMING_COLUMNS = ("wall_time_s", "startup_s", "compile_s", "particle_steps_per_s")
#: Files a case writes that are not results (never listed in its status).
_NOT_RESULTS = (STATUS_FILE, CHECKPOINT_FILE)


class ResultWarning(UserWarning):
    """A stored result that cannot be read (it is left out of what is read back)."""


@dataclass
class CaseResult:
    """What a finished (or failed) case reports to the study."""

    case_id: str
    variant: str
    status: str
    reason: str
    directory: Path
    n_particles: int = 0
    h: float = 0.0
    steps: int = 0
    evaluations: int = 0
    #: Seconds of stepping, compilation excluded (:attr:`sphkit.engine.simulation.RunOutcome.wall_time`).
    wall_time: float = 0.0
    #: Seconds of assembly, compilation and the first evaluation, before the stepping.
    startup_time: float = 0.0
    #: Seconds of compilation (or loading compiled code) during the stepping, not in :attr:`wall_time`.
    compile_time: float = 0.0
    t_reached: float = 0.0
    sweep: dict[str, Any] = field(default_factory=dict)
    #: Per leaf of :attr:`sweep`: whether it is a seed, its unit (:func:`sphkit.study.axes.sweep_axes`);
    #: empty for results written before it was recorded (a leaf named ``seed`` is then a seed).
    axes: dict[str, dict[str, Any]] = field(default_factory=dict)
    outputs: dict[str, dict[str, float]] = field(default_factory=dict)
    #: Whole-run numbers from the metrics' ``summarise`` (e.g. an error over data points).
    summary: dict[str, float] = field(default_factory=dict)
    #: SHA-256 of the resolved configuration the result belongs to.
    config_sha256: str = ""

    def summary_row(self) -> dict[str, Any]:
        row: dict[str, Any] = {
            "case": self.case_id,
            "variant": self.variant,
            "status": self.status,
            "reason": self.reason,
            "particles": self.n_particles,
            "h": self.h,
            "steps": self.steps,
            "evaluations": self.evaluations,
            "wall_time_s": round(self.wall_time, 4),
            "startup_s": round(self.startup_time, 4),
            "compile_s": round(self.compile_time, 4),
            "particle_steps_per_s": (self.n_particles * self.steps / self.wall_time) if self.wall_time > 0 else 0.0,
            "t_reached": self.t_reached,
        }
        for k, v in self.sweep.items():
            row[f"sweep:{k}"] = v if not isinstance(v, dict | list) else repr(v)
            if isinstance(v, dict):  # a swept mapping: each of its keys a column of its own too
                for leaf, value in sweep_leaves({k: v}).items():
                    row[f"sweep:{leaf}"] = value if not isinstance(value, dict | list) else repr(value)
        for t, metrics in self.outputs.items():
            for k, v in metrics.items():
                if k in ("t", "step", "dt", "criterion"):
                    continue
                row[f"{k}@{t}"] = v
        for k, v in self.summary.items():
            row[k] = v
        return row


# -- the directory ---------------------------------------------------------------------------

_SAFE_ID = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")


#: The longest case id: a directory name (255 bytes on the usual file systems), with room to spare.
MAX_ID_LENGTH = 200


def case_directory(root: Path, case_id: str) -> Path:
    """``root/case_id``, refused if it would not be a directory directly inside ``root``
    (a case id with a separator or ``..``, too long for a file name, or a symbolic link
    pointing elsewhere)."""
    if not _SAFE_ID.fullmatch(case_id) or case_id in (".", "..") or len(case_id) > MAX_ID_LENGTH:
        raise SphkitError(f"the case id {printable(repr(case_id))} cannot name a directory inside {root}")
    directory = Path(root) / case_id
    try:
        outside = directory.is_symlink() or directory.resolve().parent != Path(root).resolve()
    except OSError as exc:
        raise OutputError(f"cannot look at the case directory {directory}: {exc.strerror or exc}", exc.errno) from None
    if outside:
        raise SphkitError(f"the case directory {directory} leads outside the output root {root} (a symbolic link?)")
    return directory


def prepare_case_directory(directory: Path) -> None:
    """Empty ``directory`` for a fresh run of its case, the status file first
    (so that an interrupted clean-up never leaves a case that counts as done)."""
    directory = Path(directory)
    try:
        directory.mkdir(parents=True, exist_ok=True)
        (directory / STATUS_FILE).unlink(missing_ok=True)
        for child in directory.iterdir():
            if child.is_dir() and not child.is_symlink():
                shutil.rmtree(child)
            else:
                child.unlink()
    except OSError as exc:
        raise OutputError(f"cannot prepare the case directory {directory}: {exc.strerror or exc}", exc.errno) from None


def result_files(directory: Path) -> dict[str, int]:
    """Every result file under ``directory`` by relative POSIX path, with its size in bytes."""
    directory = Path(directory)
    return {
        p.relative_to(directory).as_posix(): p.stat().st_size
        for p in sorted(directory.rglob("*"))
        if p.is_file() and not p.name.endswith(".tmp") and p.name not in _NOT_RESULTS
    }


# -- the status ------------------------------------------------------------------------------


def _status_record(result: CaseResult, files: Mapping[str, int]) -> dict[str, Any]:
    return {
        "case": result.case_id,
        "variant": result.variant,
        "status": result.status,
        "reason": result.reason,
        "particles": result.n_particles,
        "h": result.h,
        "steps": result.steps,
        "evaluations": result.evaluations,
        "wall_time": result.wall_time,
        "startup_time": result.startup_time,
        "compile_time": result.compile_time,
        "t_reached": result.t_reached,
        "sweep": result.sweep,
        "axes": result.axes,
        "config_sha256": result.config_sha256,
        "files": dict(files),
    }


def write_status(result: CaseResult) -> None:
    """Write ``status.json`` for ``result``, listing every result file already in its directory."""
    try:
        files = result_files(result.directory)
    except OSError as exc:
        raise OutputError(f"cannot list the results in {result.directory}: {exc.strerror or exc}", exc.errno) from None
    write_json(result.directory / STATUS_FILE, _status_record(result, files))


def _result_from_status(st: dict[str, Any], directory: Path) -> CaseResult:
    res = CaseResult(
        st["case"],
        st["variant"],
        st["status"],
        st.get("reason", ""),
        directory,
        n_particles=st.get("particles", 0),
        h=st.get("h", 0.0),
        steps=st.get("steps", 0),
        evaluations=st.get("evaluations", 0),
        wall_time=st.get("wall_time", 0.0),
        startup_time=st.get("startup_time", 0.0),
        compile_time=st.get("compile_time", 0.0),  # absent from results written before it was recorded
        t_reached=st.get("t_reached", 0.0),
        sweep=st.get("sweep", {}),
        axes=st.get("axes", {}),
        config_sha256=st.get("config_sha256", ""),
    )
    metrics_file = directory / "metrics.json"
    if "metrics.json" in st.get("files", {}) or metrics_file.exists():
        stored = read_json(metrics_file)
        outputs = stored.get("outputs", {})
        res.outputs = {k: v for k, v in outputs.items() if k != "0"}
        res.summary = dict(stored.get("summary", {}))
    return res


def missing_files(status: Mapping[str, Any], directory: Path) -> list[str]:
    """The result files ``status`` lists that are absent from ``directory`` or have another size.

    A status written before sphkit listed its files needs at least the
    configuration, and for a case that ran, its series and metrics.
    """
    listed = status.get("files")
    if not isinstance(listed, Mapping):
        needed = ["config.yaml"] if status.get("status") == "failed" else ["config.yaml", "series.csv", "metrics.json"]
        return [name for name in needed if not (directory / name).is_file()]
    out = []
    for name, size in listed.items():
        path = directory / name
        try:
            if not path.is_file() or path.is_symlink() or path.stat().st_size != size:
                out.append(name)
        except OSError:
            out.append(name)
    return out


def case_state(case: Case, directory: Path) -> tuple[str, CaseResult | None, str]:
    """The stored state of ``case`` in ``directory``: ``(state, result, why)``.

    ``state`` is ``new`` (never run), ``incomplete`` (no usable status: a run was
    killed, or a result file is missing, truncated or unreadable; ``why`` says
    which), ``changed`` (recorded for another configuration; ``why`` names the keys
    that differ, see :func:`stored_changes`), ``complete`` or ``failed`` (recorded
    for this configuration, with ``result``).
    """
    directory = Path(directory)
    status_file = directory / STATUS_FILE
    if not status_file.is_file():
        return ("incomplete" if directory.is_dir() and any(directory.iterdir()) else "new"), None, ""
    try:
        status = read_json(status_file)
        stored = status.get("config_sha256")
    except (OSError, ValueError, AttributeError) as exc:
        return "incomplete", None, f"its status.json cannot be read ({_short(exc)})"
    config = case.to_dict()
    if status.get("case") != case.id:
        return "changed", None, f"it holds the results of the case {printable(repr(status.get('case')))}"
    if stored != config_hash(config):
        changes = stored_changes(directory, config)
        if changes == "":  # the same configuration, recorded without (or with another form of) its hash
            return "incomplete", None, "its status.json records no hash of this configuration"
        return "changed", None, changes or "its configuration cannot be read back (config.yaml)"
    missing = missing_files(status, directory)
    if missing:
        return "incomplete", None, f"result file(s) missing or changed: {', '.join(missing)}"
    try:
        res = _result_from_status(status, directory)
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        return "incomplete", None, f"its results cannot be read ({_short(exc)})"
    return ("complete" if res.status == "completed" else "failed"), res, ""


def stored_changes(directory: Path, config: Mapping[str, Any], limit: int = 4) -> str | None:
    """How the configuration stored in ``directory/config.yaml`` differs from ``config``, in
    words (``scheme.viscosity.alpha 0.01 -> 0.05``, at most ``limit`` keys); ``""`` when
    they are the same, ``None`` when the stored one cannot be read."""
    try:
        stored = read_yaml(Path(directory) / "config.yaml")
    except (SphkitError, OSError):
        return None
    changes = config_changes(stored, dict(config))
    words = [f"{path} {show(old, 30)} -> {show(new, 30)}" for path, old, new in changes[:limit]]
    if len(changes) > limit:
        words.append(f"and {len(changes) - limit} more")
    return ", ".join(words)


def resume_point(directory: Path, config: Mapping[str, Any]) -> tuple[bool, str]:
    """Whether an interrupted case in ``directory`` can continue from its checkpoint with
    ``config``, and if it cannot, why (``""``: it has no checkpoint). One answer for the
    scheduler, which says it, and for :func:`~sphkit.run.case.run_case`, which acts on it."""
    checkpoint = Path(directory) / CHECKPOINT_FILE
    if not checkpoint.is_file():
        return False, ""
    changes = stored_changes(directory, config)
    if changes is None:
        return False, f"{CHECKPOINT_FILE} belongs to a configuration that cannot be read back (config.yaml)"
    if changes:
        return False, f"{CHECKPOINT_FILE} was written for another configuration ({changes})"
    if not readable_checkpoint(checkpoint):
        return False, f"{CHECKPOINT_FILE} cannot be read (truncated or damaged)"
    return True, ""


def readable_checkpoint(path: Path) -> bool:
    """Whether ``path`` is a whole ``.npz`` file (every member present, every checksum right)."""
    try:
        with zipfile.ZipFile(path) as archive:
            return archive.testzip() is None
    except (OSError, zipfile.BadZipFile, EOFError, ValueError):
        return False


def _short(exc: BaseException) -> str:
    text = f"{type(exc).__name__}: {exc}"
    return text if len(text) <= 120 else text[:117] + "..."


def collect_results(root: Path) -> list[CaseResult]:
    """Read back every case directory of a study that has a status file.

    A directory whose status or results cannot be read is left out with a
    :class:`ResultWarning` naming it (a directory without a status is not a
    finished case and is left out silently).
    """
    out = []
    for status_file in sorted(Path(root).glob(f"*/{STATUS_FILE}")):
        directory = status_file.parent
        try:
            status = read_json(status_file)
            missing = missing_files(status, directory)
            if missing:
                raise ValueError(f"result file(s) missing or changed: {', '.join(missing)}")
            out.append(_result_from_status(status, directory))
        except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
            warnings.warn(f"{directory}: left out, its results cannot be read ({_short(exc)})", ResultWarning, stacklevel=2)
    return out


def write_summary(root: Path, rows: list[dict[str, Any]]) -> None:
    write_csv(Path(root) / SUMMARY_FILE, rows)


# -- shipping a case directory ------------------------------------------------------------------


def pack_case_files(directory: Path) -> dict[str, bytes]:
    """Every file under ``directory``, by relative POSIX path (to ship results from a remote worker)."""
    directory = Path(directory)
    return {
        p.relative_to(directory).as_posix(): p.read_bytes()
        for p in sorted(directory.rglob("*"))
        if p.is_file() and not p.name.endswith(".tmp")
    }


def unpack_case_files(directory: Path, files: Mapping[str, bytes]) -> None:
    """Write files packed by :func:`pack_case_files` into ``directory``, each atomically,
    the status file last (so the case counts as done only once everything is there)."""
    directory = Path(directory)
    prepare_case_directory(directory)
    root = directory.resolve()
    order: Sequence[str] = sorted(files, key=lambda r: r == STATUS_FILE)
    for rel in order:
        target = (directory / rel).resolve()
        if root != target and root not in target.parents:
            raise SphkitError(f"a worker returned the file {rel!r}, which is outside the case directory {directory}")
        atomic_write_bytes(directory / rel, files[rel])
