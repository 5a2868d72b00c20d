"""Density diffusion that leaves the hydrostatic density alone (Fourtakas et al. 2019)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from pydantic import Field

from sphkit import ConfigError, ParamsModel, Problem, Registry, hookimpl
from sphkit.contract.components import DensityTerm, Fields, ScalarPairTerm

if TYPE_CHECKING:
    import numpy as np

    from sphkit.contract.context import CompileContext


class HydrostaticDensityDiffusionParams(ParamsModel):
    delta: float = Field(0.1, ge=0.0, le=1.0, allow_inf_nan=False, description="diffusion coefficient delta")
    g: tuple[float, ...] = Field(
        (0.0, -9.81),
        min_length=1,
        max_length=3,
        description="the gravity the hydrostatic density is in equilibrium with, one entry per dimension [m/s^2] "
        "(the scheme's gravity)",
    )
    walls: bool = Field(
        True,
        description="diffuse between fluid and wall particles too (the hydrostatic part taken out, the "
        "difference is the walls' dynamic density); false: fluid pairs only",
    )


class HydrostaticDensityDiffusion(DensityTerm):
    """Molteni–Colagrossi density diffusion of the dynamic density only (Fourtakas et al. 2019).

    .. math::
        \\frac{d\\rho_i}{dt} \\mathrel{+}= 2\\delta\\, h\\, c_0 \\sum_j
            \\big(\\rho_{ji} - \\rho^H_{ji}\\big)
            \\frac{(\\mathbf r_j - \\mathbf r_i)\\cdot\\nabla_i W_{ij}}{|\\mathbf r_{ij}|^2 + 0.01 h^2}\\, V_j,\\qquad
        \\rho^H_{ji} = \\frac{\\rho_0}{c_0^2}\\,\\mathbf g\\cdot(\\mathbf r_j - \\mathbf r_i)

    ``density_diffusion`` diffuses the total density difference ``rho_j - rho_i``,
    so under gravity it flattens the hydrostatic density gradient the pressure
    needs: the water at rest sinks and the bottom pressure falls by a few per
    cent over a few hundred sound-crossing times at ``dx = H/20``. Taking out
    the hydrostatic difference ``rho^H_ji`` (the EOS linearised about
    ``rho0``, exact for the linear EOS and within ``O(g H / c0^2)`` of Tait's)
    leaves the still water untouched, so the term can also act between fluid
    and wall particles (``walls``), where ``density_diffusion`` must be switched
    off. Antuono et al. (2012) reach the same with renormalised density
    gradients, at the price of an extra pass; this is DualSPHysics' choice.
    ``g`` must be the scheme's gravity (the component cannot see the body
    forces); ``(0, 0)`` makes it ``density_diffusion`` with the walls included.
    """

    name = "hydrostatic_density_diffusion"
    description = "Density diffusion of the dynamic (non-hydrostatic) density, fluid and wall pairs (Fourtakas et al. 2019)"
    reference = (
        "Fourtakas, Domínguez, Vacondio & Rogers (2019), Comput. Fluids 190, 346, doi:10.1016/j.compfluid.2019.06.009; "
        "Molteni & Colagrossi (2009), Comput. Phys. Commun. 180, 861, doi:10.1016/j.cpc.2008.12.004; "
        "Antuono et al. (2012), Comput. Phys. Commun. 183, 2570, doi:10.1016/j.cpc.2012.07.006"
    )
    Params = HydrostaticDensityDiffusionParams
    params: HydrostaticDensityDiffusionParams
    examples = ({}, {"walls": False, "delta": 0.2})

    def fields(self, dim: int) -> Fields:
        return Fields(reads=("x", "rho", "m", "kind"))

    def compile(self, ctx: CompileContext) -> ScalarPairTerm:
        g = tuple(float(a) for a in self.params.g) + (0.0, 0.0, 0.0)
        if len(self.params.g) != ctx.dim:
            raise ConfigError(
                [
                    Problem(
                        f"hydrostatic_density_diffusion: g has {len(self.params.g)} entries in a {ctx.dim}D scene",
                        path=("scheme", "corrections"),
                        expected=f"{ctx.dim} entries, the scheme's gravity",
                    )
                ]
            )
        gx, gy, gz = g[0], g[1], g[2]
        coef = 2.0 * float(self.params.delta) * float(ctx.c0)
        hydro = float(ctx.rho0) / float(ctx.c0) ** 2
        fluid_only = not self.params.walls
        orho, om = ctx.off("rho"), ctx.off("m")
        is_wall = ctx.is_wall

        def term(
            i: int, j: int, P: np.ndarray, rx: float, ry: float, rz: float, r: float, h: float, w: float,
            gx_: float, gy_: float, gz_: float,
        ) -> float:
            if is_wall(P, i) or (fluid_only and is_wall(P, j)):
                return 0.0
            # r_j - r_i = -(rx, ry, rz)
            rg = -(rx * gx_ + ry * gy_ + rz * gz_)
            dynamic = P[j, orho] - P[i, orho] + hydro * (gx * rx + gy * ry + gz * rz)
            return coef * h * dynamic * rg / (r * r + 0.01 * h * h) * P[j, om] / P[j, orho]

        return term


@hookimpl
def sphkit_register(registry: Registry) -> None:
    registry.add(HydrostaticDensityDiffusion)
