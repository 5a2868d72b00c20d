"""Energy accounting of a scheme: the total energy of a state, and the energy balance of
one rate evaluation.

The total energy of the particles is

.. math::
    E = \\underbrace{\\sum_i \\tfrac12 m_i |\\mathbf v_i|^2}_{E_{kinetic}}
      + \\underbrace{\\sum_i m_i\\, e(\\rho_i)}_{E_{internal}}
      + \\underbrace{-\\sum_{i \\in fluid} m_i\\, \\mathbf g\\cdot(\\mathbf x_i - \\mathbf x_{ref})
        + \\sum_{i,k} m_i \\phi(r_{ik})}_{E_{potential}}

with ``e`` the EOS's specific internal energy (``de/drho = p/rho^2``, zero at
``rho0``; wall particles of a dynamic boundary count, their density changes),
the potential of the body forces measured from the lowest initial fluid particle
along ``g`` (so that a tank at rest has ``E > 0`` and relative drifts mean
something), and the potential ``phi`` of a force wall's markers. An inviscid
scheme without walls conserves ``E``; viscosity and density diffusion lower it.

The balance of one rate evaluation: with ``K = sum_i m_i v_i . dv_i/dt`` (the
pressure work of the momentum equation) and ``U = sum_i m_i (p_i/rho_i^2)
drho_i/dt`` (the internal energy change of the continuity equation), the
formulation's pair terms conserve energy when ``K + U = 0``.
:func:`energy_balance` measures ``|K + U|`` relative to the gross power
``sum_i |m_i v_i . dv_i/dt| + sum_i |m_i (p_i/rho_i^2) drho_i/dt|`` on a perturbed copy of a
state with the scheme's declared dissipation (viscosity, density terms) removed
and its velocity filters kept: 0 to round-off for an energy-consistent scheme,
O(1) for one whose momentum and continuity equations do not match.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from sphkit.engine.assembly import Pipeline, SchemeParts, assemble
from sphkit.contract.components import DensityFunction, DensityTerm, ForceBoundary, Inviscid, MarkerPotential, StateCorrection
from sphkit.contract.jit import njit, njit_particles, prange
from sphkit.numerics.kernel_eval import as_compiled
from sphkit.engine.stages import Buffers

#: The columns every case's time series carries.
ENERGY_COLUMNS = ("E", "E_kinetic", "E_internal", "E_potential", "E_drift")

#: ``total(P, orho, om) -> sum_i m_i e(rho_i)``.
InternalSum = Callable[[np.ndarray, int, int], float]
#: ``total(P, W, offsets, indices, h) -> sum_ik m_i phi(r_ik)`` over the listed fluid-marker pairs.
WallSum = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float], float]


@dataclass(frozen=True)
class EnergyParts:
    """The total energy of a state and its parts [J per unit depth in 2D]."""

    kinetic: float
    internal: float
    potential: float

    @property
    def total(self) -> float:
        return self.kinetic + self.internal + self.potential


class EnergyMeter:
    """Measures :class:`EnergyParts` of a scheme's packed particle array.

    Parameters
    ----------
    pipeline
        The assembled scheme (its layout and, for a force wall, its context).
    parts
        The scheme's components (the EOS's internal energy, the body forces).
    rho0
        Reference density.
    n_fluid
        Rows below this are fluid (body forces act on them only).
    gravity
        The summed body-force acceleration ``[dim]``.
    x_ref
        The datum of the body-force potential ``[dim]``.
    """

    def __init__(self, pipeline: Pipeline, parts: SchemeParts, rho0: float, n_fluid: int, gravity: np.ndarray, x_ref: np.ndarray):
        lay = pipeline.layout
        self.dim = lay.dim
        self.n_fluid = n_fluid
        self._ov, self._orho, self._om, self._ox = lay.offset("v"), lay.offset("rho"), lay.offset("m"), lay.offset("x")
        self._internal = _internal_sum(as_compiled(parts.eos.internal_energy(rho0)))
        self.gravity = np.asarray(gravity, dtype=float)
        self.x_ref = np.asarray(x_ref, dtype=float)
        self._wall: WallSum | None = None
        boundary = pipeline.boundary
        if isinstance(boundary, ForceBoundary):
            phi = boundary.potential(pipeline.context)
            if phi is not None:
                self._wall = _wall_sum(as_compiled(phi), self.dim, self._ox, self._om)

    def measure(self, P: np.ndarray, ids: np.ndarray, W: np.ndarray | None = None, h: float = 0.0,
                marker_rows: tuple[np.ndarray, np.ndarray] | None = None) -> EnergyParts:
        """The energy of the state ``P`` (rows in any order; ``ids`` tells fluid rows)."""
        v = P[:, self._ov : self._ov + self.dim]
        m = P[:, self._om]
        kinetic = 0.5 * float(np.sum(m * np.einsum("ij,ij->i", v, v)))
        internal = float(self._internal(P, self._orho, self._om))
        potential = 0.0
        if np.any(self.gravity != 0.0):
            fluid = ids < self.n_fluid
            x = P[fluid, self._ox : self._ox + self.dim]
            potential -= float(np.sum(m[fluid] * ((x - self.x_ref) @ self.gravity)))
        if self._wall is not None and W is not None and marker_rows is not None:
            potential += float(self._wall(P, W, marker_rows[0], marker_rows[1], h))
        return EnergyParts(kinetic, internal, potential)


def _internal_sum(e: DensityFunction) -> InternalSum:
    # a loop over particles: on one thread below PARTICLE_LOOPS_PARALLEL_FROM of them, so a
    # small case compiles only its serial version (the same chunks either way: the same sum)
    @njit_particles
    def total(P: np.ndarray, orho: int, om: int) -> float:
        n = P.shape[0]
        chunks = max(1, min(n, 64))
        parts = np.zeros(chunks)
        for c in prange(chunks):
            s = 0.0
            for i in range(c * n // chunks, (c + 1) * n // chunks):
                s += P[i, om] * e(P[i, orho])
            parts[c] = s
        return parts.sum()

    return total


def _wall_sum(phi: MarkerPotential, dim: int, ox: int, om: int) -> WallSum:
    @njit
    def total(P: np.ndarray, W: np.ndarray, offsets: np.ndarray, indices: np.ndarray, h: float) -> float:
        s = 0.0
        for i in range(offsets.size - 1):
            for k in range(offsets[i], offsets[i + 1]):
                mk = indices[k]
                r2 = 0.0
                for a in range(dim):
                    d = P[i, ox + a] - W[mk, a]
                    r2 += d * d
                s += P[i, om] * phi(i, mk, P, math.sqrt(r2), h, W)
        return s

    return total


def energy_balance(pipeline: Pipeline, parts: SchemeParts, buffers: Buffers, rho0: float, walls: bool,
                   periods: tuple[float, float, float], seed: int = 0, rho_noise: float = 0.01,
                   v_noise: float = 0.1) -> float:
    """The relative energy residual ``|K + U| / (|K| + |U|)`` of the scheme's inviscid rates
    on a perturbed copy of the state in ``buffers`` (densities by 1 %, velocities by 10 %
    of their RMS, at least 1 % of the reference sound speed); see the module docstring."""
    inviscid = replace(
        parts,
        viscosity=_NoViscosity(),
        corrections=[c for c in parts.corrections if not isinstance(c, DensityTerm | StateCorrection)],
    )
    limit = assemble(inviscid, pipeline.layout.dim, rho0, periods, walls=walls)
    lay = limit.layout
    rng = np.random.default_rng(seed)
    src = pipeline.layout
    n = buffers.P.shape[0]
    P = lay.allocate(n)
    for name in ("x", "v", "rho", "m"):
        P[:, lay[name].slice] = buffers.P[:, src[name].slice]
    if "kind" in lay and "kind" in src:
        P[:, lay.offset("kind")] = buffers.P[:, src.offset("kind")]
    orho, ov, dim = lay.offset("rho"), lay.offset("v"), lay.dim
    P[:, orho] *= 1.0 + rho_noise * rng.uniform(-1.0, 1.0, size=n)
    v = P[:, ov : ov + dim]
    c0 = float(parts.eos.reference_sound_speed(rho0))
    scale = max(float(np.sqrt(np.mean(np.sum(v * v, axis=1)))), 0.01 * c0)
    v += v_noise * scale * rng.normal(size=v.shape)
    if "kind" in lay:
        v[P[:, lay.offset("kind")] != 0.0] = 0.0
    R = np.zeros((n, lay.n_evolved))
    kd = limit.chain.allocate(n)
    b = Buffers(P, R, buffers.offsets, buffers.indices, kd, buffers.h, np.zeros(n, dtype=np.int32), 0.0,
                buffers.W, buffers.marker_offsets, buffers.marker_indices)
    for stage in limit.stages:
        stage.run(b)
        if stage.provider == parts.formulation.name and stage.name.startswith("formulation"):
            break
    m, rho, p = P[:, lay.offset("m")], P[:, orho], P[:, lay.offset("p")]
    return balance_residual(m, P[:, ov : ov + dim], R[:, ov : ov + dim], p, rho, R[:, orho])


def balance_residual(m: np.ndarray, v: np.ndarray, a: np.ndarray, p: np.ndarray, rho: np.ndarray, drho: np.ndarray) -> float:
    """``|K + U| / S``: the part of the pressure power that does not cancel, relative to the
    gross power ``S = sum_i |m_i v_i . a_i| + sum_i |m_i (p_i/rho_i^2) drho_i/dt|``, with
    ``K = sum_i m_i v_i . a_i`` and ``U = sum_i m_i (p_i/rho_i^2) drho_i/dt``."""
    kinetic = m * np.einsum("ij,ij->i", v.reshape(len(m), -1), a.reshape(len(m), -1))
    internal = m * p / rho**2 * drho
    gross = float(np.sum(np.abs(kinetic)) + np.sum(np.abs(internal)))
    return abs(float(kinetic.sum() + internal.sum())) / gross if gross > 0.0 else 0.0


class _NoViscosity(Inviscid):
    """The inviscid limit of a scheme (for the energy balance)."""

    name = "inviscid_limit"
    description = "no viscosity: the inviscid limit of a scheme"
    reference = "sphkit energy balance"
