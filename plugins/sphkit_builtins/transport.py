"""The transport-velocity formulation of Adami, Hu & Adams (2013): a background
pressure that acts on the particles' advection only."""

from __future__ import annotations

from typing import TYPE_CHECKING

from pydantic import Field

from sphkit import ParamsModel, Registry, hookimpl
from sphkit.contract.components import (
    Equations,
    Fields,
    FieldSpec,
    Formulation,
    Physics,
    PostStepFunction,
    StateCorrection,
    StateFunction,
    Sum,
)
from sphkit.contract.context import CompileContext, FormulationContext, Pair
from sphkit.contract.jit import njit, njit_parallel, prange

if TYPE_CHECKING:
    import numpy as np

#: The evolved field that holds the transport velocity less the momentum velocity.
SHIFT = "dv_transport"


class TransportVelocityParams(ParamsModel):
    background_pressure: float = Field(
        1.0,
        ge=0.0,
        allow_inf_nan=False,
        description="background pressure p_b of the transport velocity, in units of rho0 c0^2 "
        "(Adami et al.: p_b = p0 = rho0 c0^2 / gamma, i.e. 1 for a linear EOS)",
    )
    extra_stress: bool = Field(
        True,
        description="include the momentum equation's term div(A)/rho with A = rho v (x) (v~ - v), "
        "which the advection with v~ instead of v adds",
    )


