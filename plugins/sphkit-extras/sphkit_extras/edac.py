"""Entropically damped artificial compressibility (EDAC) of Ramachandran & Puri (2019)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from pydantic import Field

from sphkit import ParamsModel, Registry, hookimpl
from sphkit.contract.components import Equations, Fields, FieldSpec, Formulation, Physics, Sum
from sphkit.contract.context import FormulationContext, Pair
from sphkit.contract.jit import njit

if TYPE_CHECKING:
    import numpy as np

#: The auxiliary field of the summation density, the particles' volume proxy ``V = m / rho_sum``.
RHO_SUM = "rho_sum"


class EdacParams(ParamsModel):
    alpha: float = Field(
        0.5,
        ge=0.0,
        allow_inf_nan=False,
        description="pressure damping, nu_edac = alpha h c0 / 8 (the paper's 0.5; 0: undamped artificial compressibility)",
    )
    eta: float = Field(
        0.01, gt=0.0, allow_inf_nan=False, description="regulariser of the pressure Laplacian: r^2 + eta h^2"
    )


class Edac(Formulation):
    """The EDAC scheme for external (free-surface) flows: the pressure of the momentum
    equation is evolved by its own equation instead of taken from an equation of state.

    Clausen's entropically damped artificial compressibility (Clausen 2013),

    .. math::
        \\frac{dp}{dt} = -\\rho c_s^2 \\nabla\\cdot\\mathbf v + \\nu_{edac} \\nabla^2 p,
        \\qquad \\nu_{edac} = \\frac{\\alpha h c_s}{8},

    discretised as in Ramachandran & Puri (2019), eq. (10),

    .. math::
        \\frac{dp_i}{dt} = \\rho_i c_s^2 \\sum_j V_j\\, \\mathbf v_{ij}\\cdot\\boldsymbol\\gamma_{ij}
          + \\sum_j \\frac{V_i^2 + V_j^2}{m_i}\\, \\tilde\\eta_{ij}\\,
            \\frac{(p_i - p_j)\\, \\mathbf r_{ij}\\cdot\\boldsymbol\\gamma_{ij}}{r_{ij}^2 + \\eta h^2},
        \\qquad \\tilde\\eta_{ij} = \\nu_{edac} \\frac{2 \\rho_i \\rho_j}{\\rho_i + \\rho_j},

    with the summation density and volume of eq. (4), ``rho_i = sum_j m_j W_ij`` (plain
    kernel, self included) and ``V_i = m_i / rho_i``, ``r_ij = r_i - r_j``,
    ``v_ij = v_i - v_j``. The momentum equation is the symmetric one with that pressure
    (eq. 6) and the particles move with ``v`` (eq. 11), or with the velocity filter's
    ``vstar`` when the scheme has one:

    .. math::
        \\frac{d\\mathbf v_i}{dt} = -\\sum_j m_j \\Big(\\frac{p_i}{\\rho_i^2} + \\frac{p_j}{\\rho_j^2}\\Big)
          \\boldsymbol\\gamma_{ij} + \\text{(the scheme's viscosity)}.

    ``gamma_ij = (G_ij - G_ji)/2`` is the antisymmetric pair gradient (``grad_i W_ij`` for
    the plain kernel), the one gradient of every sum here; ``c_s`` is the EOS's reference
    sound speed ``ctx.c0``. The paper's artificial viscosity is sphkit's
    ``monaghan_artificial``, its laminar term ``morris_laminar`` (both a pair viscosity).

    **The pressure and the EOS.** The formulation evolves ``p`` itself: its sum ``dp`` is
    the rate of ``p`` (``Sum("dp", "scalar", "p")``), so the framework makes ``p`` an evolved
    field, starts it at the EOS's pressure of the initial density (a scene's initial
    pressure reaches the particles as ``rho = eos.density(p_init)``) and from then on the
    EOS stage sets only the sound speed ``c`` and the walls' ``p``. The fluid's ``rho`` is not
    evolved (``drho/dt = 0``): it stays the scene's initial density, and that is the density
    the scheme's other components read (a pair viscosity's ``rho_ij``, a velocity filter's
    weights). The volume proxy is the summation density, kept in the auxiliary field
    ``rho_sum``. A density term of the scheme (``density_diffusion``) acts on the walls only:
    the fluid has no continuity equation. Snapshots and metrics record the EDAC pressure
    as ``p``.

    **Walls.** Dynamic wall particles (``dynamic_boundary``) keep the pressure that
    boundary gives them: their density follows the continuity equation,
    ``drho_i/dt = sum_j m_j v_ij . gamma_ij`` (+ density terms), their pressure is the
    EOS's (``dp/dt = 0``: the EOS stage sets it), and the boundary's density floor keeps them from
    sucking fluid in. (With wall pressures from eq. (10) the floor has nothing to act on:
    the pressure falls below zero where the water leaves a wall, and the dam break at
    L/dx = 20 pulled a particle through the left wall at t = 0.035 s.) Their volume is
    ``m / rho_sum`` like the fluid's.

    **What it conserves.** The pair forces are antisymmetric (``gamma_ji = -gamma_ij``,
    weights symmetric in ``i, j``), so linear momentum is conserved with every kernel
    chain. Energy is not: the pressure is not a function of the density, and the damping
    term removes acoustic energy by design. The fluid's ``rho`` being constant, sphkit's
    energy record ``sum m (|v|^2/2 + e(rho)) - m g . x`` is the mechanical energy plus a
    constant (and the walls' internal energy), and its drift is what EDAC dissipates.

    Fields: reads ``x, v, m, p`` and (with walls) ``kind`` of every particle; writes
    ``rho_sum [n]`` and the rates ``dx/dt [n, dim]``, ``dv/dt [n, dim]``, ``drho/dt [n]``,
    ``dp/dt [n]``.
    """

    name = "edac"
    description = "EDAC: pressure from its own damped evolution equation, summation density"
    reference = (
        "Ramachandran & Puri (2019), Comput. Fluids 179, 579, doi:10.1016/j.compfluid.2018.11.023; "
        "Clausen (2013), Phys. Rev. E 87, 013309, doi:10.1103/PhysRevE.87.013309"
    )
    Params = EdacParams
    params: EdacParams

    def fields(self, dim: int) -> Fields:
        return Fields(
            reads=("x", "v", "m", "p", "kind", RHO_SUM),
            adds=(FieldSpec(RHO_SUM, "scalar", description="summation density sum_j m_j W_ij [kg/m^dim]"),),
        )

    def equations(self, dim: int) -> Equations:
        # the fluid's density is not evolved (the summation's is its volume): density terms act on walls
        # the pressure is evolved: a sum that is the rate of p (the EOS then sets only c and the walls' p)
        sums = (Sum("dv", "vector", "v"), Sum("drho", "scalar", "rho"), Sum("dp", "scalar", "p"))
        return Equations(
            sums=sums, momentum="antisymmetric", continuity="antisymmetric", density_terms="walls", summation_density=RHO_SUM
        )

    def conserves_momentum(self, consistency_order: int | None) -> bool:
        return True

    def conserves_energy(self, consistency_order: int | None) -> bool:
        return False

    def compile(self, ctx: FormulationContext) -> Physics:
        dim, is_wall, gamma = ctx.dim, ctx.is_wall, ctx.momentum_gradient
        ov, om, op = ctx.off("v"), ctx.off("m"), ctx.off("p")
        osum = ctx.off(RHO_SUM)
        drho, dp = ctx.slot("drho"), ctx.slot("dp")
        c2 = float(ctx.c0) ** 2
        nu_per_h = float(self.params.alpha) * float(ctx.c0) / 8.0
        eta = float(self.params.eta)

        @njit(inline="always")
        def pair(P: np.ndarray, i: int, j: int, q: Pair) -> tuple[float, ...]:
            cx, cy, cz, _ex, _ey, _ez = gamma(q)
            rho_i, m_i = P[i, osum], P[i, om]
            rho_j, m_j = P[j, osum], P[j, om]
            p_i, p_j = P[i, op], P[j, op]
            vol_i = m_i / rho_i
            vol_j = m_j / rho_j
            coef = p_i / (rho_i * rho_i) + p_j / (rho_j * rho_j)
            # v_ij . gamma_ij and r_ij . gamma_ij, the same seen from j
            du = (P[i, ov] - P[j, ov]) * cx
            rg = q.rx * cx
            if dim > 1:
                du += (P[i, ov + 1] - P[j, ov + 1]) * cy
                rg += q.ry * cy
            if dim > 2:
                du += (P[i, ov + 2] - P[j, ov + 2]) * cz
                rg += q.rz * cz
            eta_ij = 2.0 * nu_per_h * q.h * rho_i * rho_j / (rho_i + rho_j)
            damping = (vol_i * vol_i + vol_j * vol_j) * eta_ij * (p_i - p_j) * rg / (q.r * q.r + eta * q.h * q.h)
            to_i = (-m_j * coef * cx, -m_j * coef * cy, -m_j * coef * cz, m_j * du, rho_i * c2 * vol_j * du + damping / m_i)
            to_j = (m_i * coef * cx, m_i * coef * cy, m_i * coef * cz, m_i * du, rho_j * c2 * vol_i * du - damping / m_j)
            return to_i + to_j

        @njit(inline="always")
        def stress_weights(P: np.ndarray, i: int, j: int) -> tuple[float, float]:
            return P[j, om] / (P[i, osum] * P[i, osum]), P[j, om] / (P[j, osum] * P[j, osum])

        @njit(inline="always")
        def finish(P: np.ndarray, i: int, s: np.ndarray) -> None:
            # walls: the continuity equation, their pressure the EOS's; fluid: eq. (10), rho frozen
            if is_wall(P, i):
                s[dp] = 0.0
            else:
                s[drho] = 0.0

        return Physics(pair=pair, finish=finish, stress_weights=stress_weights)


@hookimpl
def sphkit_register(registry: Registry) -> None:
    registry.add(Edac)
