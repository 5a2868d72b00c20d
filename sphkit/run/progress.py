"""Progress of a study run: one bar for the study, one per running case.

On a terminal the bars are redrawn in place (at most ten times a second) below
the lines already printed::

    [3/24] standard-cfl0.2-9db0b4e4: completed — 317 particles, 30 steps, 0.80 s
    study  ███████░░░░░░░░░░░░░░░░░  3/24 done · 2 running · 0 failed · ETA 0:41
      corrected-cfl0.2-0900eec9  ██████░░░░░░  t = 2.6e-04 / 5e-04 s  14 steps · 52 steps/s · last 0.1 s ago
      corrected-cfl0.3-3cd47c9d  ██░░░░░░░░░░  t = 1.1e-04 / 5e-04 s  4 steps · 0 steps/s · NO STEP FOR 0:42

Each running case shows its heartbeat: steps per second (over the last few
seconds) and the time since its last step, so a stuck case is visible.
Elsewhere (a pipe, a log file, CI) there are no bars: one line per finished
case, through ``echo``, and every ``heartbeat`` seconds one line per running
case with the same numbers.
"""

from __future__ import annotations

import shutil
import sys
import threading
import time
from collections.abc import Callable
from typing import Any, TextIO

__all__ = ["StudyProgress", "bar", "format_duration"]

#: A case without a step for this many seconds is shown as stalled.
STALL_AFTER = 10.0
#: Steps per second are measured over about this many seconds.
RATE_WINDOW = 5.0


def bar(fraction: float, width: int) -> str:
    """A bar of ``width`` characters filled to ``fraction``."""
    fraction = min(1.0, max(0.0, fraction))
    full = int(round(fraction * width))
    return "█" * full + "░" * (width - full)


def format_duration(seconds: float) -> str:
    """``1:05:09``, ``4:09`` or ``0:09``."""
    seconds = max(0, int(round(seconds)))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


def result_line(result: Any) -> str:
    """One line about a finished case."""
    rate = result.n_particles * result.steps / result.wall_time if result.wall_time > 0 else 0.0
    return (
        f"{result.case_id}: {result.status}"
        + (f" ({result.reason})" if result.reason else "")
        + f" — {result.n_particles} particles, {result.steps} steps, {result.wall_time:.2f} s"
        + (f", {rate:.3g} particle-steps/s" if rate else "")
    )


