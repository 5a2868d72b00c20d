"""The output root of a study: where it may be, whose it is, who is using it.

* **Where.** A root taken from the study file (``outputs.dir``) is a relative
  path that must not pass through a symbolic link: a link would put every file
  outside the working directory, which only the command line (``--output``) may
  ask for.
* **Whose.** sphkit writes a marker file, ``.sphkit-study``, into every root it
  uses, and refuses a directory without one that holds files it did not write
  (``outputs.dir: .`` in a project directory), so nothing of the user's is
  overwritten. A directory that holds only sphkit's files (written before the
  marker existed) is adopted.
* **Who.** A run holds an exclusive lock on ``.sphkit-lock`` for as long as it
  runs, and so do its worker processes (they inherit the lock file); a second run
  on the same root is refused at once, naming the first, until the last of them is
  gone. The lock is the operating system's (``flock``), so a killed run leaves no
  stale lock behind.
"""

from __future__ import annotations

import datetime as _dt
import fcntl
import json
import os
import socket
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from sphkit.contract.errors import SphkitError, printable
from sphkit.contract.output import OutputError, atomic_write_text
from sphkit.run.casedir import STATUS_FILE, SUMMARY_FILE

__all__ = ["LOCK_FILE", "MARKER_FILE", "RootBusy", "RootLock", "check_study_path", "is_study_root", "study_root"]

MARKER_FILE = ".sphkit-study"
LOCK_FILE = ".sphkit-lock"
#: What a study run or its report writes at the top of its root, besides the case directories.
_OWN_FILES = frozenset({MARKER_FILE, LOCK_FILE, SUMMARY_FILE, "report.md", "figures"})


class RootBusy(SphkitError):
    """Another run holds the output root's lock."""


def check_study_path(root: Path, key: str = "outputs.dir") -> None:
    """Refuse ``root`` (relative, from a study file) if it is or passes through a symbolic link."""
    path = Path(root)
    current = Path()
    for part in path.parts:
        current = current / part
        try:
            link = current.is_symlink()
        except OSError as exc:
            raise OutputError(f"{key} '{root}' cannot be used: {exc.strerror or exc}", exc.errno) from None
        if link:
            raise SphkitError(
                f"{key} '{root}' passes through the symbolic link '{current}' -> '{os.readlink(current)}', "
                "so the results would be written outside the working directory; name the real directory "
                "with --output if that is where they belong"
            )


def _foreign_entries(root: Path) -> list[str]:
    """Entries of ``root`` that sphkit did not write."""
    foreign = []
    for entry in sorted(root.iterdir()):
        if entry.name in _OWN_FILES or _left_by_a_write(entry.name):
            continue
        if entry.is_dir() and not entry.is_symlink() and _is_case_directory(entry):
            continue
        foreign.append(entry.name + ("/" if entry.is_dir() else ""))
    return foreign


def _left_by_a_write(name: str) -> bool:
    """A temporary file of an atomic write of sphkit's that a kill interrupted."""
    return name.endswith(".tmp") and any(name.startswith(f".{own}.") for own in _OWN_FILES)


def _is_case_directory(directory: Path) -> bool:
    return (directory / "config.yaml").is_file() or (directory / STATUS_FILE).is_file() or not any(directory.iterdir())


def is_study_root(root: Path) -> bool:
    """Whether ``root`` is a directory a study run wrote (it has the marker, or case results)."""
    root = Path(root)
    if (root / MARKER_FILE).is_file():
        return True
    return root.is_dir() and any(root.glob(f"*/{STATUS_FILE}"))


def _claim(root: Path, study: str) -> None:
    """Make ``root`` a study root, or refuse if it holds files of someone else's."""
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create the output directory {root}: {exc.strerror or exc}", exc.errno) from None
    if not root.is_dir():
        raise OutputError(f"the output directory {root} is a file, not a directory")
    if (root / MARKER_FILE).is_file():
        return
    try:
        foreign = _foreign_entries(root)
    except OSError as exc:
        raise OutputError(f"cannot read the output directory {root}: {exc.strerror or exc}", exc.errno) from None
    if foreign:
        shown = ", ".join(foreign[:5]) + (f" and {len(foreign) - 5} more" if len(foreign) > 5 else "")
        raise SphkitError(
            f"the output directory {root} holds files sphkit did not write ({shown}); it will not write "
            "among them. Choose an empty or new directory (outputs.dir in the study, or --output)"
        )
    created = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    atomic_write_text(root / MARKER_FILE, json.dumps({"sphkit_study": study, "created_utc": created}) + "\n")


@dataclass(frozen=True)
class RootLock:
    """The lock on a study root, held while a run is inside :func:`study_root`.

    ``fd`` is the open lock file: a process that inherits it (a worker of the run, see
    :meth:`~sphkit.run.executors.ExecutorSession.hold_root_lock`) holds the lock too, so
    the root stays locked until the last of them is gone, even if the run itself was
    killed first.
    """

    path: Path
    fd: int


@contextmanager
def study_root(root: Path, study: str) -> Iterator[RootLock]:
    """Claim ``root`` for the study called ``study`` and hold its lock while inside.

    Raises
    ------
    SphkitError
        If ``root`` holds files sphkit did not write.
    RootBusy
        If another run (or a worker left of one) holds the lock.
    OutputError
        If the directory or its marker cannot be written.
    """
    root = Path(root)
    _claim(root, study)
    lock_path = root / LOCK_FILE
    try:
        fd = os.open(lock_path, os.O_RDWR | os.O_CREAT, 0o666)
    except OSError as exc:
        raise OutputError(f"cannot create the lock file {lock_path}: {exc.strerror or exc}", exc.errno) from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 512, 0).decode("utf-8", "replace").strip() or "another process"
            raise RootBusy(
                f"another sphkit run ({printable(holder)}) is using the output directory {root}, or worker "
                "processes of one are still finishing; wait for it to end, or choose another directory with --output"
            ) from None
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"pid {os.getpid()} on {socket.gethostname()}".encode(), 0)
        except OSError as exc:
            raise OutputError(f"cannot write the lock file {lock_path}: {exc.strerror or exc}", exc.errno) from None
        yield RootLock(root, fd)
    finally:
        os.close(fd)  # releases the lock, unless a worker process still holds it
