"""Particle shifting: the particles are moved a little towards a uniform distribution.

The shift of Sun et al. (2017) (the delta-plus-SPH particle shifting technique),
applied as a state correction after every ``every`` steps.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from pydantic import Field

from sphkit import ParamsModel, Registry, hookimpl
from sphkit.contract.components import Fields, FieldSpec, StateCorrection, StateFunction
from sphkit.contract.jit import njit, njit_parallel, prange

if TYPE_CHECKING:
    import numpy as np

    from sphkit.contract.context import CompileContext


class ParticleShiftingParams(ParamsModel):
    every: int = Field(1, ge=1, description="shift every this many steps")
    cfl: float = Field(
        0.2, gt=0.0, le=2.0, allow_inf_nan=False, description="the CFL factor of the shift's prefactor CFL * Ma * (2h)^2"
    )
    mach: float | None = Field(
        None,
        gt=0.0,
        le=1.0,
        allow_inf_nan=False,
        description="Mach number of the prefactor; default: max |v| / c0 of the fluid at the time of the shift",
    )
    R: float = Field(0.2, ge=0.0, le=1.0, allow_inf_nan=False, description="weight of the anti-clustering term")
    n: int = Field(4, ge=1, le=8, description="exponent of the anti-clustering term (W_ij / W(dx))^n")
    max_shift: float = Field(
        0.1, gt=0.0, le=0.5, allow_inf_nan=False, description="largest shift of one application, in units of h"
    )
    surface_lambda: float = Field(
        0.75,
        ge=0.0,
        le=1.0,
        allow_inf_nan=False,
        description="below this smallest eigenvalue of the particle's moment matrix it is at or near a free "
        "surface and shifts only along it",
    )
    free_surface_lambda: float = Field(
        0.0,
        ge=0.0,
        le=1.0,
        allow_inf_nan=False,
        description="below this smallest eigenvalue the particle is on the free surface itself and is not shifted "
        "at all (0: never)",
    )
    correct_fields: bool = Field(
        True, description="carry velocity and density to the shifted position (first-order Taylor expansion)"
    )


class ParticleShifting(StateCorrection):
    """Particle shifting technique of Sun et al. (2017), after every ``every`` steps.

    .. math::
        \\delta\\mathbf r_i = -\\mathrm{CFL}\\,\\mathrm{Ma}\\,(2h)^2 \\sum_j
            \\Big[1 + R\\Big(\\frac{W_{ij}}{W(\\Delta x_i)}\\Big)^n\\Big] \\nabla_i W_{ij}\\, V_j,
        \\qquad \\Delta x_i = V_i^{1/d}

    moves each fluid particle down the gradient of the particle concentration,
    and (the bracket, after Monaghan 2000) away from a neighbour that comes
    closer than the spacing. ``Ma`` is the ``mach`` parameter, or
    ``max |v| / c0`` of the fluid at the time of the shift (so a fluid at rest
    is not shifted).

    Free surface. A particle whose moment matrix
    ``M_i = sum_j V_j grad_i W_ij (x) (r_j - r_i)`` (the identity in the bulk,
    about ``I/2`` at a flat surface) has its smallest eigenvalue ``lambda_i``
    below ``surface_lambda`` is at or near a free surface (Marrone et al.
    2010's indicator); it keeps only the part of the shift along the surface,
    ``(I - n n) delta r``, with ``n`` the direction of ``-sum_j V_j grad_i W_ij``
    (outward). Otherwise the shift would push surface particles out of the
    fluid, where the concentration is lower. With ``free_surface_lambda > 0``
    the particles below that threshold (on the surface itself; 0.55 is Marrone
    et al.'s usual value) are not shifted at all. This is a simplification of
    Sun et al.'s treatment (which also ramps the shift with the distance to the
    surface).

    Walls. Wall particles (dynamic boundary) are neighbours in every sum, so a
    fluid particle next to a wall sees a full support and is not pushed into
    it; they are never shifted themselves. Marker walls (``repulsive_wall``)
    are not in the sums: a particle next to one looks like a surface particle
    and shifts only along the wall.

    Each shift is capped at ``max_shift * h`` (a guard against a sparse
    neighbourhood; sphkit's choice). With ``correct_fields`` the velocity and
    density are carried to the new position, ``phi_i += delta r_i . grad phi_i``
    with ``grad phi_i = sum_j V_j (phi_j - phi_i) grad_i W_ij``. The shift moves
    mass, not momentum: total linear momentum changes by the Taylor terms, at
    second order in the shift.
    """

    name = "particle_shifting"
    description = "particle shifting towards a uniform distribution (delta-plus-SPH), tangential at free surfaces"
    reference = (
        "Sun, Colagrossi, Marrone & Zhang (2017), Comput. Methods Appl. Mech. Engrg. 315, 25-49, "
        "doi:10.1016/j.cma.2016.10.028; Marrone et al. (2010), J. Sci. Comput. 45, 100, doi:10.1007/s10915-010-9344-9"
    )
    Params = ParticleShiftingParams
    params: ParticleShiftingParams

    def fields(self, dim: int) -> Fields:
        return Fields(
            reads=("x", "v", "rho", "m", "kind"),
            writes=("x", "v", "rho", "shift"),
            adds=(
                FieldSpec(
                    "shift",
                    2 * dim + 1,
                    description="the last shift of each particle and the increments of its velocity and density",
                ),
            ),
        )

    def compile(self, ctx: CompileContext) -> StateFunction:
        p = self.params
        dim = ctx.dim
        value, grad_factor, separation = ctx.kernel.value, ctx.kernel.gradient_factor, ctx.separation
        ox, ov, orho, om = ctx.off("x"), ctx.off("v"), ctx.off("rho"), ctx.off("m")
        is_wall = ctx.is_wall
        osh = ctx.off("shift")
        c0 = float(ctx.c0)
        cfl = float(p.cfl)
        fixed_mach = -1.0 if p.mach is None else float(p.mach)
        R, expo = float(p.R), int(p.n)
        max_shift = float(p.max_shift)
        surface_lambda = float(p.surface_lambda)
        free_surface_lambda = float(p.free_surface_lambda)
        correct = bool(p.correct_fields)
        inv_dim = 1.0 / dim

        @njit_parallel
        def apply(P: np.ndarray, offsets: np.ndarray, indices: np.ndarray, kd: np.ndarray, h: float) -> None:
            n = P.shape[0]
            mach = fixed_mach
            if mach < 0.0:
                vmax2 = 0.0
                for i in range(n):
                    if is_wall(P, i):
                        continue
                    s = 0.0
                    for a in range(dim):
                        s += P[i, ov + a] * P[i, ov + a]
                    vmax2 = max(vmax2, s)
                mach = math.sqrt(vmax2) / c0 if c0 > 0.0 else 0.0
            coef = cfl * mach * 4.0 * h * h
            if coef == 0.0:
                return
            # per particle: the shift (dim), and the field increments (dim velocities, density)
            cap = max_shift * h
            for i in prange(n):
                for a in range(2 * dim + 1):
                    P[i, osh + a] = 0.0
                if is_wall(P, i):
                    continue
                w_ref = value((P[i, om] / P[i, orho]) ** inv_dim, h)
                inv_w_ref = 1.0 / w_ref if w_ref > 0.0 else 0.0
                vi0 = P[i, ov]
                vi1 = P[i, ov + 1] if dim > 1 else 0.0
                vi2 = P[i, ov + 2] if dim > 2 else 0.0
                rhoi = P[i, orho]
                # sums: s (shift), g (concentration gradient), M (moment matrix),
                # G (velocity gradient, G[a][b] = d v_a / d x_b), q (density gradient)
                s0 = s1 = s2 = 0.0
                g0 = g1 = g2 = 0.0
                m00 = m01 = m02 = m10 = m11 = m12 = m20 = m21 = m22 = 0.0
                G00 = G01 = G02 = G10 = G11 = G12 = G20 = G21 = G22 = 0.0
                q0 = q1 = q2 = 0.0
                for k in range(offsets[i], offsets[i + 1]):
                    j = indices[k]
                    if j == i:
                        continue
                    rx, ry, rz, r = separation(P, i, j)
                    if r == 0.0:
                        continue
                    vF = grad_factor(r, h) * P[j, om] / P[j, orho]
                    # V_j grad_i W_ij; r_j - r_i = -(rx, ry, rz)
                    e0, e1, e2 = vF * rx, vF * ry, vF * rz
                    f = 1.0 + R * (value(r, h) * inv_w_ref) ** expo
                    s0 += f * e0
                    s1 += f * e1
                    s2 += f * e2
                    g0 += e0
                    g1 += e1
                    g2 += e2
                    m00 -= e0 * rx
                    m01 -= e0 * ry
                    m02 -= e0 * rz
                    m10 -= e1 * rx
                    m11 -= e1 * ry
                    m12 -= e1 * rz
                    m20 -= e2 * rx
                    m21 -= e2 * ry
                    m22 -= e2 * rz
                    if correct:
                        dv0 = P[j, ov] - vi0
                        dv1 = P[j, ov + 1] - vi1 if dim > 1 else 0.0
                        dv2 = P[j, ov + 2] - vi2 if dim > 2 else 0.0
                        G00 += dv0 * e0
                        G01 += dv0 * e1
                        G02 += dv0 * e2
                        G10 += dv1 * e0
                        G11 += dv1 * e1
                        G12 += dv1 * e2
                        G20 += dv2 * e0
                        G21 += dv2 * e1
                        G22 += dv2 * e2
                        drho = P[j, orho] - rhoi
                        q0 += drho * e0
                        q1 += drho * e1
                        q2 += drho * e2
                d0 = -coef * s0
                d1 = -coef * s1
                d2 = -coef * s2
                lam = _smallest_eigenvalue(dim, m00, m01, m02, m10, m11, m12, m20, m21, m22)
                if lam < free_surface_lambda:
                    continue
                if lam < surface_lambda:
                    gn = g0 * g0 + g1 * g1 + g2 * g2
                    if gn > 0.0:
                        dn = (d0 * g0 + d1 * g1 + d2 * g2) / gn
                        d0 -= dn * g0
                        d1 -= dn * g1
                        d2 -= dn * g2
                dd = d0 * d0 + d1 * d1 + d2 * d2
                if dd > cap * cap:
                    scale = cap / math.sqrt(dd)
                    d0 *= scale
                    d1 *= scale
                    d2 *= scale
                P[i, osh] = d0
                if dim > 1:
                    P[i, osh + 1] = d1
                if dim > 2:
                    P[i, osh + 2] = d2
                if correct:
                    P[i, osh + dim] = G00 * d0 + G01 * d1 + G02 * d2
                    if dim > 1:
                        P[i, osh + dim + 1] = G10 * d0 + G11 * d1 + G12 * d2
                    if dim > 2:
                        P[i, osh + dim + 2] = G20 * d0 + G21 * d1 + G22 * d2
                    P[i, osh + 2 * dim] = q0 * d0 + q1 * d1 + q2 * d2
            for i in prange(n):
                for a in range(dim):
                    P[i, ox + a] += P[i, osh + a]
                    P[i, ov + a] += P[i, osh + dim + a]
                P[i, orho] += P[i, osh + 2 * dim]

        return apply


def _smallest_eigenvalue_py(
    dim: int, m00: float, m01: float, m02: float, m10: float, m11: float, m12: float, m20: float, m21: float, m22: float
) -> float:
    """The smallest eigenvalue of the symmetric part of the leading ``dim x dim`` block of ``m``."""
    if dim == 1:
        return m00
    if dim == 2:
        b = 0.5 * (m01 + m10)
        return 0.5 * (m00 + m11) - math.sqrt(0.25 * (m00 - m11) ** 2 + b * b)
    # symmetric 3 x 3: the trigonometric solution of the characteristic cubic
    a01 = 0.5 * (m01 + m10)
    a02 = 0.5 * (m02 + m20)
    a12 = 0.5 * (m12 + m21)
    off = a01 * a01 + a02 * a02 + a12 * a12
    if off == 0.0:
        return min(m00, m11, m22)
    q = (m00 + m11 + m22) / 3.0
    b00, b11, b22 = m00 - q, m11 - q, m22 - q
    pp = math.sqrt((b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * off) / 6.0)
    det = b00 * (b11 * b22 - a12 * a12) - a01 * (a01 * b22 - a12 * a02) + a02 * (a01 * a12 - b11 * a02)
    half = min(1.0, max(-1.0, det / (2.0 * pp**3)))
    return q + 2.0 * pp * math.cos(math.acos(half) / 3.0 + 2.0 * math.pi / 3.0)


_smallest_eigenvalue = njit(inline="always")(_smallest_eigenvalue_py)


@hookimpl
def sphkit_register(registry: Registry) -> None:
    registry.add(ParticleShifting)
