"""Solid walls and body forces: dynamic boundary particles (Crespo et al. 2007), the
generalised wall of Adami, Hu & Adams (2012) with its no-slip velocity, the
repulsive-force wall of Monaghan & Kajtar (2009), and gravity."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Literal

import numpy as np
from pydantic import Field

from sphkit import ParamsModel, Registry, hookimpl
from sphkit.contract.components import (
    BodyForce,
    EosState,
    Fields,
    FieldSpec,
    ForceBoundary,
    MarkerForce,
    MarkerPotential,
    ParticleBoundary,
    PostStepFunction,
    WallStateFunction,
)
from sphkit.contract.jit import njit, njit_parallel, prange

if TYPE_CHECKING:
    from sphkit.contract.context import CompileContext


class DynamicBoundaryParams(ParamsModel):
    density_floor: bool = Field(
        True, description="keep wall densities >= rho0 (no suction that would glue fluid to a wall)"
    )


class DynamicBoundary(ParticleBoundary):
    """Dynamic boundary particles (Crespo, Gómez-Gesteira & Dalrymple 2007).

    Wall particles are SPH particles like the fluid's — in every kernel sum,
    so near a wall the fluid sees a full support — but fixed in place (or moved
    by the scene): the assembly zeroes their position and velocity rates. Their
    density follows the continuity equation and their pressure, from the same
    EOS, repels fluid that approaches. With ``density_floor`` the wall density
    is kept at least ``rho0`` after each step, as DualSPHysics does.

    With the kernel corrections of the paper, wall particles count as
    neighbours like any other: kernel renormalisation and the gradient
    correction of a fluid particle next to a wall use the wall particles'
    volumes, so the correction matrix is well conditioned there; a *free
    surface* particle has no such neighbours and keeps half a support (see
    ``gradient_correction`` for its fallback).
    """

    name = "dynamic_boundary"
    description = "Dynamic boundary particles: fixed wall particles with density from continuity"
    reference = "Crespo, Gómez-Gesteira & Dalrymple (2007), CMC 5, 173, doi:10.3970/cmc.2007.005.173"
    Params = DynamicBoundaryParams
    params: DynamicBoundaryParams

    def fields(self, dim: int) -> Fields:
        if not self.params.density_floor:
            return Fields()
        return Fields(reads=("rho", "kind"), writes=("rho",))

    def post_step(self, ctx: CompileContext) -> PostStepFunction | None:
        if not self.params.density_floor:
            return None
        orho, is_wall = ctx.off("rho"), ctx.is_wall
        rho0 = float(ctx.rho0)

        def fix(P: np.ndarray) -> None:
            for i in range(P.shape[0]):
                if is_wall(P, i) and P[i, orho] < rho0:
                    P[i, orho] = rho0

        return fix


#: The field in which a ``no_slip_fit`` wall particle keeps its fitted velocity gradient.
WALL_GRADIENT = "wall_gradient"


class GeneralisedWallParams(ParamsModel):
    velocity: Literal["no_slip", "no_slip_fit", "free_slip"] = Field(
        "no_slip",
        description="'no_slip': the wall particles carry 2 v_wall - v~ with v~ the fluid's Shepard average "
        "around them (Adami et al.); 'no_slip_fit': along the wall they carry v_wall + B (x_w - s_w), the "
        "linear continuation through v_wall on the wall surface (s_w the nearest surface point, which the "
        "scene must give) with the gradient B fitted to the fluid neighbours, exact for a linear profile, "
        "and across it Adami's reflection; "
        "'free_slip': they carry v~ along the wall and its approach reflected across it (no shear "
        "from the wall, no flow through it)",
    )
    newton_steps: int = Field(
        4, ge=1, le=50, description="Newton steps that invert the EOS for the wall density (one suffices for a linear EOS)"
    )


class GeneralisedWall(ParticleBoundary):
    """Generalised wall boundary condition of Adami, Hu & Adams (2012), with a
    no-slip velocity exact for linear profiles as an option.

    Wall particles sit in every SPH sum, as dynamic boundary particles do, but
    their state is not their own: at the start of every rate evaluation each
    wall particle ``w`` takes it from its fluid neighbours ``f``, with the plain
    kernel ``W_wf`` as weight:

    .. math::
        p_w = \\frac{\\sum_f p_f W_{wf} + \\mathbf g\\cdot\\sum_f \\rho_f \\mathbf r_{wf} W_{wf}}{\\sum_f W_{wf}},
        \\qquad \\tilde{\\mathbf v}_w = \\frac{\\sum_f \\mathbf v_f W_{wf}}{\\sum_f W_{wf}},
        \\qquad \\mathbf v_w = 2\\,\\mathbf v^{wall}_w - \\tilde{\\mathbf v}_w

    with ``r_wf = x_w - x_f`` and ``g`` the scheme's body force (the walls do not
    accelerate: a lid or a plate slides at a constant velocity ``v^wall``, which
    the scene prescribes). The pressure makes still water press on the walls
    hydrostatically; the density is the EOS's inverse at ``p_w`` (Newton's
    method with ``dp/drho = c^2``), so that the pair terms that read ``rho_w``
    see a consistent wall. Every pair term sees the velocity: the viscous
    term's shear (Morris, the Monaghan term on all pairs, the velocity gradient
    of a Newtonian stress) and the continuity equation's normal velocity,
    which turns an approaching fluid particle into an approaching wall.

    The Shepard velocity ``v~`` is the fluid's velocity at the mean position
    of the wall particle's fluid neighbours, a spacing or two inside the fluid,
    not at its mirror image: along a shear profile ``u = s y`` the wall
    particles carry ``-s y_bar`` instead of ``-s d`` (``d`` their depth below
    the wall), so the no-slip point lies below the wall (a slip length of
    order ``h``). ``velocity: no_slip_fit`` removes that error: with the
    nearest point ``s_w`` of the wall surface, which the scene gives
    (``Walls.surface``), each velocity component is the least-squares line
    through ``v_wall`` at ``s_w``,

    .. math::
        \\mathbf v_w = \\mathbf v^{wall}_w + \\mathbf B_w (\\mathbf x_w - \\mathbf s_w),\\qquad
        \\mathbf B_w = \\arg\\min \\sum_f W_{wf}\\,
            \\big|\\mathbf v_f - \\mathbf v^{wall}_w - \\mathbf B (\\mathbf x_f - \\mathbf s_w)\\big|^2,

    exact for any linear profile through the wall's velocity (one row of fluid
    neighbours suffices: the value at ``s_w`` is fixed), for the components
    along the wall; the component across it, along ``n = (x_w - s_w)/|x_w - s_w|``,
    is Adami et al.'s reflection ``(2 v^wall - v~) . n``. The line alone does
    not hold the fluid off the wall where the profile is not linear: in the
    lid-driven cavity's top corners it continued a fluid particle's approach
    into the lid (``dv_n/dn`` of either sign there), and one passed through it by
    ``t = 2.1 L/U``. Where the fit is singular (fewer fluid neighbours than
    dimensions) the Shepard form is used. ``free_slip`` gives the walls ``v~``
    with its component towards the wall reflected (the normal from the wall
    particle away from the mean of its fluid neighbours): no shear from the
    wall and no flow through it (the conformance kit caught the first version,
    ``v~`` itself, letting an approaching fluid through uncompressed).

    A wall particle with no fluid neighbour keeps the background pressure
    (the EOS at ``rho0``) and the wall's velocity. Wall particles keep their
    positions; their density's own rate is unused (it is reset every
    evaluation). Use as many rows of wall particles as the kernel's support
    reaches (three at ``h = 1.3 dx`` with the cubic spline; four leave a margin
    for the walls' own velocity gradients).
    """

    name = "generalised_wall"
    description = "Adami-Hu-Adams generalised wall: pressure extrapolated from the fluid, no-slip or free-slip velocity"
    reference = "Adami, Hu & Adams (2012), J. Comput. Phys. 231, 7057, doi:10.1016/j.jcp.2012.05.005"
    Params = GeneralisedWallParams
    params: GeneralisedWallParams
    examples = ({}, {"velocity": "free_slip"}, {"velocity": "no_slip_fit"})

    def fields(self, dim: int) -> Fields:
        reads = ("x", "v", "rho", "p", "kind", "vwall", "xwall")
        if self.params.velocity != "no_slip_fit":
            return Fields(reads=reads, writes=("p", "c", "rho", "v", "x"))
        spec = FieldSpec(
            WALL_GRADIENT,
            "tensor",
            description="the velocity gradient a no-slip wall particle continues the fluid with, row-major [1/s]",
        )
        return Fields(reads=(*reads, "wall_offset"), writes=("p", "c", "rho", "v", "x", WALL_GRADIENT), adds=(spec,))

    def post_step_fields(self, dim: int) -> Fields:
        return Fields(reads=("kind", "xwall"), writes=("x",))

    def post_step(self, ctx: CompileContext) -> PostStepFunction:
        """The wall particles back at their places. An integrator moves a particle with
        its velocity less the position rate's deficit, taken at the step's evaluation;
        a wall particle's velocity changes between evaluations (it is the fluid's,
        reflected), so the two no longer cancel and the wall would creep."""
        ox, oxw, dim, is_wall = ctx.off("x"), ctx.off("xwall"), ctx.dim, ctx.is_wall

        def anchor(P: np.ndarray) -> None:
            for i in range(P.shape[0]):
                if is_wall(P, i):
                    for a in range(dim):
                        P[i, ox + a] = P[i, oxw + a]

        return anchor

    def slip(self) -> Literal["no_slip", "free_slip"]:
        return "free_slip" if self.params.velocity == "free_slip" else "no_slip"

    def compile_wall_state(
        self, ctx: CompileContext, gravity: tuple[float, float, float], eos_state: EosState
    ) -> WallStateFunction:
        gx, gy, gz = (float(a) for a in gravity)
        dim, cut = ctx.dim, ctx.cut
        value, separation, is_wall = ctx.kernel.value, ctx.separation, ctx.is_wall
        ov, orho, op, oc, ovw = ctx.off("v"), ctx.off("rho"), ctx.off("p"), ctx.off("c"), ctx.off("vwall")
        mode = ("no_slip", "no_slip_fit", "free_slip").index(self.params.velocity)
        oe = ctx.off("wall_offset") if mode == 1 else ov  # (unused unless fitting)
        og = ctx.off(WALL_GRADIENT) if mode == 1 else ov
        steps = int(self.params.newton_steps)
        rho0 = float(ctx.rho0)
        p_rest = float(eos_state(rho0)[0])

        @njit(inline="always")
        def density_at(p: float, rho: float) -> float:
            """The EOS's inverse at ``p`` by Newton's method from ``rho`` (dp/drho = c^2)."""
            for _ in range(steps):
                q, c = eos_state(rho)
                if c <= 0.0:
                    break
                step = (q - p) / (c * c)
                rho -= step
                if rho <= 0.0:
                    rho = 1e-3 * rho0
                if abs(step) <= 1e-14 * rho:
                    break
            return rho

        @njit_parallel
        def from_fluid(P: np.ndarray, offsets: np.ndarray, indices: np.ndarray, h: float) -> None:
            for i in prange(P.shape[0]):
                if not is_wall(P, i):
                    continue
                sw = 0.0
                sp = 0.0
                sg = 0.0
                sv = np.zeros(3)
                sr = np.zeros(3)  # sum w (x_w - x_f): out of the fluid, into the wall
                M = np.zeros((3, 3))
                b = np.zeros((3, 3))  # b[a] = sum w (v_a - vwall_a) delta
                e = np.zeros(3)
                if mode == 1:
                    for a in range(dim):
                        e[a] = P[i, oe + a]
                for k in range(offsets[i], offsets[i + 1]):
                    j = indices[k]
                    if is_wall(P, j):
                        continue
                    rx, ry, rz, r = separation(P, i, j)
                    if r >= cut * h:
                        continue
                    w = value(r, h)
                    sw += w
                    sp += P[j, op] * w
                    sg += P[j, orho] * (gx * rx + gy * ry + gz * rz) * w
                    for a in range(dim):
                        sv[a] += P[j, ov + a] * w
                    sr[0] += w * rx
                    sr[1] += w * ry
                    sr[2] += w * rz
                    if mode == 1:
                        # delta = x_f - s_w = (x_f - x_w) + (x_w - s_w)
                        d0 = e[0] - rx
                        d1 = e[1] - ry
                        d2 = e[2] - rz
                        for a in range(dim):
                            du = w * (P[j, ov + a] - P[i, ovw + a])
                            b[a, 0] += du * d0
                            b[a, 1] += du * d1
                            b[a, 2] += du * d2
                        M[0, 0] += w * d0 * d0
                        M[0, 1] += w * d0 * d1
                        M[1, 1] += w * d1 * d1
                        M[0, 2] += w * d0 * d2
                        M[1, 2] += w * d1 * d2
                        M[2, 2] += w * d2 * d2
                if sw > 0.0:
                    p = (sp + sg) / sw
                    for a in range(dim):
                        sv[a] /= sw
                else:
                    p = p_rest
                    for a in range(dim):
                        sv[a] = P[i, ovw + a]
                rho = density_at(p, P[i, orho])
                P[i, orho] = rho
                P[i, op], P[i, oc] = eos_state(rho)
                fitted = False
                if mode == 1 and sw > 0.0:
                    M[1, 0] = M[0, 1]
                    M[2, 0] = M[0, 2]
                    M[2, 1] = M[1, 2]
                    if dim < 3:
                        M[2, 2] = 1.0
                    if dim < 2:
                        M[1, 1] = 1.0
                    scale = M[0, 0] + M[1, 1] + M[2, 2]
                    det = np.linalg.det(M)
                    depth = np.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
                    if scale > 0.0 and det > 1e-8 * scale * scale * scale and depth > 0.0:
                        inv = np.linalg.inv(M)
                        fit = np.zeros(3)
                        for a in range(dim):
                            grad = inv @ b[a]
                            fit[a] = P[i, ovw + a] + grad[0] * e[0] + grad[1] * e[1] + grad[2] * e[2]
                            for c in range(dim):
                                P[i, og + a * dim + c] = grad[c]
                        # the line along the wall (the shear); across it, Adami's reflection of
                        # the fluid's mean normal velocity, which holds the fluid off the wall
                        # wherever the profile is not linear (a corner)
                        fn = 0.0
                        sn = 0.0
                        for a in range(dim):
                            fn += fit[a] * e[a] / depth
                            sn += (2.0 * P[i, ovw + a] - sv[a]) * e[a] / depth
                        for a in range(dim):
                            P[i, ov + a] = fit[a] + (sn - fn) * e[a] / depth
                        fitted = True
                if mode == 1 and not fitted:
                    P[i, og] = np.nan  # no fit here: the second pass takes the neighbours'
                if not fitted and mode == 2:
                    # free slip: the fluid's velocity along the wall, its approach reflected
                    # (the normal from the wall particle away from its fluid neighbours)
                    norm = np.sqrt(sr[0] * sr[0] + sr[1] * sr[1] + sr[2] * sr[2])
                    vn = 0.0
                    if norm > 0.0:
                        for a in range(dim):
                            vn += (sv[a] - P[i, ovw + a]) * sr[a] / norm
                    for a in range(dim):
                        P[i, ov + a] = sv[a] - (2.0 * vn * sr[a] / norm if norm > 0.0 else 0.0)
                elif not fitted:
                    for a in range(dim):
                        P[i, ov + a] = 2.0 * P[i, ovw + a] - sv[a]

        @njit_parallel
        def deeper(P: np.ndarray, offsets: np.ndarray, indices: np.ndarray, h: float) -> None:
            """Wall particles without a fit (too deep for fluid neighbours, or singular)
            continue the fluid with the kernel-weighted mean gradient of the wall
            neighbours that have one, so every row the kernel reaches is on the line."""
            for i in prange(P.shape[0]):
                if not is_wall(P, i) or P[i, og] == P[i, og]:
                    continue
                sw = 0.0
                grad = np.zeros(9)
                for k in range(offsets[i], offsets[i + 1]):
                    j = indices[k]
                    if not is_wall(P, j) or P[j, og] != P[j, og]:
                        continue
                    _rx, _ry, _rz, r = separation(P, i, j)
                    if r >= cut * h:
                        continue
                    w = value(r, h)
                    sw += w
                    for c in range(dim * dim):
                        grad[c] += w * P[j, og + c]
                if sw <= 0.0:
                    continue
                for a in range(dim):
                    va = P[i, ovw + a]
                    for c in range(dim):
                        va += grad[a * dim + c] / sw * P[i, oe + c]
                    P[i, ov + a] = va

        def update(P: np.ndarray, offsets: np.ndarray, indices: np.ndarray, h: float) -> None:
            from_fluid(P, offsets, indices, h)
            if mode == 1:
                deeper(P, offsets, indices, h)

        return update


class RepulsiveWallParams(ParamsModel):
    strength: float = Field(
        0.05,
        gt=0.0,
        allow_inf_nan=False,
        description="K / c0^2: the force scale K = strength * c0^2 [m^2/s^2]",
    )
    damping: float = Field(
        0.0,
        ge=0.0,
        allow_inf_nan=False,
        description="zeta: a dashpot along each fluid-marker line, -zeta (c0/h) (v.e) e w(q) (per marker, "
        "with the force's mass and spacing factors), that takes out the normal motion a force wall "
        "cannot dissipate; 0 = none",
    )


class RepulsiveWall(ForceBoundary):
    """Repulsive boundary force of Monaghan & Kajtar (2009), with an optional dashpot.

    Wall markers take no part in the SPH sums; each pushes a fluid particle
    ``i`` within ``2h`` away along the separation:

    .. math::
        \\mathbf f_{ik} = \\frac{K}{\\beta}\\, \\frac{\\mathbf r_{ik}}{r_{ik}^2}\\,
            w\\!\\left(\\frac{r_{ik}}{2h}\\right) \\frac{2 m_k}{m_i + m_k}
            \\;-\\; \\zeta\\,\\frac{c_0}{h}\\,\\frac{2 m_k}{\\beta (m_i + m_k)}\\,
            w\\!\\left(\\frac{r_{ik}}{2h}\\right)(\\mathbf v_i\\cdot\\mathbf e_{ik})\\,\\mathbf e_{ik},
        \\qquad w(q) = (1 + 3q)(1 - q)^3,

    with ``beta`` the ratio of the fluid to the marker spacing,
    ``K = strength * c0^2`` and ``e_ik = r_ik / r_ik``. The second term
    (``damping``, ``zeta``; none by default) is a dashpot along each
    fluid–marker line: it removes the normal motion a force wall otherwise
    reflects without loss. It has no potential; ``potential`` is the first
    term's, so the energy accounting sees the dashpot's work as a loss.

    What it cannot do: hold still water still. The markers are not in the
    fluid's sums, so the support of a particle next to the wall is cut and its
    pressure term lacks the push of the missing neighbours, about
    ``2 p_i / rho_i`` times the missing part of ``sum_j V_j grad W_ij``, over
    two to three rows. That deficit grows with the pressure; the force depends
    on the distance only, so no strength balances it along a wall. At
    ``dx = H/40`` and ``t = 0``, with ``strength: 0.002`` the net acceleration
    is 26 g towards the floor on the bottom row (4 g on the second, which the
    markers hardly reach) and, along a side wall, from 19 g towards the wall
    at the bottom to 9 g away from it at the surface; ``strength: 0.01`` turns
    them into 13 g up and up to 49 g away from the side walls. The water
    rearranges at the start: in the hydrostatic tank (``studies/hydrostatic_tank.yaml``,
    ``H/40``, ``strength: 0.01``, to 2 s) the bottom pressure then swings
    between -46 % and +58 % of ``rho0 g H`` after 0.5 s without damping, with
    speeds up to 0.5 ``sqrt(g H)``; with ``damping: 2`` it stays between +3 %
    and +6 % (speeds up to 0.07 ``sqrt(g H)``), and in both 36-66 particles
    end up more than ``dx`` above the initial surface (``docs/hard_cases.md``
    has the table). Markers
    that also push with the fluid particle's (hydrostatically extrapolated)
    pressure remove the deficit at ``t = 0`` (to 0.01 g) but make the wall
    unstable: the markers are not in the continuity equation, so a particle
    that approaches the wall gains no pressure, and the total energy grew by
    5-6 % within 0.03-0.07 s at ``H/20``; that variant is not offered. Use
    ``dynamic_boundary`` for water at rest; this wall suits flows where the
    pressure next to the wall is small or short-lived (impacts, splashes).
    Kernel corrections act next to the wall as at a free surface.
    """

    name = "repulsive_wall"
    description = "Monaghan-Kajtar repulsive boundary force from wall markers"
    reference = "Monaghan & Kajtar (2009), Comput. Phys. Commun. 180, 1811, doi:10.1016/j.cpc.2009.05.008"
    Params = RepulsiveWallParams
    params: RepulsiveWallParams
    examples = ({}, {"strength": 0.01, "damping": 0.5})

    def fields(self, dim: int) -> Fields:
        return Fields(reads=("v",)) if self.params.damping > 0.0 else Fields()

    def compile_force(self, ctx: CompileContext) -> MarkerForce:
        K = float(self.params.strength) * float(ctx.c0) ** 2
        damped = self.params.damping > 0.0
        zeta_c0 = float(self.params.damping) * float(ctx.c0)
        dim = ctx.dim
        om, ov = ctx.off("m"), ctx.off("v")

        def accel(
            i: int, k: int, P: np.ndarray, rx: float, ry: float, rz: float, r: float, h: float, W: np.ndarray
        ) -> tuple[float, float, float]:
            q = r / (2.0 * h)
            if q >= 1.0 or r <= 0.0:
                return 0.0, 0.0, 0.0
            mk = W[k, dim]
            scale = 2.0 * mk / (P[i, om] + mk) / W[k, dim + 1]
            t = 1.0 - q
            wq = (1.0 + 3.0 * q) * t * t * t
            f = K * scale * wq / (r * r)
            if damped:
                # normal velocity of the fluid particle towards (< 0) or away from the marker
                vn = P[i, ov] * rx
                if dim > 1:
                    vn += P[i, ov + 1] * ry
                if dim > 2:
                    vn += P[i, ov + 2] * rz
                f -= zeta_c0 / h * scale * wq * vn / (r * r)
            return f * rx, f * ry, f * rz

        return accel

    def potential(self, ctx: CompileContext) -> MarkerPotential:
        """``phi = A [-ln q - 13/12 + 3 q^2 - 8/3 q^3 + 3/4 q^4]`` for ``q = r/2h < 1``, with
        ``A = K/beta 2 m_k/(m_i + m_k)``: the integral of the force magnitude from ``r`` to
        ``2h``, since ``(1 + 3q)(1 - q)^3 / q = 1/q - 6q + 8q^2 - 3q^3``."""
        K = float(self.params.strength) * float(ctx.c0) ** 2
        dim = ctx.dim
        om = ctx.off("m")

        def phi(i: int, k: int, P: np.ndarray, r: float, h: float, W: np.ndarray) -> float:
            q = r / (2.0 * h)
            if q >= 1.0 or r <= 0.0:
                return 0.0
            mk = W[k, dim]
            A = K / W[k, dim + 1] * 2.0 * mk / (P[i, om] + mk)
            return A * (-math.log(q) - 13.0 / 12.0 + q * q * (3.0 - q * (8.0 / 3.0 - 0.75 * q)))

        return phi

    def marker_range(self, h: float) -> float:
        return 2.0 * h


class GravityParams(ParamsModel):
    g: tuple[float, ...] = Field(
        (0.0, -9.81), min_length=1, max_length=3, description="acceleration vector [m/s^2], one entry per dimension"
    )


class Gravity(BodyForce):
    """A uniform gravitational acceleration on the fluid particles."""

    name = "gravity"
    description = "Uniform gravity"
    reference = "e.g. Monaghan (1994), J. Comput. Phys. 110, 399, doi:10.1006/jcph.1994.1034"
    Params = GravityParams
    params: GravityParams

    def acceleration(self, dim: int) -> tuple[float, ...]:
        return tuple(float(a) for a in self.params.g)


@hookimpl
def sphkit_register(registry: Registry) -> None:
    for cls in (DynamicBoundary, GeneralisedWall, RepulsiveWall, Gravity):
        registry.add(cls)
