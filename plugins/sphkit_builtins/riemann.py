"""Riemann-solver SPH: the pair's pressure and velocity from a linearised Riemann problem
with a low-dissipation limiter (Zhang, Hu & Adams 2017)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from pydantic import Field

from sphkit import ParamsModel, Registry, hookimpl
from sphkit.contract.components import Equations, Fields, Formulation, Physics
from sphkit.contract.context import FormulationContext, Pair
from sphkit.contract.jit import njit

if TYPE_CHECKING:
    import numpy as np


class RiemannParams(ParamsModel):
    limiter: float = Field(
        3.0,
        ge=0.0,
        allow_inf_nan=False,
        description="eta of the low-dissipation limiter beta = min(eta max(u_L - u_R, 0), c_bar) "
        "(Zhang et al.: 3; 0: no pressure dissipation)",
    )
    density_dissipation: bool = Field(
        True,
        description="include the pressure jump in the interface velocity U*, (p_L - p_R)/(2 rho_bar c_bar): "
        "the density diffusion of the continuity equation",
    )


class Riemann(Formulation):
    """Weakly compressible SPH with a low-dissipation Riemann solver (Zhang, Hu & Adams 2017).

    Every pair is a one-dimensional Riemann problem along ``e_ij = (x_j - x_i)/r_ij``
    between the left state ``i`` (``rho_L, p_L, u_L = v_i . e_ij``) and the right state
    ``j`` (``u_R = v_j . e_ij``). Its linearised solution gives the interface pressure
    and velocity,

    .. math::
        P^* = \\bar p + \\tfrac12 \\beta \\bar\\rho (u_L - u_R),\\qquad
        \\beta = \\min\\big(\\eta \\max(u_L - u_R, 0), \\bar c\\big),\\qquad
        U^* = \\bar u + \\frac{p_L - p_R}{2 \\bar\\rho \\bar c},

    with arithmetic means ``p_bar, rho_bar, c_bar, u_bar``, and the equations are

    .. math::
        \\frac{d\\mathbf v_i}{dt} = -2 \\sum_j m_j \\frac{P^*}{\\rho_i\\rho_j}\\boldsymbol\\gamma_{ij},\\qquad
        \\frac{d\\rho_i}{dt} = 2\\rho_i \\sum_j \\frac{m_j}{\\rho_j}
            (\\mathbf v_i - \\mathbf v^*_{ij})\\cdot\\boldsymbol\\gamma_{ij},\\qquad
        \\mathbf v^*_{ij} = U^*\\mathbf e_{ij} + \\big(\\bar{\\mathbf v} - \\bar u\\,\\mathbf e_{ij}\\big),

    ``gamma_ij = (G_ij - G_ji)/2`` (``grad_i W_ij`` for the plain kernel). The limiter
    keeps the pressure dissipation to compressing pairs (``u_L > u_R``) and scales it
    with their approach speed (``eta = 3``), so smooth flows see little of it; the
    velocity jump of ``U*`` is the density diffusion of the continuity equation.

    Reading of the paper. Zhang et al. write the interface states with density-weighted
    means; here the arithmetic means are used (the two agree to first order in the
    density differences, a few tenths of a percent in a weakly compressible flow), for
    which the non-dissipative part, ``P* = p_bar`` and ``U* = u_bar``, conserves energy
    pair by pair with the continuity equation (``limiter: 0``,
    ``density_dissipation: false``: ``conserves_energy``); the dissipative parts then
    remove energy, which the conformance kit checks by its sign.

    Walls: the right state of a wall particle is the wall's own (its ``p``, ``rho`` and
    ``v`` set by the scheme's boundary: ``generalised_wall`` extrapolates the fluid's
    pressure hydrostatically and mirrors its velocity, Adami et al. 2012, the wall state
    Zhang et al. use). The scheme's viscosity (``morris_laminar``,
    ``monaghan_artificial``, ``newtonian``) joins ``dv/dt`` along ``gamma_ij`` with the
    symmetric weights ``m_j / rho_i^2, m_j / rho_j^2``.
    """

    name = "riemann"
    description = "Riemann-solver SPH: linearised pair Riemann problem with a low-dissipation limiter"
    reference = "Zhang, Hu & Adams (2017), J. Comput. Phys. 335, 605, doi:10.1016/j.jcp.2017.01.027"
    Params = RiemannParams
    params: RiemannParams
    examples = ({}, {"limiter": 0.0, "density_dissipation": False})

    def fields(self, dim: int) -> Fields:
        # the sound speed only where it enters: the limiter's cap and the pressure jump of U*
        c = ("c",) if self.dissipates() else ()
        return Fields(reads=("x", "v", "rho", "m", "p", *c))

    def equations(self, dim: int) -> Equations:
        return Equations(momentum="antisymmetric", continuity="antisymmetric")

    def conserves_momentum(self, consistency_order: int | None) -> bool:
        return True

    def conserves_energy(self, consistency_order: int | None) -> bool:
        return self.params.limiter == 0.0 and not self.params.density_dissipation

    def dissipates(self) -> bool:
        return self.params.limiter > 0.0 or self.params.density_dissipation

    def compile(self, ctx: FormulationContext) -> Physics:
        dim, gamma = ctx.dim, ctx.momentum_gradient
        ov, orho, om, op, oc = ctx.off("v"), ctx.off("rho"), ctx.off("m"), ctx.off("p"), ctx.off("c")
        eta = float(self.params.limiter)
        density_dissipation = bool(self.params.density_dissipation)

        @njit(inline="always")
        def pair(P: np.ndarray, i: int, j: int, q: Pair) -> tuple[float, ...]:
            cx, cy, cz, _ex, _ey, _ez = gamma(q)
            rho_i, rho_j = P[i, orho], P[j, orho]
            m_i, m_j = P[i, om], P[j, om]
            p_i, p_j = P[i, op], P[j, op]
            rho_bar = 0.5 * (rho_i + rho_j)
            c_bar = 0.5 * (P[i, oc] + P[j, oc])
            # e_ij = (x_j - x_i)/r; the particle with itself (r = 0) has gamma = 0
            inv_r = 1.0 / q.r if q.r > 0.0 else 0.0
            dvx = P[i, ov] - P[j, ov]
            dvy = P[i, ov + 1] - P[j, ov + 1] if dim > 1 else 0.0
            dvz = P[i, ov + 2] - P[j, ov + 2] if dim > 2 else 0.0
            approach = -(dvx * q.rx + dvy * q.ry + dvz * q.rz) * inv_r  # u_L - u_R
            beta = min(eta * max(approach, 0.0), c_bar)
            p_star = 0.5 * (p_i + p_j) + 0.5 * beta * rho_bar * approach
            # v_i - v*_ij = v_ij / 2 - (U* - u_bar) e_ij, and the same seen from j
            jump = (p_i - p_j) / (2.0 * rho_bar * c_bar) if density_dissipation else 0.0
            eg = -(q.rx * cx + q.ry * cy + q.rz * cz) * inv_r  # e_ij . gamma_ij (= e_ji . gamma_ji)
            half = 0.5 * (dvx * cx + dvy * cy + dvz * cz)  # v_ij . gamma_ij / 2 (= v_ji . gamma_ji / 2)
            f = 2.0 * p_star / (rho_i * rho_j)
            to_i = (-m_j * f * cx, -m_j * f * cy, -m_j * f * cz, 2.0 * rho_i * m_j / rho_j * (half - jump * eg))
            to_j = (m_i * f * cx, m_i * f * cy, m_i * f * cz, 2.0 * rho_j * m_i / rho_i * (half + jump * eg))
            return to_i + to_j

        return Physics(pair=pair)


@hookimpl
def sphkit_register(registry: Registry) -> None:
    registry.add(Riemann)