class TransportVelocity(Formulation):
    """Transport-velocity SPH (Adami, Hu & Adams 2013).

    Particles move with a *transport velocity* ``v~`` that differs from the
    momentum velocity ``v`` by the push of a constant background pressure
    ``p_b``; the momentum equation keeps the physical (gauge) pressure ``p``.
    A uniform ``p_b`` exerts no force on a fluid, but on particles it is the
    repulsion that keeps them evenly spread: it undoes the clumping and
    the lines that a Lagrangian lattice forms at stagnation points, without a
    background pressure in the EOS (which would feed the tensile instability
    and add noise). With ``V = m / rho`` and ``gamma_ij`` the pair gradient:

    .. math::
        \\frac{d\\mathbf v_i}{dt} = \\frac{1}{m_i}\\sum_j (V_i^2 + V_j^2)
            \\Big(-\\tilde p_{ij}\\,\\boldsymbol\\gamma_{ij}
            + \\tfrac12(\\mathbf A_i + \\mathbf A_j)\\,\\boldsymbol\\gamma_{ij}\\Big),\\qquad
        \\tilde p_{ij} = \\frac{\\rho_j p_i + \\rho_i p_j}{\\rho_i + \\rho_j},\\qquad
        \\mathbf A = \\rho\\,\\mathbf v \\otimes (\\tilde{\\mathbf v} - \\mathbf v)

    .. math::
        \\tilde{\\mathbf v}_i = \\mathbf v_i + \\Delta t\\,\\mathbf a^b_i,\\qquad
        \\mathbf a^b_i = -\\frac{p_b}{m_i}\\sum_j (V_i^2 + V_j^2)\\,\\boldsymbol\\gamma_{ij},\\qquad
        \\frac{d\\mathbf r_i}{dt} = \\tilde{\\mathbf v}_i,\\qquad
        \\frac{d\\rho_i}{dt} = \\sum_j m_j (\\tilde{\\mathbf v}_i - \\tilde{\\mathbf v}_j)\\cdot\\boldsymbol\\gamma_{ij}

    How it fits a rate-based integrator. Adami et al. update
    ``v~(t + dt) = v(t) + dt (dv/dt + a^b)``; here the difference
    ``v~ - v`` is an evolved field of its own (``dv_transport``) with the
    rate ``a^b``, which :meth:`post_step` resets to zero after every step. In
    the predictor-corrector the position step is then
    ``x_{n+1} = x_n + dt (v_n + dt/2 (a + a^b))``, their kick-drift update.
    The density rate is the time derivative of the summation density
    ``rho_i = sum_j m_j W_ij`` (their choice) for particles moving with
    ``v~``, so the density follows the particles' actual spacing (add the
    ``summation_density`` correction to reset it to the summation after every
    step, as they do: a rate keeps the memory of an initial density that
    does not match the particles' spacing, e.g. on a perturbed lattice). The
    viscosity is the scheme's pair term (``morris_laminar`` is their form);
    a velocity filter (XSPH) adds to the advection as in the other forms.

    The pair gradient is ``gamma_ij = (G_ij - G_ji)/2`` (``grad_i W_ij``
    with a plain kernel), so every term conserves linear momentum with any
    kernel chain. Energy is not conserved pair by pair (``p~_ij`` and the
    volume weights differ from the continuity equation's, and the particles
    do not move with ``v``).

    Where it applies: periodic and wall-bounded flows. At a free surface the
    background push is one-sided and drives the surface particles outwards
    (Adami et al. do not use it there). Set the background pressure with
    ``background_pressure`` (in units of ``rho0 c0^2``), not in the EOS: the
    EOS's own ``background_pressure`` would enter the momentum equation again
    (a variant that changes a base scheme's EOS keeps the base's background
    pressure unless it sets ``background_pressure: 0``). Measured on the
    Taylor–Green vortex (``docs/hard_cases.md``): decay-rate error 0.8 % at
    ``n = 64`` with ``h = 1.3 dx`` from a lattice perturbed by 0.1 dx; from
    the perfect lattice it loses 25 % of the amplitude at the stagnation
    points, as PySPH's implementation does.
    """

    name = "transport_velocity"
    description = "Transport-velocity SPH: a background pressure on the advection only (Adami et al. 2013)"
    reference = "Adami, Hu & Adams (2013), J. Comput. Phys. 241, 292, doi:10.1016/j.jcp.2013.01.043"
    Params = TransportVelocityParams
    params: TransportVelocityParams
    examples = ({}, {"background_pressure": 0.5, "extra_stress": False})

    def fields(self, dim: int) -> Fields:
        reads = ("x", "v", "rho", "m", "p", "vstar", SHIFT, "kind")
        spec = FieldSpec(
            SHIFT,
            "vector",
            evolved=True,
            description="transport velocity less the velocity, v~ - v, reset to zero after every step [m/s]",
        )
        return Fields(reads=reads, adds=(spec,))

    def equations(self, dim: int) -> Equations:
        sums = (Sum("dv", "vector", "v"), Sum("drho", "scalar", "rho"), Sum("background", "vector", SHIFT))
        return Equations(sums=sums, momentum="antisymmetric", continuity="antisymmetric")

    def conserves_momentum(self, consistency_order: int | None) -> bool:
        return True

    def conserves_energy(self, consistency_order: int | None) -> bool:
        return False

    def compile(self, ctx: FormulationContext) -> Physics:
        dim, is_wall = ctx.dim, ctx.is_wall
        gamma = ctx.momentum_gradient
        pb = float(self.params.background_pressure) * ctx.rho0 * ctx.c0 * ctx.c0
        extra = bool(self.params.extra_stress)
        ov, orho, om, op = ctx.off("v"), ctx.off("rho"), ctx.off("m"), ctx.off("p")
        oadv, osh = ctx.off("vstar"), ctx.off(SHIFT)
        back = ctx.slot("background")

        @njit(inline="always")
        def pair(P: np.ndarray, i: int, j: int, q: Pair) -> tuple[float, ...]:
            cx, cy, cz, _ex, _ey, _ez = gamma(q)
            rho_i = P[i, orho]
            rho_j = P[j, orho]
            m_i = P[i, om]
            m_j = P[j, om]
            vol_i = m_i / rho_i
            vol_j = m_j / rho_j
            vv = vol_i * vol_i + vol_j * vol_j
            pt = (rho_j * P[i, op] + rho_i * P[j, op]) / (rho_i + rho_j)
            # (v~_i - v~_j) . gamma, v~ = v (or the filtered v*) + (v~ - v)
            du = (P[i, oadv] + P[i, osh] - P[j, oadv] - P[j, osh]) * cx
            if dim > 1:
                du += (P[i, oadv + 1] + P[i, osh + 1] - P[j, oadv + 1] - P[j, osh + 1]) * cy
            if dim > 2:
                du += (P[i, oadv + 2] + P[i, osh + 2] - P[j, oadv + 2] - P[j, osh + 2]) * cz
            # the pair's force, (V_i^2 + V_j^2)(-p~ gamma + (A_i + A_j)/2 . gamma), and the background push
            fx = -pt * cx
            fy = -pt * cy
            fz = -pt * cz
            if extra:
                # (A_i + A_j)/2 . gamma, A = rho v (x) (v~ - v)
                si = P[i, osh] * cx
                sj = P[j, osh] * cx
                if dim > 1:
                    si += P[i, osh + 1] * cy
                    sj += P[j, osh + 1] * cy
                if dim > 2:
                    si += P[i, osh + 2] * cz
                    sj += P[j, osh + 2] * cz
                si *= 0.5 * rho_i
                sj *= 0.5 * rho_j
                fx += si * P[i, ov] + sj * P[j, ov]
                if dim > 1:
                    fy += si * P[i, ov + 1] + sj * P[j, ov + 1]
                if dim > 2:
                    fz += si * P[i, ov + 2] + sj * P[j, ov + 2]
            to_i = (vv * fx / m_i, vv * fy / m_i, vv * fz / m_i, m_j * du, -vv * pb * cx / m_i, -vv * pb * cy / m_i, -vv * pb * cz / m_i)
            to_j = (-vv * fx / m_j, -vv * fy / m_j, -vv * fz / m_j, m_i * du, vv * pb * cx / m_j, vv * pb * cy / m_j, vv * pb * cz / m_j)
            return to_i + to_j

        @njit(inline="always")
        def stress_weights(P: np.ndarray, i: int, j: int) -> tuple[float, float]:
            vol_i = P[i, om] / P[i, orho]
            vol_j = P[j, om] / P[j, orho]
            c = 0.5 * (vol_i * vol_i + vol_j * vol_j) / P[i, om]
            return c, c

        @njit(inline="always")
        def advection(P: np.ndarray, i: int) -> tuple[float, float, float]:
            # the particles move with v~ = v* + (v~ - v)
            return (
                P[i, oadv] + P[i, osh],
                P[i, oadv + 1] + P[i, osh + 1] if dim > 1 else 0.0,
                P[i, oadv + 2] + P[i, osh + 2] if dim > 2 else 0.0,
            )

        @njit(inline="always")
        def finish(P: np.ndarray, i: int, s: np.ndarray) -> None:
            if is_wall(P, i):  # walls take no background push
                for a in range(dim):
                    s[back + a] = 0.0

        return Physics(pair=pair, finish=finish, advection=advection, stress_weights=stress_weights)

    def post_step(self, ctx: CompileContext) -> PostStepFunction:
        """``v~ - v = 0`` after every step: the next step starts from ``v~ = v``."""
        osh, dim = ctx.off(SHIFT), ctx.dim

        def reset(P: np.ndarray) -> None:
            for i in range(P.shape[0]):
                for a in range(dim):
                    P[i, osh + a] = 0.0

        return reset


