"""Sharing the cores with other processes: fewer threads while others are busy.

sphkit's compiled loops run on libgomp's OpenMP threads, which by default spin for a
while after each parallel region before they sleep (see :data:`sphkit.contract.jit.WAIT_POLICY`).
On an idle machine that is what makes a step fast: a step runs several short parallel
regions, and waking a sleeping worker costs 70-130 us on this 2-core machine, as much as
the region's work at 5,000 particles (``benchmarks/bench_regions.py``). On a busy machine
the spinning workers take the cores the other processes need, and a run that waits at
every region's barrier for a descheduled thread slows down several-fold.

:class:`CoreShare` watches, every :data:`INTERVAL` seconds of a run, how much CPU the
*other* processes used (the machine's busy time from ``/proc/stat`` minus this process's
own), and while they use at least :data:`BUSY` of a core runs the loops on the cores left
over (at least one thread), restoring the thread count when the machine is free again
(below :data:`FREE`). Off Linux it does nothing.
"""

from __future__ import annotations

import math
import os
import resource
import time

import numba

#: Seconds between two looks at the machine.
INTERVAL = 0.5
#: Other processes using at least this many cores make the run give up threads.
BUSY = 0.5
#: Below this many cores used by others, the run takes its threads back.
FREE = 0.25


def machine_busy() -> float | None:
    """Busy CPU seconds of the whole machine since boot, from /proc/stat (None off Linux)."""
    try:
        with open("/proc/stat") as fh:
            fields = [int(v) for v in fh.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    idle = fields[3] + (fields[4] if len(fields) > 4 else 0)  # idle + iowait
    return (sum(fields[:8]) - idle) / os.sysconf("SC_CLK_TCK")


def own_cpu(children: bool = False) -> float:
    """CPU seconds this process used (and, with ``children``, its finished children)."""
    me = resource.getrusage(resource.RUSAGE_SELF)
    total = me.ru_utime + me.ru_stime
    if children:
        kids = resource.getrusage(resource.RUSAGE_CHILDREN)
        total += kids.ru_utime + kids.ru_stime
    return total


class CoreShare:
    """Adjusts the calling thread's numba thread count to the cores other processes leave.

    Use as a context manager around a run; :meth:`check` is cheap between looks."""

    def __init__(self, cores: int | None = None) -> None:
        self.cores = cores or os.cpu_count() or 1
        self.wanted = numba.get_num_threads()
        self.threads = self.wanted
        self.changes = 0
        self._t = time.perf_counter()
        self._busy = machine_busy()
        self._own = own_cpu()
        self.enabled = self._busy is not None and self.wanted > 1

    def __enter__(self) -> CoreShare:
        return self

    def __exit__(self, *exc: object) -> None:
        if self.threads != self.wanted:
            numba.set_num_threads(self.wanted)
            self.threads = self.wanted

    def others(self) -> float | None:
        """Cores used by other processes since the last look (and start a new interval)."""
        now = time.perf_counter()
        busy, own = machine_busy(), own_cpu()
        if busy is None or self._busy is None:
            return None
        wall = now - self._t
        share = max(0.0, (busy - self._busy) - (own - self._own)) / wall if wall > 0.0 else 0.0
        self._t, self._busy, self._own = now, busy, own
        return share

    def check(self) -> None:
        """Look at the machine if :data:`INTERVAL` has passed, and adjust the threads."""
        if not self.enabled or time.perf_counter() - self._t < INTERVAL:
            return
        others = self.others()
        if others is None:
            return
        if others >= BUSY:
            threads = max(1, min(self.wanted, math.floor(self.cores - others + 0.5)))
        elif others < FREE:
            threads = self.wanted
        else:
            return
        if threads != self.threads:
            numba.set_num_threads(threads)
            self.threads = threads
            self.changes += 1
