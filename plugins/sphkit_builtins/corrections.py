"""Kernel renormalisation, gradient correction (Bonet & Lok 1999) and XSPH (Monaghan 1989).

These are the corrections of Mosqueira et al. (2002), eqs. (10)-(14).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from pydantic import Field

from sphkit import ParamsModel, Registry, hookimpl
from sphkit.numerics.chain import MomentCorrection
from sphkit.contract.components import (
    CorrectionAccumulate,
    CorrectionApply,
    CorrectionFinalize,
    CorrectionFromMoments,
    DensityTerm,
    Fields,
    FieldSpec,
    KernelCorrection,
    ScalarPairTerm,
    StateCorrection,
    StateFunction,
    VectorPairTerm,
    VectorPairTermBoth,
    VelocityFilter,
)
from sphkit.contract.jit import njit_parallel, prange

if TYPE_CHECKING:
    import numpy as np

    from sphkit.contract.context import CompileContext


class KernelRenormalisation(KernelCorrection, MomentCorrection):
    """Shepard renormalisation of the kernel and its gradient (eqs. 11-12).

    .. math::
        K^*_{ij} = \\frac{K_{ij}}{S_i},\\qquad
        \\nabla K^*_{ij} = \\frac{\\nabla K_{ij}}{S_i} - \\frac{K_{ij}\\, \\mathbf g_i}{S_i^2},\\qquad
        S_i = \\sum_j V_j K_{ij},\\quad \\mathbf g_i = \\sum_j V_j \\nabla K_{ij}

    with ``V_j = m_j / rho_j`` and the sums over all neighbours *including i
    itself*. Then ``sum_j V_j K*_ij = 1`` and ``sum_j V_j grad K*_ij = 0`` hold
    to round-off on any particle cloud (zeroth-order consistency), which makes
    the stress-divergence form conserve linear momentum exactly. ``S_i`` is at
    least ``V_i K(0) > 0`` (the self term), so the correction never divides by
    zero. Data per particle: ``1/S_i`` and ``g_i / S_i``.
    """

    name = "kernel_renormalisation"
    description = "Shepard kernel renormalisation: reproduces constants (eqs. 11-12)"
    reference = (
        "Bonet & Lok (1999), CMAME 180, 97-115, doi:10.1016/S0045-7825(99)00051-1; "
        "Mosqueira et al. (2002), eqs. (11)-(12)"
    )
    consistency_order = 0

    def data_width(self, dim: int) -> int:
        return 1 + dim

    def compile(self, dim: int, offset: int) -> tuple[CorrectionAccumulate, CorrectionFinalize, CorrectionApply]:
        o = offset

        def accumulate(acc: np.ndarray, w: float, gx: float, gy: float, gz: float, dx: float, dy: float, dz: float, vj: float) -> None:
            acc[0] += vj * w
            acc[1] += vj * gx
            if dim > 1:
                acc[2] += vj * gy
            if dim > 2:
                acc[3] += vj * gz

        def finalize(acc: np.ndarray, kd: np.ndarray, i: int) -> int:
            inv = 1.0 / acc[0]
            kd[i, o] = inv
            for a in range(dim):
                kd[i, o + 1 + a] = acc[1 + a] * inv
            return 0

        def apply(kd: np.ndarray, i: int, w: float, gx: float, gy: float, gz: float) -> tuple[float, float, float, float]:
            inv = kd[i, o]
            ws = w * inv
            gx = gx * inv - ws * kd[i, o + 1]
            if dim > 1:
                gy = gy * inv - ws * kd[i, o + 2]
            if dim > 2:
                gz = gz * inv - ws * kd[i, o + 3]
            return ws, gx, gy, gz

        return accumulate, finalize, apply

    def compile_moments(self, dim: int) -> CorrectionFromMoments:
        def from_moments(acc: np.ndarray, mom: np.ndarray) -> None:
            for a in range(1 + dim):
                acc[a] = mom[a]  # s and g

        return from_moments


class GradientCorrectionParams(ParamsModel):
    min_rcond: float = Field(
        1e-2,
        gt=0.0,
        lt=1.0,
        allow_inf_nan=False,
        description=(
            "Smallest accepted reciprocal condition number dim/(|M|_F |M^-1|_F) of the "
            "correction matrix; below it the particle keeps its uncorrected gradient"
        ),
    )


class GradientCorrection(KernelCorrection, MomentCorrection):
    """Gradient correction for first-order consistency (eqs. 13-14).

    .. math::
        \\nabla^* K^*_{ij} = \\mathbf L_i \\nabla K^*_{ij},\\qquad
        \\mathbf L_i = \\Big[\\sum_j V_j \\nabla K^*_{ij} \\otimes (\\mathbf r_j - \\mathbf r_i)\\Big]^{-1}

    so that ``sum_j V_j grad* K*_ij (x) (r_j - r_i) = I``: the gradient of any
    linear field, and its divergence, is exact. ``grad K*`` is the gradient as
    corrected by the corrections listed before this one (kernel renormalisation
    in the paper's corrected method). The paper writes ``r_j`` for ``r_j - r_i``
    in eq. (13); the two agree once the kernel is renormalised, and the
    difference form is exact on its own.

    **Singular or ill-conditioned matrices.** Near a free surface the matrix
    loses about half its support but stays well conditioned (about ``I/2`` on a
    flat surface). It becomes singular for a particle with fewer than ``dim``
    neighbours not all in a line, e.g. an isolated or splashed particle. When
    the reciprocal Frobenius condition number ``dim / (|M|_F |M^-1|_F)`` is
    below ``min_rcond`` (or the determinant is zero or not finite), the
    particle keeps ``L_i = I`` (its gradient corrected only by the earlier
    corrections) and is counted as a *fallback*; the run reports the count
    every step. It never produces a NaN.
    """

    name = "gradient_correction"
    description = "Bonet-Lok gradient correction: reproduces linear fields (eqs. 13-14)"
    reference = (
        "Bonet & Lok (1999), CMAME 180, 97-115, doi:10.1016/S0045-7825(99)00051-1; "
        "Mosqueira et al. (2002), eqs. (13)-(14)"
    )
    Params = GradientCorrectionParams
    params: GradientCorrectionParams
    consistency_order = 1
    requires_before = ("kernel_renormalisation",)

    def data_width(self, dim: int) -> int:
        return dim * dim

    def compile(self, dim: int, offset: int) -> tuple[CorrectionAccumulate, CorrectionFinalize, CorrectionApply]:
        o = offset
        min_rcond = float(self.params.min_rcond)

        def accumulate(acc: np.ndarray, w: float, gx: float, gy: float, gz: float, dx: float, dy: float, dz: float, vj: float) -> None:
            # M[a, b] += V_j g_a (r_j - r_i)_b, row-major
            acc[0] += vj * gx * dx
            if dim == 2:
                acc[1] += vj * gx * dy
                acc[2] += vj * gy * dx
                acc[3] += vj * gy * dy
            elif dim == 3:
                acc[1] += vj * gx * dy
                acc[2] += vj * gx * dz
                acc[3] += vj * gy * dx
                acc[4] += vj * gy * dy
                acc[5] += vj * gy * dz
                acc[6] += vj * gz * dx
                acc[7] += vj * gz * dy
                acc[8] += vj * gz * dz

        finalize = _make_inverse(dim, o, min_rcond)

        def apply(kd: np.ndarray, i: int, w: float, gx: float, gy: float, gz: float) -> tuple[float, float, float, float]:
            if dim == 1:
                return w, kd[i, o] * gx, gy, gz
            if dim == 2:
                nx = kd[i, o] * gx + kd[i, o + 1] * gy
                ny = kd[i, o + 2] * gx + kd[i, o + 3] * gy
                return w, nx, ny, gz
            nx = kd[i, o] * gx + kd[i, o + 1] * gy + kd[i, o + 2] * gz
            ny = kd[i, o + 3] * gx + kd[i, o + 4] * gy + kd[i, o + 5] * gz
            nz = kd[i, o + 6] * gx + kd[i, o + 7] * gy + kd[i, o + 8] * gz
            return w, nx, ny, nz

        return accumulate, finalize, apply

    def compile_moments(self, dim: int) -> CorrectionFromMoments:
        def from_moments(acc: np.ndarray, mom: np.ndarray) -> None:
            for a in range(dim):
                for b in range(dim):
                    acc[a * dim + b] = mom[4 + 3 * a + b]  # M = A

        return from_moments


def _make_inverse(dim: int, o: int, min_rcond: float) -> CorrectionFinalize:
    """``finalize`` for the gradient correction: invert M with a condition check."""

    def finalize(acc: np.ndarray, kd: np.ndarray, i: int) -> int:
        # the adjugate is written straight into kd[i, o:], then scaled by 1/det (no scratch array)
        n = dim * dim
        if dim == 1:
            det = acc[0]
            kd[i, o] = 1.0
        elif dim == 2:
            det = acc[0] * acc[3] - acc[1] * acc[2]
            kd[i, o] = acc[3]
            kd[i, o + 1] = -acc[1]
            kd[i, o + 2] = -acc[2]
            kd[i, o + 3] = acc[0]
        else:
            a, b, c = acc[0], acc[1], acc[2]
            d, e, f = acc[3], acc[4], acc[5]
            g, h, k = acc[6], acc[7], acc[8]
            kd[i, o] = e * k - f * h
            kd[i, o + 1] = c * h - b * k
            kd[i, o + 2] = b * f - c * e
            kd[i, o + 3] = f * g - d * k
            kd[i, o + 4] = a * k - c * g
            kd[i, o + 5] = c * d - a * f
            kd[i, o + 6] = d * h - e * g
            kd[i, o + 7] = b * g - a * h
            kd[i, o + 8] = a * e - b * d
            det = a * kd[i, o] + b * kd[i, o + 3] + c * kd[i, o + 6]
        ok = det != 0.0 and math.isfinite(det)
        if ok:
            norm_m = 0.0
            norm_inv = 0.0
            for a in range(n):
                kd[i, o + a] /= det
                norm_m += acc[a] * acc[a]
                norm_inv += kd[i, o + a] * kd[i, o + a]
            rcond = dim / math.sqrt(norm_m * norm_inv)
            ok = math.isfinite(rcond) and rcond >= min_rcond
        if ok:
            return 0
        for a in range(dim):
            for b in range(dim):
                kd[i, o + a * dim + b] = 1.0 if a == b else 0.0
        return 1

    return finalize


class XSPHParams(ParamsModel):
    eps: float = Field(0.5, ge=0.0, le=1.0, allow_inf_nan=False, description="XSPH factor epsilon")


class XSPH(VelocityFilter):
    """XSPH velocity correction (eq. 10).

    .. math::
        \\mathbf v^*_i = \\mathbf v_i + \\epsilon \\sum_j \\frac{m_j}{\\bar\\rho_{ij}}
                         (\\mathbf v_j - \\mathbf v_i)\\, K_{ij},\\qquad
        \\bar\\rho_{ij} = \\tfrac12(\\rho_i + \\rho_j)

    The paper prints ``v_ij = v_i - v_j`` inside the sum, which would push a
    particle *away* from the mean velocity of its neighbours; XSPH smooths, so
    the sign here is ``v_j - v_i`` (Monaghan 1989, 1994), verified by a test that
    the correction lowers the velocity variance of a random field. ``K_ij`` is
    the kernel as corrected by any kernel corrections of the scheme (the plain
    kernel in the paper's standard method).
    """

    name = "xsph"
    description = "XSPH: particles move with a velocity smoothed over their neighbours (eq. 10)"
    reference = (
        "Monaghan (1989), J. Comput. Phys. 82, 1-15, doi:10.1016/0021-9991(89)90032-6; "
        "Monaghan (1994), J. Comput. Phys. 110, 399-406, doi:10.1006/jcph.1994.1034"
    )
    Params = XSPHParams
    params: XSPHParams

    def compile(self, ctx: CompileContext) -> VectorPairTerm:
        eps = float(self.params.eps)
        dim = ctx.dim
        ov, om, orho = ctx.off("v"), ctx.off("m"), ctx.off("rho")

        def delta(
            i: int, j: int, P: np.ndarray, rx: float, ry: float, rz: float, r: float, h: float, w: float, gx: float, gy: float, gz: float
        ) -> tuple[float, float, float]:
            f = eps * P[j, om] * w / (0.5 * (P[i, orho] + P[j, orho]))
            dx = f * (P[j, ov] - P[i, ov])
            dy = f * (P[j, ov + 1] - P[i, ov + 1]) if dim > 1 else 0.0
            dz = f * (P[j, ov + 2] - P[i, ov + 2]) if dim > 2 else 0.0
            return dx, dy, dz

        return delta

    def compile_both(self, ctx: CompileContext) -> VectorPairTermBoth:
        """Both ends of a pair at once (one division by the mean density, shared)."""
        eps = float(self.params.eps)
        dim = ctx.dim
        ov, om, orho = ctx.off("v"), ctx.off("m"), ctx.off("rho")

        def delta(
            i: int, j: int, P: np.ndarray, rx: float, ry: float, rz: float, r: float, h: float,
            wi: float, gx: float, gy: float, gz: float, wj: float, hx: float, hy: float, hz: float,
        ) -> tuple[float, float, float, float, float, float]:
            # the same expression as Monaghan's viscosity, so that a scheme with both divides once
            f = eps * (1.0 / (0.5 * (P[i, orho] + P[j, orho])))
            fi = f * P[j, om] * wi
            fj = f * P[i, om] * wj
            dx = P[j, ov] - P[i, ov]
            dy = P[j, ov + 1] - P[i, ov + 1] if dim > 1 else 0.0
            dz = P[j, ov + 2] - P[i, ov + 2] if dim > 2 else 0.0
            return fi * dx, fi * dy, fi * dz, -fj * dx, -fj * dy, -fj * dz

        return delta




# -- density corrections ---------------------------------------------------------------


class DensityDiffusionParams(ParamsModel):
    delta: float = Field(0.1, ge=0.0, le=1.0, allow_inf_nan=False, description="diffusion coefficient delta")


class DensityDiffusion(DensityTerm):
    """Density diffusion of Molteni & Colagrossi (2009), the first delta-SPH term.

    .. math::
        \\frac{d\\rho_i}{dt} \\mathrel{+}= \\delta\\, h\\, c_0 \\sum_j \\boldsymbol\\psi_{ij}\\cdot
            \\nabla_i W_{ij}\\, V_j,\\qquad
        \\boldsymbol\\psi_{ij} = 2(\\rho_j - \\rho_i)\\frac{\\mathbf r_j - \\mathbf r_i}{|\\mathbf r_{ij}|^2 + 0.01 h^2}

    It damps the high-frequency density noise of weakly compressible SPH. It
    acts only between fluid particles (wall particles are left out, as in
    DualSPHysics), and with gravity it slowly diffuses the hydrostatic density
    gradient (Antuono et al. 2010 add a correction for that, not this term).
    The kernel gradient is the formulation's (corrected when the scheme
    corrects it).
    """

    name = "density_diffusion"
    description = "Molteni-Colagrossi density diffusion (delta-SPH)"
    reference = "Molteni & Colagrossi (2009), Comput. Phys. Commun. 180, 861, doi:10.1016/j.cpc.2008.12.004"
    Params = DensityDiffusionParams
    params: DensityDiffusionParams

    def fields(self, dim: int) -> Fields:
        return Fields(reads=("x", "rho", "m", "kind"))

    def compile(self, ctx: CompileContext) -> ScalarPairTerm:
        coef = 2.0 * float(self.params.delta) * float(ctx.c0)
        orho, om = ctx.off("rho"), ctx.off("m")
        is_wall = ctx.is_wall

        def term(
            i: int, j: int, P: np.ndarray, rx: float, ry: float, rz: float, r: float, h: float, w: float, gx: float, gy: float, gz: float
        ) -> float:
            if is_wall(P, i) or is_wall(P, j):
                return 0.0
            # (r_j - r_i) . G = -(r_ij . G)
            rg = -(rx * gx + ry * gy + rz * gz)
            return coef * h * (P[j, orho] - P[i, orho]) * rg / (r * r + 0.01 * h * h) * P[j, om] / P[j, orho]

        return term


class ShepardParams(ParamsModel):
    every: int = Field(30, ge=1, description="re-initialise every this many steps")


class ShepardReinit(StateCorrection):
    """Shepard re-initialisation of the density every ``every`` steps.

    .. math::
        \\rho_i \\leftarrow \\frac{\\sum_j m_j W_{ij}}{\\sum_j \\frac{m_j}{\\rho_j} W_{ij}}

    over all neighbours (self included, walls included as neighbours), for the
    fluid particles; all densities are updated at once from the old ones. It
    removes accumulated density noise of the continuity equation (Colagrossi &
    Landrini 2003).
    """

    name = "shepard_reinit"
    description = "Shepard (zeroth-order) density re-initialisation every k steps"
    reference = "Colagrossi & Landrini (2003), J. Comput. Phys. 191, 448, doi:10.1016/S0021-9991(03)00324-3"
    Params = ShepardParams

    def fields(self, dim: int) -> Fields:
        return Fields(
            reads=("x", "rho", "m", "kind"),
            writes=("rho", "rho_shepard"),
            adds=(FieldSpec("rho_shepard", description="Shepard-filtered density, before it replaces rho [kg/m^dim]"),),
        )

    def compile(self, ctx: CompileContext) -> StateFunction:
        value, separation, is_wall = ctx.kernel.value, ctx.separation, ctx.is_wall
        orho, om, os_ = ctx.off("rho"), ctx.off("m"), ctx.off("rho_shepard")

        @njit_parallel
        def apply(P: np.ndarray, offsets: np.ndarray, indices: np.ndarray, kd: np.ndarray, h: float) -> None:
            n = P.shape[0]
            for i in prange(n):
                num = 0.0
                den = 0.0
                for k in range(offsets[i], offsets[i + 1]):
                    j = indices[k]
                    _rx, _ry, _rz, r = separation(P, i, j)
                    w = value(r, h)
                    num += P[j, om] * w
                    den += P[j, om] / P[j, orho] * w
                P[i, os_] = num / den if den > 0.0 else P[i, orho]
            for i in prange(n):
                if not is_wall(P, i):
                    P[i, orho] = P[i, os_]

        return apply


@hookimpl
def sphkit_register(registry: Registry) -> None:
    for cls in (KernelRenormalisation, GradientCorrection, XSPH, DensityDiffusion, ShepardReinit):
        registry.add(cls)