class SummationDensityParams(ParamsModel):
    every: int = Field(1, ge=1, description="replace the density by the summation every this many steps")


class SummationDensity(StateCorrection):
    """The density as the kernel sum of the masses, every ``every`` steps.

    .. math::
        \\rho_i \\leftarrow \\sum_j m_j W_{ij}

    over all neighbours (self included) of the fluid particles; wall particles
    keep their density. Between the resets the continuity equation carries the
    density; with the ``transport_velocity`` formulation, whose continuity
    equation is the time derivative of this sum, the pair is the summation
    density of Adami, Hu & Adams (2013) in a rate-based integrator. Unlike
    Shepard's filter (``shepard_reinit``) it is not normalised, so it is low
    where the support is truncated (a free surface): use it in periodic and
    wall-bounded flows (walls as particles count in the sum).
    """

    name = "summation_density"
    description = "Density by kernel summation of the masses after every k steps"
    reference = "Monaghan (1992), ARA&A 30, 543, doi:10.1146/annurev.aa.30.090192.002551; Adami, Hu & Adams (2013), J. Comput. Phys. 241, 292"
    Params = SummationDensityParams

    def fields(self, dim: int) -> Fields:
        return Fields(
            reads=("x", "m", "kind"),
            writes=("rho", "rho_summation"),
            adds=(FieldSpec("rho_summation", description="kernel sum of the masses, before it replaces rho [kg/m^dim]"),),
        )

    def compile(self, ctx: CompileContext) -> StateFunction:
        kernel_sum, is_wall = ctx.kernel_sum(), ctx.is_wall
        orho, osum = ctx.off("rho"), ctx.off("rho_summation")

        @njit_parallel
        def apply(P: np.ndarray, offsets: np.ndarray, indices: np.ndarray, kd: np.ndarray, h: float) -> None:
            n = P.shape[0]
            for i in prange(n):
                P[i, osum] = kernel_sum(P, offsets, indices, h, i)
            for i in prange(n):
                if not is_wall(P, i):
                    P[i, orho] = P[i, osum]

        return apply


@hookimpl
def sphkit_register(registry: Registry) -> None:
    registry.add(TransportVelocity)
    registry.add(SummationDensity)
