"""A gather-loop reference of the symmetric formulation, for checking pair-once loops.

The built-in ``symmetric`` formulation visits every pair once
(:func:`sphkit.pairloop.pairwise_loop`) and uses the two-sided forms of the scheme's
pair terms (``ctx.momentum_pair`` and the others): a component's own two-sided form,
or its one-sided term called from both ends. :class:`GatherReference` evaluates the
same equations the plain way, every particle summing over all its neighbours with the
one-sided terms. The conformance kit holds the two to the same rates to round-off,
which checks a component's two-sided form against its one-sided one.
"""

from __future__ import annotations

from typing import Any

from sphkit.components import Fields, Formulation
from sphkit.context import FormulationContext
from sphkit.jit import njit_parallel, prange


class GatherReference(Formulation):
    """The gather form of a formulation with the symmetric formulation's parameters
    (``continuity_weights``, ``continuity_velocity``, ``corrected_pairing``,
    ``continuity_gradient``, ``momentum_weights``)."""

    name = "gather_reference"
    description = "gather-loop reference of the symmetric formulation (testing only)"

    def __init__(self, symmetric: Formulation) -> None:
        self.of = symmetric
        self.params = symmetric.params

    def fields(self, dim: int) -> Fields:
        return self.of.fields(dim)

    def conserves_momentum(self, consistency_order: int | None) -> bool:
        return self.of.conserves_momentum(consistency_order)

    def conserves_energy(self, consistency_order: int | None) -> bool:
        return self.of.conserves_energy(consistency_order)

    def compile(self, ctx: FormulationContext) -> Any:
        return gather_symmetric(ctx, self.params)


def gather_symmetric(ctx: FormulationContext, p: Any) -> Any:
    """``rates(P, R, offsets, indices, kd, h)`` of eq. (8) with the parameters ``p``, as a
    gather loop over the one-sided pair terms."""
    dim = ctx.dim
    both, separation, cut = ctx.chain.pair_both, ctx.separation, ctx.cut
    momentum_term, stress_term = ctx.momentum_term, ctx.stress_term
    continuity_term, advection_term = ctx.continuity_term, ctx.advection_term
    as_written = p.corrected_pairing == "as_written"
    at_i = p.corrected_pairing == "evaluation_point"
    by_volume = p.continuity_weights == "volume"
    squared = p.momentum_weights == "density_squared"
    continuity_at_i = p.continuity_gradient == "evaluation_point"
    ox, ov, orho, om, op = ctx.off("x"), ctx.off("v"), ctx.off("rho"), ctx.off("m"), ctx.off("p")
    oadv = ctx.off("vstar")
    ou = oadv if p.continuity_velocity == "filtered" else ov
    opr, ovol = ctx.off("p_over_rho2"), ctx.off("volume")

    @njit_parallel
    def rates(P, R, offsets, indices, kd, h):  # type: ignore[no-untyped-def]
        n = P.shape[0]
        for i in prange(n):
            P[i, opr] = P[i, op] / (P[i, orho] * P[i, orho])
            P[i, ovol] = P[i, om] / P[i, orho]
        for i in prange(n):
            rho_i = P[i, orho]
            pi = P[i, opr]
            dd = 0.0
            fx = -0.0
            fy = -0.0
            fz = -0.0
            ax = 0.0
            ay = 0.0
            az = 0.0
            drho = 0.0
            for k in range(offsets[i], offsets[i + 1]):
                j = indices[k]
                rx, ry, rz, r = separation(P, i, j)
                if r >= cut * h:
                    continue
                w, gx, gy, gz, _wj, hx, hy, hz = both(kd, i, j, r, rx, ry, rz, h)
                if at_i:
                    cx, cy, cz = gx, gy, gz
                elif as_written:
                    cx, cy, cz = -hx, -hy, -hz
                else:
                    cx, cy, cz = 0.5 * (gx - hx), 0.5 * (gy - hy), 0.5 * (gz - hz)
                mj = P[j, om]
                rho_j = P[j, orho]
                if squared:
                    coef = mj * (pi + P[j, opr])
                else:
                    coef = mj * (P[i, op] + P[j, op]) / (rho_i * rho_j)
                ax -= coef * cx
                ay -= coef * cy
                az -= coef * cz
                vx, vy, vz = momentum_term(i, j, P, rx, ry, rz, r, h, w, cx, cy, cz)
                sx, sy, sz = stress_term(i, j, P, mj / (rho_i * rho_i), mj / (rho_j * rho_j), cx, cy, cz)
                ax += vx + sx
                ay += vy + sy
                az += vz + sz
                if continuity_at_i:
                    ux, uy, uz = gx, gy, gz
                else:
                    ux, uy, uz = cx, cy, cz
                du = (P[i, ou] - P[j, ou]) * ux
                if dim > 1:
                    du += (P[i, ou + 1] - P[j, ou + 1]) * uy
                if dim > 2:
                    du += (P[i, ou + 2] - P[j, ou + 2]) * uz
                drho += (P[j, ovol] if by_volume else mj) * du
                dd += continuity_term(i, j, P, rx, ry, rz, r, h, w, ux, uy, uz)
                ex, ey, ez = advection_term(i, j, P, rx, ry, rz, r, h, w, gx, gy, gz)
                fx += ex
                fy += ey
                fz += ez
            R[i, ov] = ax
            if dim > 1:
                R[i, ov + 1] = ay
            if dim > 2:
                R[i, ov + 2] = az
            R[i, orho] = (rho_i * drho if by_volume else drho) + dd
            R[i, ox] = P[i, oadv] + fx
            if dim > 1:
                R[i, ox + 1] = P[i, oadv + 1] + fy
            if dim > 2:
                R[i, ox + 2] = P[i, oadv + 2] + fz

    return rates
