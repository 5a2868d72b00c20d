"""Evaluate one scheme's rates on a given particle cloud, exposing every intermediate.

>>> probe = RateProbe(parts, x, v, rho, m, h)      # doctest: +SKIP
>>> probe.R            # dx/dt, dv/dt, drho/dt            [n, n_evolved]
>>> probe.pairs()      # (i, j, w, g): corrected kernel per listed pair
"""

from __future__ import annotations

import numpy as np

from sphkit.assembly import Buffers, Pipeline, SchemeParts, assemble
from sphkit.jit import threads_for_pairs
from sphkit.neighbours import Box, build_neighbours
from sphkit.state import Layout


class RateProbe:
    """The assembled pipeline of ``parts`` evaluated once on a cloud (the stages from the
    formulation on when their results are first read: :attr:`R`, :meth:`rate`,
    :meth:`field`, :meth:`evaluate`).

    Parameters
    ----------
    parts
        The scheme's components.
    x, v
        Positions and velocities ``[n, dim]``.
    rho, m
        Densities and masses ``[n]``.
    h
        Smoothing length.
    rho0
        Reference density for the EOS (default: mean of ``rho``).
    periods
        Periodic box lengths per direction (0 = not periodic).
    loop
        The formulation's loop: ``"pairs"`` (each pair once, as a simulation runs it) or
        ``"gather"`` (every particle over all its neighbours, with the one-sided terms).
    """

    def __init__(
        self,
        parts: SchemeParts,
        x: np.ndarray,
        v: np.ndarray,
        rho: np.ndarray,
        m: np.ndarray,
        h: float,
        rho0: float | None = None,
        periods: tuple[float, float, float] = (0.0, 0.0, 0.0),
        loop: str = "pairs",
    ):
        x = np.ascontiguousarray(x, dtype=np.float64)
        n, dim = x.shape
        self.dim = dim
        self.h = float(h)
        self.rho0 = float(np.mean(rho)) if rho0 is None else float(rho0)
        self.pipeline: Pipeline = assemble(parts, dim, self.rho0, periods, loop=loop)
        lay: Layout = self.pipeline.layout
        self.layout = lay
        P = lay.allocate(n)
        P[:, lay["x"].slice] = x
        P[:, lay["v"].slice] = v
        P[:, lay.offset("rho")] = rho
        P[:, lay.offset("m")] = m
        self.P = P
        box = None
        if any(p > 0 for p in periods):
            upper = np.array([p if p > 0 else 1.0 for p in periods[:dim]])
            box = Box(np.zeros(dim), upper, tuple(p > 0 for p in periods[:dim]))
        radius = self.pipeline.chain.kernel.support_radius(self.h)
        self.neighbours = build_neighbours(x, radius, box)
        self.kd = self.pipeline.chain.allocate(n)
        self._R = np.zeros((n, lay.n_evolved))
        self.fallbacks = np.zeros(n, dtype=np.int32)
        self.buffers = Buffers(
            P, self._R, self.neighbours.offsets, self.neighbours.indices, self.kd, self.h, self.fallbacks
        )
        if self.pipeline.initialise is not None:  # the formulation's initial values of its own fields
            with self.threads():
                self.pipeline.stages[0].run(self.buffers)  # p and c from the EOS first
            self.pipeline.initialise(P)
        # The stages before the first one that writes a rate (EOS, kernel corrections,
        # gradients) run now; the rest (the formulation and what follows) when a rate or a
        # field they write is first read, or on :meth:`evaluate`. A check of the kernel
        # corrections then never compiles a formulation loop.
        stages = list(self.pipeline.stages)
        first = next((k for k, s in enumerate(stages) if any(w.endswith("/dt") for w in s.writes)), len(stages))
        with self.threads():
            for stage in stages[:first]:
                stage.run(self.buffers)
        self._pending = stages[first:]
        self._later = {w for s in self._pending for w in s.writes}

    def threads(self):  # type: ignore[no-untyped-def]
        """The thread count a simulation of this cloud would run its loops on (one thread
        below ``PARALLEL_FROM_PAIRS`` listed pairs), as a context: for loops of the pipeline
        a test calls itself (so that it compiles the same version of them as the probe)."""
        return threads_for_pairs(int(self.neighbours.indices.size))

    def evaluate(self) -> None:
        """Run the stages not yet run (the formulation and after); a no-op once done."""
        pending, self._pending = self._pending, []
        with self.threads():
            for stage in pending:
                stage.run(self.buffers)

    @property
    def R(self) -> np.ndarray:
        """The rates ``[n, n_evolved]`` (the whole pipeline evaluated)."""
        self.evaluate()
        return self._R

    def field(self, name: str) -> np.ndarray:
        if name in self._later:
            self.evaluate()
        col = self.layout[name]
        out = self.P[:, col.slice]
        return out[:, 0] if col.width == 1 else out

    def rate(self, name: str) -> np.ndarray:
        """``d(name)/dt`` for an evolved field."""
        col = self.layout[name]
        out = self.R[:, col.slice]
        return out[:, 0] if col.width == 1 else out

    def pairs(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(i, j, w, g)`` for every listed pair: the corrected kernel seen from ``i``; ``g`` is ``[nnz, 3]``."""
        nl = self.neighbours
        nnz = nl.indices.size
        w = np.empty(nnz)
        g = np.empty((nnz, 3))
        with self.threads():
            self.pipeline.chain.pair_values(self.P, nl.offsets, nl.indices, self.kd, self.h, w, g)
        i = np.repeat(np.arange(nl.offsets.size - 1), np.diff(nl.offsets))
        return i, nl.indices.astype(np.int64), w, g
