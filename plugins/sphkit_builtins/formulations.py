"""Momentum and continuity equations: the symmetric form (eq. 8) and the
stress-divergence form (eq. 15) of Mosqueira et al. (2002).

Notation. ``G_ij`` is the (corrected) kernel gradient of the pair seen from
``i``: ``grad_x K*(x_i, r_j)``, from the scheme's kernel chain with the
correction data of ``i``; uncorrected it is ``grad_i W_ij``. ``G_ji`` is the
same seen from ``j``: the paper's ``grad_r K*(r_j, x_i)``. Uncorrected,
``G_ji = -G_ij``; corrected, the two differ and the choice matters for what is
conserved.

Energy. With ``E = sum_i m_i (|v_i|^2/2 + e(rho_i))`` and ``de/drho = p/rho^2``,
one rate evaluation changes the energy at the rate
``sum_i m_i v_i . dv_i/dt + sum_i m_i (p_i/rho_i^2) drho_i/dt``. The two sums
cancel pair by pair when the momentum and continuity equations use the same
antisymmetric pair gradient with matching weights (Bonet & Lok 1999): mass
weights in continuity with ``p_i/rho_i^2 + p_j/rho_j^2`` in momentum, or
volume weights with ``(p_i + p_j)/(rho_i rho_j)``. Each formulation's
:meth:`conserves_energy` says when it does.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

from pydantic import Field

from sphkit import ParamsModel, Registry, hookimpl
from sphkit.contract.components import Equations, FieldSpec, Fields, Formulation, Physics, Sum
from sphkit.contract.context import FormulationContext, Pair
from sphkit.contract.jit import njit

if TYPE_CHECKING:
    import numpy as np


class SymmetricParams(ParamsModel):
    continuity_weights: Literal["volume", "mass"] = Field(
        "volume",
        description="'volume': drho_i/dt = rho_i sum_j V_j (u_i - u_j).G_ij as in eq. (8); "
        "'mass': sum_j m_j (u_i - u_j).G_ij (Monaghan 1992)",
    )
    continuity_velocity: Literal["filtered", "raw"] = Field(
        "filtered",
        description="velocity u in the continuity equation: 'filtered' = v* (XSPH, eq. 8) when the scheme "
        "has a velocity filter, 'raw' = v",
    )
    corrected_pairing: Literal["as_written", "antisymmetric", "evaluation_point"] = Field(
        "as_written",
        description="pair gradient gamma_ij of the momentum equation when the kernel is corrected: "
        "'as_written' = -G_ji (eq. 8 with eq. 14); 'antisymmetric' = (G_ij - G_ji)/2, which conserves "
        "linear momentum exactly; 'evaluation_point' = G_ij, for which the pressure term is exact for "
        "constant (and, with the gradient correction, linear) pressure but momentum is not conserved",
    )
    continuity_gradient: Literal["evaluation_point", "momentum"] = Field(
        "evaluation_point",
        description="pair gradient of the continuity equation: 'evaluation_point' = G_ij (eq. 8); "
        "'momentum' = the momentum equation's gamma_ij, so that the pressure work of the two equations "
        "can cancel (with matching weights)",
    )
    momentum_weights: Literal["density_squared", "volume"] = Field(
        "density_squared",
        description="pressure pairing of the momentum equation: 'density_squared' = "
        "m_j (p_i/rho_i^2 + p_j/rho_j^2) (eq. 8); 'volume' = m_j (p_i + p_j)/(rho_i rho_j), the "
        "energy-consistent partner of volume-weighted continuity",
    )


class Symmetric(Formulation):
    """The standard symmetric SPH equations (eq. 8, Monaghan 1994).

    .. math::
        \\frac{d\\mathbf v_i}{dt} = -\\sum_j m_j\\Big(\\frac{p_i}{\\rho_i^2} + \\frac{p_j}{\\rho_j^2}
            + \\Pi_{ij}\\Big)\\boldsymbol\\gamma_{ij}
            + \\sum_j m_j \\Big(\\frac{\\boldsymbol\\tau_i}{\\rho_i^2} + \\frac{\\boldsymbol\\tau_j}{\\rho_j^2}\\Big)
              \\boldsymbol\\gamma_{ij},\\qquad
        \\frac{d\\rho_i}{dt} = \\rho_i \\sum_j V_j (\\mathbf u_i - \\mathbf u_j)\\cdot \\mathbf G_{ij},\\qquad
        \\frac{d\\mathbf r_i}{dt} = \\mathbf v^*_i

    The paper writes the momentum sum with ``+ grad_r K(r_j, x_i)``; with the
    gradient taken with respect to the first argument that is ``-grad_i W_ij``,
    i.e. the familiar form above with ``gamma_ij = -G_ji``. Uncorrected,
    ``gamma_ij = grad_i W_ij`` is antisymmetric and the pressure and
    artificial-viscosity terms conserve linear momentum to round-off. With a
    corrected kernel (the paper's *standard-corrected* method, section 3.3)
    ``-G_ji`` is not antisymmetric and linear momentum is conserved only
    approximately; ``corrected_pairing: antisymmetric`` restores exact
    conservation with ``gamma_ij = (G_ij - G_ji)/2``, and
    ``corrected_pairing: evaluation_point`` takes ``gamma_ij = G_ij``, which
    makes the pressure term vanish for a constant pressure (kernel
    renormalisation: ``sum_j V_j G_ij = 0``) at the price of momentum
    conservation. A stress-type viscosity (``newtonian``) enters through its
    stress ``tau``. The sums run over all neighbours including ``i`` itself,
    whose corrected self-gradient is not zero.

    Energy. The inviscid rates conserve ``E`` exactly (see the module) when the
    continuity equation uses the momentum equation's antisymmetric pair gradient
    (``continuity_gradient: momentum`` with ``corrected_pairing: antisymmetric``,
    or a plain kernel) with matching weights (``continuity_weights: mass`` with
    ``momentum_weights: density_squared``, or ``volume`` with ``volume``) and
    the raw velocity (a velocity filter in the continuity equation breaks the
    balance). Eq. (8) as printed (volume weights, ``p/rho^2`` pairing) leaves a
    residual of second order in the density differences with a plain kernel
    and of first order with the corrected ``-G_ji``.
    """

    name = "symmetric"
    description = "Standard symmetric SPH momentum and continuity equations (eq. 8)"
    reference = (
        "Monaghan (1994), J. Comput. Phys. 110, 399, doi:10.1006/jcph.1994.1034; Mosqueira et al. (2002), eq. (8)"
    )
    Params = SymmetricParams
    params: SymmetricParams
    examples = (
        {},
        {"continuity_weights": "mass", "corrected_pairing": "antisymmetric", "continuity_gradient": "momentum"},
        {"momentum_weights": "volume", "corrected_pairing": "antisymmetric", "continuity_gradient": "momentum"},
    )

    def fields(self, dim: int) -> Fields:
        # the continuity equation reads neighbours' v* (filtered) or v (raw); the assembly adds
        # the particle's own advection velocity
        u = "vstar" if self.params.continuity_velocity == "filtered" else "v"
        return Fields(
            reads=("x", "rho", "m", "p", u),
            writes=("p_over_rho2", "volume"),
            adds=(
                FieldSpec("p_over_rho2", description="p / rho^2 of the last evaluation"),
                FieldSpec("volume", description="m / rho of the last evaluation [m^dim]"),
            ),
        )

    def equations(self, dim: int) -> Equations:
        # the momentum equation's pair gradient gamma_ij; the continuity equation's G_ij or the same
        momentum = self.params.corrected_pairing
        continuity = "evaluation_point" if self.params.continuity_gradient == "evaluation_point" else momentum
        return Equations(momentum=momentum, continuity=continuity)

    def conserves_momentum(self, consistency_order: int | None) -> bool:
        return consistency_order is None or self.params.corrected_pairing == "antisymmetric"

    def conserves_energy(self, consistency_order: int | None) -> bool:
        p = self.params
        matched = (p.continuity_weights, p.momentum_weights) in (("mass", "density_squared"), ("volume", "volume"))
        if consistency_order is None:  # plain kernel: every pairing is G_ij = -G_ji
            return matched
        return matched and p.corrected_pairing == "antisymmetric" and p.continuity_gradient == "momentum"

    def compile(self, ctx: FormulationContext) -> Physics:
        p = self.params
        momentum_gradient, continuity_gradient = ctx.momentum_gradient, ctx.continuity_gradient
        by_volume = p.continuity_weights == "volume"
        squared = p.momentum_weights == "density_squared"
        ov, orho, om, op = ctx.off("v"), ctx.off("rho"), ctx.off("m"), ctx.off("p")
        ou = ctx.off("vstar") if p.continuity_velocity == "filtered" else ov
        opr, ovol = ctx.off("p_over_rho2"), ctx.off("volume")
        drho = ctx.slot("drho")
        dim = ctx.dim

        @njit(inline="always")
        def pair(P: np.ndarray, i: int, j: int, q: Pair) -> tuple[float, ...]:
            # gamma_ij seen from i (c) and from j (e); the continuity equation's gradient (u, w)
            cx, cy, cz, ex, ey, ez = momentum_gradient(q)
            ux, uy, uz, wx, wy, wz = continuity_gradient(q)
            mi = P[i, om]
            mj = P[j, om]
            if squared:
                pij = P[i, opr] + P[j, opr]
            else:
                pij = (P[i, op] + P[j, op]) / (P[i, orho] * P[j, orho])
            dux = P[i, ou] - P[j, ou]
            duy = P[i, ou + 1] - P[j, ou + 1] if dim > 1 else 0.0
            duz = P[i, ou + 2] - P[j, ou + 2] if dim > 2 else 0.0
            di = dux * ux + duy * uy + duz * uz
            dj = -(dux * wx + duy * wy + duz * wz)
            if by_volume:
                di *= P[j, ovol]
                dj *= P[i, ovol]
            else:
                di *= mj
                dj *= mi
            to_i = (-mj * pij * cx, -mj * pij * cy, -mj * pij * cz, di)
            to_j = (-mi * pij * ex, -mi * pij * ey, -mi * pij * ez, dj)
            return to_i + to_j

        @njit(inline="always")
        def prepare(P: np.ndarray, i: int) -> None:
            # p/rho^2 and m/rho of every particle once, not once per pair
            P[i, opr] = P[i, op] / (P[i, orho] * P[i, orho])
            P[i, ovol] = P[i, om] / P[i, orho]

        @njit(inline="always")
        def finish(P: np.ndarray, i: int, s: np.ndarray) -> None:
            if by_volume:
                s[drho] = P[i, orho] * s[drho]

        return Physics(pair=pair, prepare=prepare, finish=finish)


class StressDivergence(Formulation):
    """The stress-divergence form of the corrected method (eq. 15, Bonet & Lok 1999).

    .. math::
        \\frac{d\\mathbf v_i}{dt} = -\\frac{1}{\\rho_i}\\sum_j V_j\\, \\boldsymbol\\sigma_j\\, \\mathbf G_{ji}
            - \\sum_j m_j \\Pi_{ij}\\boldsymbol\\gamma_{ij},\\qquad
        \\boldsymbol\\sigma = -p\\mathbf I + \\boldsymbol\\tau,\\qquad
        \\frac{d\\rho_i}{dt} = -\\rho_i \\operatorname{tr}(\\nabla\\mathbf v)_i,\\qquad
        \\frac{d\\mathbf r_i}{dt} = \\mathbf v_i

    with ``grad v_i = sum_j V_j (v_j - v_i) (x) G_ij``. A pair viscosity
    (``monaghan_artificial``) acts along ``gamma_ij = (G_ij - G_ji)/2``, the
    antisymmetric part of the corrected pair gradient (``grad_i W_ij``
    uncorrected), so that it too conserves linear momentum exactly.
    The paper writes ``T = +p I + ...`` in eq. (16); with its sum
    ``+ sum_j V_j T_j grad_r K*(r_j, x_i)`` and the gradient taken with respect
    to the first argument that sign is needed for the pressure to push outwards,
    but it would make the viscous term anti-dissipative. Here the Cauchy
    stress of eq. (2) is used, ``sigma = -p I + tau``, and the sum carries the
    minus sign that makes it the (adjoint) divergence: for uncorrected kernels
    it is ``-(1/rho_i) sum_j V_j p_j grad_i W_ij``, the pressure gradient.

    Conservation (tested): with kernel renormalisation, ``sum_i V_i G_ji = 0`` for
    every ``j``, so ``sum_i m_i dv_i/dt = 0``: linear momentum is conserved to
    round-off. With the gradient correction as well,
    ``sum_i V_i G_ji (x) r_i = I`` and, ``sigma`` being symmetric, the internal
    torques cancel: angular momentum is conserved to round-off. The continuity
    equation is the paper's ``-rho_i sum_j V_j v_j . G_ij`` in difference form,
    which equals it when the kernel is renormalised and is exact for linear
    velocity fields under the gradient correction.

    Energy: the pressure work is ``sum_ij V_i V_j p_j v_i . G_ji`` and the
    internal energy rate ``-sum_ij V_i V_j p_i (v_j - v_i) . G_ij``; their sum is
    ``sum_i V_i p_i v_i . sum_j V_j G_ij``, zero whenever the kernel chain
    reproduces constants (``sum_j V_j G_ij = 0``): the inviscid rates conserve
    energy exactly with kernel renormalisation, not with the plain kernel.
    """

    name = "stress_divergence"
    description = "Stress-divergence (variationally consistent) form of the corrected method (eq. 15)"
    reference = (
        "Bonet & Lok (1999), CMAME 180, 97, doi:10.1016/S0045-7825(99)00051-1; Mosqueira et al. (2002), eq. (15)"
    )

    def fields(self, dim: int) -> Fields:
        return Fields(
            reads=("x", "rho", "m", "p", "gradv"),
            writes=("volume",),
            adds=(FieldSpec("volume", description="m / rho of the last evaluation [m^dim]"),),
        )

    def equations(self, dim: int) -> Equations:
        # the pressure and stress of j act on i along G_ji; a pair viscosity along the antisymmetric
        # gamma_ij; density terms along G_ij. The stress weights (0, V_j / rho_i) with the
        # 'as_written' gradient -G_ji give -(V_j / rho_i) tau_j G_ji, the stress part of eq. (15).
        sums = (Sum("dv", "vector", "v"), Sum("drho", "scalar", "rho", pairs=False))
        return Equations(
            sums=sums, momentum="antisymmetric", stress="as_written", stress_of="neighbour", continuity="evaluation_point"
        )

    def conserves_momentum(self, consistency_order: int | None) -> bool:
        return consistency_order is not None

    def conserves_energy(self, consistency_order: int | None) -> bool:
        return consistency_order is not None

    def compile(self, ctx: FormulationContext) -> Physics:
        dim = ctx.dim
        orho, om, op = ctx.off("rho"), ctx.off("m"), ctx.off("p")
        og, ovol = ctx.off("gradv"), ctx.off("volume")
        drho = ctx.slot("drho")

        @njit(inline="always")
        def pair(P: np.ndarray, i: int, j: int, q: Pair) -> tuple[float, ...]:
            # i: -(V_j/rho_i) sigma_j G_ji with sigma = -p I (the stress tau is the framework's)
            fi = -P[j, ovol] / P[i, orho]
            fj = -P[i, ovol] / P[j, orho]
            pi = P[i, op]
            pj = P[j, op]
            to_i = (fi * (-pj * q.hx), fi * (-pj * q.hy), fi * (-pj * q.hz))
            to_j = (fj * (-pi * q.gx), fj * (-pi * q.gy), fj * (-pi * q.gz))
            return to_i + to_j

        @njit(inline="always")
        def stress_weights(P: np.ndarray, i: int, j: int) -> tuple[float, float]:
            return 0.0, P[j, ovol] / P[i, orho]

        @njit(inline="always")
        def prepare(P: np.ndarray, i: int) -> None:
            # the volume m/rho of every particle once, not once per pair
            P[i, ovol] = P[i, om] / P[i, orho]

        @njit(inline="always")
        def finish(P: np.ndarray, i: int, s: np.ndarray) -> None:
            # drho_i/dt = -rho_i tr(grad v)_i
            div = 0.0
            for a in range(dim):
                div += P[i, og + a * dim + a]
            s[drho] = -P[i, orho] * div

        return Physics(pair=pair, prepare=prepare, finish=finish, stress_weights=stress_weights)


@hookimpl
def sphkit_register(registry: Registry) -> None:
    registry.add(Symmetric)
    registry.add(StressDivergence)
