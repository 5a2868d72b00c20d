"""What a component sees when it compiles its functions.

Both contexts are frozen and complete when a component receives them: the
assembly builds the layout and the kernel chain first, then calls the components'
``compile`` methods. :class:`Pair` is the pair a formulation's pair body receives.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, NamedTuple

from sphkit.contract.components import Equations
from sphkit.contract.jit import njit

if TYPE_CHECKING:  # (the numerics the contexts carry; the contract does not import them)
    import numpy as np

    from sphkit.numerics.chain import KernelChain
    from sphkit.contract.components import IsWall, KernelFunction, KernelSum, PairGradientFunction, Separation
    from sphkit.numerics.kernel_eval import CompiledKernel
    from sphkit.numerics.state import Layout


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
        The compiled kernel (:class:`sphkit.numerics.kernel_eval.CompiledKernel`).
    chain
        The kernel with its corrections (:class:`sphkit.numerics.chain.KernelChain`):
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
    separation: Separation
    rho0: float
    c0: float
    is_wall: IsWall

    @property
    def cut(self) -> float:
        """Support radius in units of ``h``: pairs at ``r >= cut * h`` are in the neighbour list's skin."""
        return self.kernel.support_radius_factor

    def off(self, name: str) -> int:
        """The first column of field ``name`` in the packed array."""
        return self.layout.offset(name)

    def kernel_sum(self) -> KernelSum:
        """``kernel_sum(P, offsets, indices, h, i) -> float``: the summation density
        ``sum_j m_j W_ij`` of particle ``i`` (plain kernel, ``i`` itself included), a
        compiled function to call in a particle loop (one for every component that needs it)."""
        return _kernel_sum(self.kernel.value, self.separation, self.cut, self.off("m"))


def _kernel_sum(value: KernelFunction, separation: Separation, cut: float, om: int) -> KernelSum:
    @njit(inline="always")
    def kernel_sum(P: np.ndarray, offsets: np.ndarray, indices: np.ndarray, h: float, i: int) -> float:
        total = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = indices[k]
            _rx, _ry, _rz, r = separation(P, i, j)
            if r < cut * h:
                total += P[j, om] * value(r, h)
        return total

    return kernel_sum


class Pair(NamedTuple):
    """One pair of particles ``(i, j)`` as a formulation's pair body sees it.

    ``(rx, ry, rz) = x_i - x_j`` (minimum image), ``r`` its length, ``h`` the
    smoothing length; ``wi`` and ``(gx, gy, gz) = G_ij`` the (corrected) kernel value
    and gradient seen from ``i`` (``grad_x K*(x_i, r_j)``), ``wj`` and
    ``(hx, hy, hz) = G_ji`` seen from ``j``. Uncorrected, ``wi = wj`` and
    ``G_ji = -G_ij``. Components beyond the scene's dimension are zero.
    """

    rx: float
    ry: float
    rz: float
    r: float
    h: float
    wi: float
    gx: float
    gy: float
    gz: float
    wj: float
    hx: float
    hy: float
    hz: float


@dataclass(frozen=True, kw_only=True)
class FormulationContext(CompileContext):
    """A :class:`CompileContext` with what a formulation's physics needs besides (its own
    fields given by keyword).

    Attributes
    ----------
    equations
        The formulation's own declaration (:meth:`sphkit.contract.components.Formulation.equations`).
    momentum_gradient, stress_gradient, continuity_gradient
        ``gradient(q) -> (cx, cy, cz, ex, ey, ez)``: the declared pair gradient of the
        momentum equation, of the viscous stress and of the continuity equation, seen
        from ``i`` (``c``) and from ``j`` (``e``), for a :class:`Pair` ``q``: the ones
        the scheme's terms use, so a pair body that uses them is consistent with them.
    gravity
        The scheme's body-force acceleration ``(gx, gy, gz)`` [m/s^2] (the framework adds
        it to ``dv/dt`` of the fluid after the loop; a formulation needs it only for a
        state of its own, e.g. a hydrostatic correction).
    has_walls
        Whether the scene has wall particles (``is_wall`` is then a real test).
    approach
        ``(column of v, dim)`` when the run's time step takes PySPH's pair signal (the
        framework's loop then measures the largest ``|v_ij . r_ij| / r_ij^2`` of its
        pairs); ``None`` otherwise.
    """

    equations: Equations = field(default_factory=Equations)
    momentum_gradient: PairGradientFunction
    stress_gradient: PairGradientFunction
    continuity_gradient: PairGradientFunction
    gravity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    has_walls: bool = False
    approach: tuple[int, int] | None = None

    def slot(self, name: str) -> int:
        """The first element of the formulation's sum ``name`` in a particle's sums
        (the array ``finish`` receives)."""
        return int(self.equations.slot(name, self.dim))
