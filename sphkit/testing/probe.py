"""Evaluate one scheme's rates on a given particle cloud, exposing every intermediate.

>>> probe = RateProbe(parts, x, v, rho, m, h)      # doctest: +SKIP
>>> probe.R            # dx/dt, dv/dt, drho/dt            [n, n_evolved]
>>> probe.pairs()      # (i, j, w, g): corrected kernel per listed pair
>>> probe.energy_rate()  # (K + U, gross power): the signed energy rate of the rates

Wall particles and body forces: give ``wall`` (a boolean mask of the particles that are
wall particles) and a boundary in ``parts.boundaries`` (a
:class:`~sphkit.contract.components.ParticleBoundary`); body forces come from
``parts.body_forces`` and act on the fluid particles only, as in a simulation.
"""

from __future__ import annotations

from contextlib import AbstractContextManager

import numpy as np

from sphkit.engine.assembly import Buffers, Pipeline, SchemeParts, assemble
from sphkit.contract.components import ParticleBoundary
from sphkit.contract.jit import threads_for_pairs
from sphkit.numerics.neighbours import Box, build_neighbours
from sphkit.numerics.state import Layout


class RateProbe:
    """The assembled pipeline of ``parts`` evaluated once on a cloud (the stages from the
    formulation on when their results are first read: :attr:`R`, :meth:`rate`,
    :meth:`field`, :meth:`evaluate`).

    Parameters
    ----------
    parts
        The scheme's components (its ``body_forces`` act on the fluid particles; its
        ``boundaries`` give the wall treatment when ``wall`` marks wall particles).
    x, v
        Positions and velocities ``[n, dim]`` (a wall particle's velocity is the velocity
        its wall slides with, ``vwall``).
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
    wall
        Optional boolean mask ``[n]``: the particles that are wall particles. The scheme is
        then assembled with walls (``parts.boundaries`` must name one
        :class:`~sphkit.contract.components.ParticleBoundary`); the probe fills what a simulation
        fills for them: ``kind = 1``, ``vwall`` (their velocity ``v``), ``xwall`` (their
        position) and, with ``wall_surface``, ``wall_offset``.
    wall_surface
        The nearest point of the wall surface to each wall particle ``[n_wall, dim]``, in
        the order of the wall particles in ``x`` (:attr:`sphkit.contract.scene.Walls.surface`);
        needed by a boundary that reads ``wall_offset``.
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
        wall: np.ndarray | None = None,
        wall_surface: np.ndarray | None = None,
    ):
        x = np.ascontiguousarray(x, dtype=np.float64)
        n, dim = x.shape
        self.dim = dim
        self.h = float(h)
        self.rho0 = float(np.mean(rho)) if rho0 is None else float(rho0)
        mask = np.zeros(n, dtype=bool) if wall is None else np.asarray(wall, dtype=bool).reshape(n)
        #: Which particles are wall particles ``[n]``.
        self.wall = mask
        has_walls = bool(mask.any())
        if has_walls and not any(isinstance(b, ParticleBoundary) for b in parts.boundaries):
            names = ", ".join(b.name for b in parts.boundaries) or "none"
            raise ValueError(
                "RateProbe places wall particles among the SPH particles: the scheme needs a ParticleBoundary "
                f"(e.g. dynamic_boundary or generalised_wall) in parts.boundaries, not {names} (a force "
                "boundary's markers are not particles)"
            )
        self.pipeline: Pipeline = assemble(parts, dim, self.rho0, periods, walls=has_walls, loop=loop)
        lay: Layout = self.pipeline.layout
        self.layout = lay
        P = lay.allocate(n)
        P[:, lay["x"].slice] = x
        P[:, lay["v"].slice] = v
        P[:, lay.offset("rho")] = rho
        P[:, lay.offset("m")] = m
        if has_walls:
            P[mask, lay.offset("kind")] = 1.0
            if "vwall" in lay:
                P[np.ix_(mask, _columns(lay, "vwall"))] = P[np.ix_(mask, _columns(lay, "v"))]
            if "xwall" in lay:
                P[np.ix_(mask, _columns(lay, "xwall"))] = x[mask]
            if "wall_offset" in lay:
                if wall_surface is None:
                    boundary = self.pipeline.boundary.name if self.pipeline.boundary is not None else "?"
                    raise ValueError(
                        f"the boundary {boundary!r} reads wall_offset (the wall particle's position less the nearest "
                        "point of the wall surface): give RateProbe(..., wall_surface=...)"
                    )
                surface = np.asarray(wall_surface, dtype=np.float64).reshape(int(mask.sum()), dim)
                P[np.ix_(mask, _columns(lay, "wall_offset"))] = x[mask] - surface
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
        if lay["p"].evolved:  # the formulation evolves p: it starts at the EOS's of rho
            self.pipeline.initial_eos(P)
        if self.pipeline.initialise is not None:  # the formulation's initial values of its own fields
            assert self.pipeline.eos_stage is not None
            with self.threads():
                self.pipeline.eos_stage.run(self.buffers)  # p and c from the EOS first
            self.pipeline.initialise(P)
        # The stages before the first one that writes a rate (EOS, wall state, kernel
        # corrections, gradients) run now; the rest (the formulation and what follows) when a
        # rate or a field they write is first read, or on :meth:`evaluate`. A check of the
        # kernel corrections then never compiles a formulation loop.
        stages = list(self.pipeline.stages)
        first = next((k for k, s in enumerate(stages) if any(w.endswith("/dt") for w in s.writes)), len(stages))
        with self.threads():
            for stage in stages[:first]:
                stage.run(self.buffers)
        self._pending = stages[first:]
        self._later = {w for s in self._pending for w in s.writes}

    @property
    def fluid(self) -> np.ndarray:
        """Which particles are fluid particles ``[n]`` (not :attr:`wall`)."""
        return ~self.wall

    def threads(self) -> AbstractContextManager[None]:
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

    def energy_rate(self, fluid_only: bool = True) -> tuple[float, float]:
        """``(K + U, S)``: the signed rate of the total energy of the rates,
        ``K + U = sum_i m_i v_i . dv_i/dt + sum_i m_i (p_i/rho_i^2) drho_i/dt`` (negative: the
        rates remove energy), and the gross power ``S`` it is to be judged against (the sum
        of the magnitudes of the terms; :func:`sphkit.engine.energy.balance_residual` is
        ``|K + U| / S``). ``fluid_only``: the fluid particles' sums (wall particles keep
        their velocity). Body forces are in ``dv/dt``: their work is in ``K``."""
        keep = self.fluid if fluid_only else np.ones(self.wall.shape, dtype=bool)
        return signed_energy_rate(
            self.field("m")[keep], self.field("v")[keep], self.rate("v")[keep],
            self.field("p")[keep], self.field("rho")[keep], self.rate("rho")[keep],
        )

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


def signed_energy_rate(
    m: np.ndarray, v: np.ndarray, a: np.ndarray, p: np.ndarray, rho: np.ndarray, drho: np.ndarray
) -> tuple[float, float]:
    """``(K + U, S)`` with ``K = sum_i m_i v_i . a_i`` (the power of the momentum equation),
    ``U = sum_i m_i (p_i/rho_i^2) drho_i/dt`` (the internal energy rate of the continuity
    equation) and the gross power ``S = sum_i |m_i v_i . a_i| + sum_i |m_i (p_i/rho_i^2)
    drho_i/dt|``: the signed counterpart of :func:`sphkit.engine.energy.balance_residual`
    (``|K + U| / S``)."""
    n = len(m)
    kinetic = m * np.einsum("ij,ij->i", np.reshape(v, (n, -1)), np.reshape(a, (n, -1)))
    internal = m * p / rho**2 * drho
    gross = float(np.sum(np.abs(kinetic)) + np.sum(np.abs(internal)))
    return float(kinetic.sum() + internal.sum()), gross


def _columns(layout: Layout, name: str) -> np.ndarray:
    col = layout[name]
    return np.arange(col.offset, col.offset + col.width)
