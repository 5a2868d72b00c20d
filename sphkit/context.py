"""What a component sees when it compiles its functions.

Both contexts are frozen and complete when a component receives them: the
assembly builds the layout, the kernel chain and (for the formulation) the
combined pair terms first, then calls the components' ``compile`` methods.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from sphkit.chain import KernelChain
from sphkit.kernel_eval import CompiledKernel
from sphkit.state import Layout


@dataclass(frozen=True)
class CompileContext:
    """The scheme as a component compiling a function sees it.

    Attributes
    ----------
    dim
        Number of space dimensions.
    layout
        The frozen column layout of the packed particle array; :meth:`off`
        gives a field's first column.
    kernel
        The compiled kernel (:class:`sphkit.kernel_eval.CompiledKernel`).
    chain
        The kernel with its corrections (:class:`sphkit.chain.KernelChain`):
        ``chain.pair(kd, i, r, rx, ry, rz, h) -> (w, gx, gy, gz)`` is the
        corrected kernel of a pair seen from ``i``; ``chain.pair_both(kd, i, j,
        r, rx, ry, rz, h)`` the pair seen from ``i`` and from ``j``.
    separation
        ``separation(P, i, j) -> (rx, ry, rz, r)`` with ``(rx, ry, rz) = x_i - x_j``,
        minimum image in periodic boxes.
    rho0
        Reference density of the fluid [kg/m^dim].
    c0
        Reference sound speed of the scheme's EOS at ``rho0`` [m/s].
    is_wall
        ``is_wall(P, i) -> bool``: whether particle ``i`` is a wall particle
        (always false when the scheme has none).
    """

    dim: int
    layout: Layout
    kernel: CompiledKernel
    chain: KernelChain
    separation: Any
    rho0: float
    c0: float
    is_wall: Any

    @property
    def cut(self) -> float:
        """Support radius in units of ``h``: pairs at ``r >= cut * h`` are in the neighbour list's skin."""
        return self.kernel.support_radius_factor

    def off(self, name: str) -> int:
        """The first column of field ``name`` in the packed array."""
        return self.layout.offset(name)


@dataclass(frozen=True)
class FormulationContext(CompileContext):
    """A :class:`CompileContext` with the scheme's pair terms, combined.

    Each is one compiled function, the sum of the scheme's components of its kind,
    or a no-op that the compiler removes from the loop when there are none.

    Attributes
    ----------
    momentum_term
        ``(i, j, P, rx, ry, rz, r, h, w, gx, gy, gz) -> (ax, ay, az)`` added to
        ``dv_i/dt``; pass the momentum equation's pair gradient.
    stress_term
        ``(i, j, P, ci, cj, gx, gy, gz) -> (sx, sy, sz) = (ci tau_i + cj tau_j) . g``,
        the viscous stress of a stress viscosity.
    continuity_term
        ``(i, j, P, rx, ry, rz, r, h, w, gx, gy, gz) -> float`` added to
        ``drho_i/dt``; pass the continuity equation's pair gradient.
    advection_term
        ``(i, j, P, rx, ry, rz, r, h, w, gx, gy, gz) -> (dx, dy, dz)`` added to
        ``dx_i/dt`` (a velocity filter summed in the formulation's loop); pass the
        kernel value seen from ``i``. The velocity to advect with is the field
        ``vstar`` (the columns of ``v`` unless a filter ran in its own pass).
    momentum_pair, stress_pair, continuity_pair, advection_pair
        The same terms seen from both ends of a pair, for loops that visit each pair
        once (:func:`sphkit.pairloop.pairwise_loop`):
        ``(i, j, P, rx, ry, rz, r, h, wi, gx, gy, gz, wj, hx, hy, hz)`` returns the
        term for ``i`` (kernel value ``wi``, gradient ``g``) and then for ``j``
        (``wj``, ``hg``), equal to the one-sided term called as ``(j, i, P, -rx, -ry,
        -rz, r, h, wj, hx, hy, hz)``; ``stress_pair(i, j, P, ci, cj, g.., di, dj, h..)``
        likewise. Components that compile a two-sided form of their own share the
        arithmetic of the two ends (the conformance kit checks it equals the one-sided).
    approach
        ``(column of v, dim)`` when the run's time step takes PySPH's pair signal: a
        loop built with :func:`sphkit.pairloop.pairwise_loop` (``approach=ctx.approach``)
        then returns the largest ``|v_ij . r_ij| / r_ij^2`` of its pairs, sparing the
        time step its own pass over the pairs; ``None`` otherwise.
    """

    momentum_term: Any = None
    stress_term: Any = None
    continuity_term: Any = None
    advection_term: Any = None
    momentum_pair: Any = None
    stress_pair: Any = None
    continuity_pair: Any = None
    advection_pair: Any = None
    approach: tuple[int, int] | None = None