class StudyProgress:
    """Shows how a study run is going.

    Parameters
    ----------
    total
        Cases to run in this call (skipped ones not included).
    echo
        Where the lines go when the bars are not live.
    stream
        Where live bars are drawn (default ``sys.stderr``).
    live
        Draw bars; default: when ``stream`` is a terminal.
    heartbeat
        Seconds between two heartbeat lines of the running cases when not live
        (``None``: none).
    """

    def __init__(
        self,
        total: int,
        *,
        echo: Callable[[str], None] = print,
        stream: TextIO | None = None,
        live: bool | None = None,
        refresh: float = 0.1,
        heartbeat: float | None = 60.0,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.total = total
        self.echo = echo
        self.stream = stream if stream is not None else sys.stderr
        self.live = bool(getattr(self.stream, "isatty", lambda: False)()) if live is None else live
        self.refresh = refresh
        self.heartbeat = heartbeat
        self.clock = clock
        self.done = 0
        self.failed = 0
        self.running: dict[str, _Running] = {}
        self._start = clock()
        self._last_heartbeat = self._start
        self._drawn = 0
        self._last_draw = 0.0
        self._lock = threading.Lock()

    # -- events ----------------------------------------------------------------------

    def case_started(self, case_id: str, t_end: float) -> None:
        with self._lock:
            self.running[case_id] = _Running(t_end, self.clock())
            self._draw()

    def case_progress(self, case_id: str, t: float, steps: int) -> None:
        with self._lock:
            entry = self.running.get(case_id)
            if entry is not None:
                entry.advance(t, int(steps), self.clock())
            self._draw()

    def tick(self) -> None:
        """Called often by the scheduler: redraws the clocks of the bars, or
        prints the heartbeat lines when they are due (not live)."""
        with self._lock:
            if self.live:
                self._draw()
                return
            now = self.clock()
            if self.heartbeat is None or not self.running or now - self._last_heartbeat < self.heartbeat:
                return
            self._last_heartbeat = now
            for case_id, entry in self.running.items():
                self.echo(f"running {case_id}: t = {entry.t:.3e} / {entry.t_end:.3g} s, {entry.pulse(now)}")

    def case_finished(self, result: Any) -> None:
        with self._lock:
            self.running.pop(result.case_id, None)
            self.done += 1
            if result.status != "completed":
                self.failed += 1
            self._print(f"[{self.done}/{self.total}] {result_line(result)}")

    def case_lost(self, case_id: str, reason: str) -> None:
        with self._lock:
            self.running.pop(case_id, None)
            self._print(f"{case_id}: lost: {reason}")

    def message(self, text: str) -> None:
        with self._lock:
            self._print(text)

    def close(self) -> None:
        with self._lock:
            self._erase()
            self.running.clear()

    # -- drawing -----------------------------------------------------------------------

    def eta(self) -> float | None:
        """Seconds left, from the mean time per finished case so far."""
        if self.done == 0:
            return None
        elapsed = self.clock() - self._start
        return elapsed / self.done * max(0, self.total - self.done)

    def lines(self, width: int = 100) -> list[str]:
        eta = self.eta()
        head = (
            f"{self.done}/{self.total} done · {len(self.running)} running · {self.failed} failed · "
            f"ETA {format_duration(eta) if eta is not None else '--'}"
        )
        out = [f"study  {bar(self.done / self.total if self.total else 1.0, 24)}  {head}"]
        name_width = min(40, max((len(c) for c in self.running), default=0))
        now = self.clock()
        for case_id, entry in self.running.items():
            name = case_id if len(case_id) <= name_width else case_id[: name_width - 1] + "…"
            fraction = entry.t / entry.t_end if entry.t_end > 0 else 0.0
            out.append(
                f"  {name.ljust(name_width)}  {bar(fraction, 12)}  t = {entry.t:.2e} / {entry.t_end:.3g} s  {entry.pulse(now)}"
            )
        return [line[:width] for line in out]

    def _print(self, text: str) -> None:
        if not self.live:
            self.echo(text)
            return
        self._erase()
        self.stream.write(text + "\n")
        self._draw(force=True)

    def _erase(self) -> None:
        if self.live and self._drawn:
            self.stream.write(f"\x1b[{self._drawn}F\x1b[J")
            self.stream.flush()
            self._drawn = 0

    def _draw(self, force: bool = False) -> None:
        if not self.live:
            return
        now = self.clock()
        if not force and now - self._last_draw < self.refresh:
            return
        self._last_draw = now
        width = shutil.get_terminal_size((100, 20)).columns - 1
        lines = self.lines(width)
        if self._drawn:
            self.stream.write(f"\x1b[{self._drawn}F\x1b[J")
        self.stream.write("\n".join(lines) + "\n")
        self.stream.flush()
        self._drawn = len(lines)


class _Running:
    """What the bars know of one running case: its time, its steps, its pulse."""

    def __init__(self, t_end: float, now: float) -> None:
        self.t_end = t_end
        self.t = 0.0
        self.steps = 0
        self.started = now
        self.last_step = now
        #: (clock, steps) at the start of the rate window
        self._mark = (now, 0)
        self.rate = 0.0

    def advance(self, t: float, steps: int, now: float) -> None:
        if steps > self.steps:
            self.last_step = now
        self.t, self.steps = t, steps
        since, at = self._mark
        if now - since > 0:
            self.rate = (steps - at) / (now - since)
        if now - since >= RATE_WINDOW:
            self._mark = (now, steps)

    def pulse(self, now: float) -> str:
        """``14 steps · 52 steps/s · last 0.1 s ago`` (``NO STEP FOR 0:42`` when stalled;
        ``starting: assembly and compilation, 0:12`` before the first step, which on a cold
        cache takes tens of seconds and is not a stall)."""
        if self.steps == 0:
            return f"starting: assembly and compilation, {format_duration(now - self.started)}"
        quiet = now - self.last_step
        rate = self.rate if quiet < RATE_WINDOW else 0.0
        last = f"NO STEP FOR {format_duration(quiet)}" if quiet >= STALL_AFTER else f"last {quiet:.1f} s ago"
        return f"{self.steps} steps · {rate:.3g} steps/s · {last}"
