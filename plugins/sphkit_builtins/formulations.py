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

from typing import Literal

from pydantic import Field

from sphkit import ParamsModel, Registry, hookimpl
from sphkit.components import FieldSpec, Fields, Formulation, rate
from sphkit.context import FormulationContext
from sphkit.jit import njit
from sphkit.pairloop import pairwise_loop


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
            writes=(rate("x"), rate("v"), rate("rho"), "p_over_rho2", "volume"),
            adds=(
                FieldSpec("p_over_rho2", description="p / rho^2 of the last evaluation"),
                FieldSpec("volume", description="m / rho of the last evaluation [m^dim]"),
            ),
        )

    def conserves_momentum(self, consistency_order: int | None) -> bool:
        return consistency_order is None or self.params.corrected_pairing == "antisymmetric"

    def conserves_energy(self, consistency_order: int | None) -> bool:
        p = self.params
        matched = (p.continuity_weights, p.momentum_weights) in (("mass", "density_squared"), ("volume", "volume"))
        if consistency_order is None:  # plain kernel: every pairing is G_ij = -G_ji
            return matched
        return matched and p.corrected_pairing == "antisymmetric" and p.continuity_gradient == "momentum"

    def compile(self, ctx: FormulationContext):  # type: ignore[no-untyped-def]
        p = self.params
        dim = ctx.dim
        both, separation, cut = ctx.chain.pair_both, ctx.separation, ctx.cut
        momentum_pair, stress_pair = ctx.momentum_pair, ctx.stress_pair
        continuity_pair, advection_pair = ctx.continuity_pair, ctx.advection_pair
        as_written = p.corrected_pairing == "as_written"
        at_i = p.corrected_pairing == "evaluation_point"
        by_volume = p.continuity_weights == "volume"
        squared = p.momentum_weights == "density_squared"
        continuity_at_i = p.continuity_gradient == "evaluation_point"
        ox, ov, orho, om, op = ctx.off("x"), ctx.off("v"), ctx.off("rho"), ctx.off("m"), ctx.off("p")
        oadv = ctx.off("vstar")
        ou = oadv if p.continuity_velocity == "filtered" else ov

        opr, ovol = ctx.off("p_over_rho2"), ctx.off("volume")

        @njit(inline="always")
        def add_end(sums_of, row, ax, ay, az, d, dd, fx, fy, fz):  # type: ignore[no-untyped-def]
            # one end's sums, row `row` of `sums_of`: dv/dt, the weighted continuity sum, the continuity terms, dx/dt
            sums_of[row, 0] += ax
            sums_of[row, dim] += d
            sums_of[row, dim + 1] += dd
            sums_of[row, dim + 2] += fx
            if dim > 1:
                sums_of[row, 1] += ay
                sums_of[row, dim + 3] += fy
            if dim > 2:
                sums_of[row, 2] += az
                sums_of[row, dim + 4] += fz

        @njit(inline="always")
        def body(P, kd, i, j, rx, ry, rz, r, h, S, T, tj):  # type: ignore[no-untyped-def]
            w, gx, gy, gz, wj, hx, hy, hz = both(kd, i, j, r, rx, ry, rz, h)
            # the momentum equation's pair gradient seen from i (c) and from j (e)
            if at_i:
                cx, cy, cz = gx, gy, gz
                ex, ey, ez = hx, hy, hz
            elif as_written:
                cx, cy, cz = -hx, -hy, -hz
                ex, ey, ez = -gx, -gy, -gz
            else:
                cx, cy, cz = 0.5 * (gx - hx), 0.5 * (gy - hy), 0.5 * (gz - hz)
                ex, ey, ez = -cx, -cy, -cz
            mi = P[i, om]
            mj = P[j, om]
            rho_i = P[i, orho]
            rho_j = P[j, orho]
            if squared:
                pij = P[i, opr] + P[j, opr]
            else:
                pij = (P[i, op] + P[j, op]) / (rho_i * rho_j)
            vix, viy, viz, vjx, vjy, vjz = momentum_pair(i, j, P, rx, ry, rz, r, h, w, cx, cy, cz, wj, ex, ey, ez)
            six, siy, siz, sjx, sjy, sjz = stress_pair(
                i, j, P, mj / (rho_i * rho_i), mj / (rho_j * rho_j), cx, cy, cz,
                mi / (rho_j * rho_j), mi / (rho_i * rho_i), ex, ey, ez,
            )
            # the continuity equation's gradient seen from i (u) and from j (q)
            if continuity_at_i:
                ux, uy, uz = gx, gy, gz
                qx, qy, qz = hx, hy, hz
            else:
                ux, uy, uz = cx, cy, cz
                qx, qy, qz = ex, ey, ez
            dux = P[i, ou] - P[j, ou]
            duy = P[i, ou + 1] - P[j, ou + 1] if dim > 1 else 0.0
            duz = P[i, ou + 2] - P[j, ou + 2] if dim > 2 else 0.0
            di = dux * ux + duy * uy + duz * uz
            dj = -(dux * qx + duy * qy + duz * qz)
            if by_volume:
                di *= P[j, ovol]
                dj *= P[i, ovol]
            else:
                di *= mj
                dj *= mi
            ddi, ddj = continuity_pair(i, j, P, rx, ry, rz, r, h, w, ux, uy, uz, wj, qx, qy, qz)
            fix, fiy, fiz, fjx, fjy, fjz = advection_pair(i, j, P, rx, ry, rz, r, h, w, gx, gy, gz, wj, hx, hy, hz)
            add_end(S, i, -mj * pij * cx + vix + six, -mj * pij * cy + viy + siy, -mj * pij * cz + viz + siz, di, ddi, fix, fiy, fiz)
            add_end(T, tj, -mi * pij * ex + vjx + sjx, -mi * pij * ey + vjy + sjy, -mi * pij * ez + vjz + sjz, dj, ddj, fjx, fjy, fjz)

        @njit(inline="always")
        def prepare(P, i):  # type: ignore[no-untyped-def]
            # p/rho^2 and m/rho of every particle once, not once per pair
            P[i, opr] = P[i, op] / (P[i, orho] * P[i, orho])
            P[i, ovol] = P[i, om] / P[i, orho]

        @njit(inline="always")
        def finish(P, R, kd, i, s, work):  # type: ignore[no-untyped-def]
            for a in range(dim):
                R[i, ov + a] = s[a]
                R[i, ox + a] = P[i, oadv + a] + s[dim + 2 + a]
            R[i, orho] = (P[i, orho] * s[dim] if by_volume else s[dim]) + s[dim + 1]

        rates = pairwise_loop(body, 2 * dim + 2, finish, separation, cut, prepare, approach=ctx.approach)

        return rates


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
            writes=(rate("x"), rate("v"), rate("rho"), "volume"),
            adds=(FieldSpec("volume", description="m / rho of the last evaluation [m^dim]"),),
        )

    def conserves_momentum(self, consistency_order: int | None) -> bool:
        return consistency_order is not None

    def conserves_energy(self, consistency_order: int | None) -> bool:
        return consistency_order is not None

    def compile(self, ctx: FormulationContext):  # type: ignore[no-untyped-def]
        dim = ctx.dim
        both, separation, cut = ctx.chain.pair_both, ctx.separation, ctx.cut
        momentum_pair, stress_pair = ctx.momentum_pair, ctx.stress_pair
        continuity_pair, advection_pair = ctx.continuity_pair, ctx.advection_pair
        ox, ov, orho, om, op = ctx.off("x"), ctx.off("v"), ctx.off("rho"), ctx.off("m"), ctx.off("p")
        og = ctx.off("gradv")
        oadv = ctx.off("vstar")

        ovol = ctx.off("volume")

        @njit(inline="always")
        def add_end(sums_of, row, ax, ay, az, dd, fx, fy, fz):  # type: ignore[no-untyped-def]
            # one end's sums, row `row` of `sums_of`: dv/dt, the continuity terms, dx/dt
            sums_of[row, 0] += ax
            sums_of[row, dim] += dd
            sums_of[row, dim + 1] += fx
            if dim > 1:
                sums_of[row, 1] += ay
                sums_of[row, dim + 2] += fy
            if dim > 2:
                sums_of[row, 2] += az
                sums_of[row, dim + 3] += fz

        @njit(inline="always")
        def body(P, kd, i, j, rx, ry, rz, r, h, S, T, tj):  # type: ignore[no-untyped-def]
            w, gx, gy, gz, wj, hx, hy, hz = both(kd, i, j, r, rx, ry, rz, h)
            # i: -(V_j/rho_i) sigma_j G_ji; j: -(V_i/rho_j) sigma_i G_ij, with sigma = -p I + tau
            tix, tiy, tiz, tjx, tjy, tjz = stress_pair(i, j, P, 0.0, 1.0, hx, hy, hz, 0.0, 1.0, gx, gy, gz)
            pi = P[i, op]
            pj = P[j, op]
            fi = -P[j, ovol] / P[i, orho]
            fj = -P[i, ovol] / P[j, orho]
            cx, cy, cz = 0.5 * (gx - hx), 0.5 * (gy - hy), 0.5 * (gz - hz)
            vix, viy, viz, vjx, vjy, vjz = momentum_pair(i, j, P, rx, ry, rz, r, h, w, cx, cy, cz, wj, -cx, -cy, -cz)
            ddi, ddj = continuity_pair(i, j, P, rx, ry, rz, r, h, w, gx, gy, gz, wj, hx, hy, hz)
            eix, eiy, eiz, ejx, ejy, ejz = advection_pair(i, j, P, rx, ry, rz, r, h, w, gx, gy, gz, wj, hx, hy, hz)
            add_end(
                S, i,
                fi * (-pj * hx + tix) + vix, fi * (-pj * hy + tiy) + viy, fi * (-pj * hz + tiz) + viz,
                ddi, eix, eiy, eiz,
            )
            add_end(
                T, tj,
                fj * (-pi * gx + tjx) + vjx, fj * (-pi * gy + tjy) + vjy, fj * (-pi * gz + tjz) + vjz,
                ddj, ejx, ejy, ejz,
            )

        @njit(inline="always")
        def prepare(P, i):  # type: ignore[no-untyped-def]
            # the volume m/rho of every particle once, not once per pair
            P[i, ovol] = P[i, om] / P[i, orho]

        @njit(inline="always")
        def finish(P, R, kd, i, s, work):  # type: ignore[no-untyped-def]
            div = 0.0
            for a in range(dim):
                div += P[i, og + a * dim + a]
            for a in range(dim):
                R[i, ov + a] = s[a]
                R[i, ox + a] = P[i, oadv + a] + s[dim + 1 + a]
            R[i, orho] = -P[i, orho] * div + s[dim]

        rates = pairwise_loop(body, 2 * dim + 1, finish, separation, cut, prepare, approach=ctx.approach)

        return rates


@hookimpl
def sphkit_register(registry: Registry) -> None:
    registry.add(Symmetric)
    registry.add(StressDivergence)
