"""Viscosity models: none, Monaghan's artificial viscosity (eq. 9), the Newtonian
stress (eqs. 2, 16) and the laminar viscosity of Morris, Fox & Zhu (1997)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

from pydantic import Field, model_validator

from sphkit import ParamsModel, Registry, hookimpl
from sphkit.contract.components import (
    Fields,
    Inviscid,
    PairViscosity,
    StressFunction,
    StressViscosity,
    VectorPairTerm,
    VectorPairTermBoth,
)

if TYPE_CHECKING:
    import numpy as np

    from sphkit.contract.context import CompileContext


class NoViscosity(Inviscid):
    """Inviscid: no viscous term is assembled."""

    name = "none"
    description = "No viscosity: the inviscid equations"
    reference = "Euler equations; e.g. Monaghan (1992), ARA&A 30, 543, doi:10.1146/annurev.aa.30.090192.002551"


def artificial_viscosity_nu(alpha: float, h: float, c0: float, dim: int) -> float:
    """The kinematic viscosity of Monaghan's linear term acting on **every** pair,
    ``nu = alpha h c0 / (2 (d + 2))`` (``alpha h c0 / 8`` in 2D, ``/ 10`` in 3D).

    The second moment of the kernel turns ``sum_j m_j Pi_ij grad W_ij`` into
    ``nu (lap v + 2 grad div v)``: the Laplacian for an incompressible flow
    (Monaghan 2005, Rep. Prog. Phys. 68, 1703, doi:10.1088/0034-4885/68/8/R01).
    It does not hold for the usual switch that acts on approaching pairs only
    (about half of it is delivered there, depending on the flow), nor with
    the quadratic ``beta`` term, nor at a free surface (truncated support).
    On a square lattice it holds only on average over directions: the
    lattice's fourth moment is not isotropic, and a shear along the lattice
    axes sees 14 % less, one along the diagonal 14 % more (cubic spline,
    ``h = 1.3 dx``; 17 % for the quintic spline at ``h = dx``), at every
    resolution (``tests/test_viscosity_models.py``). On disordered particles
    the directions average out.
    """
    return alpha * h * c0 / (2.0 * (dim + 2))


#: The paper's linear coefficient (Mosqueira et al. 2002), the default of ``monaghan_artificial``.
DEFAULT_ALPHA = 0.01


class MonaghanParams(ParamsModel):
    alpha: float | None = Field(
        None, ge=0.0, allow_inf_nan=False, description="linear (bulk) coefficient; default 0.01 (unless nu is given)"
    )
    beta: float = Field(0.0, ge=0.0, allow_inf_nan=False, description="quadratic (von Neumann-Richtmyer) coefficient")
    eta: float = Field(
        0.01, gt=0.0, allow_inf_nan=False, description="regulariser: mu_ij = h v.r / (r^2 + eta h^2)"
    )
    pairs: Literal["approaching", "all"] = Field(
        "approaching",
        description="'approaching': Pi_ij acts only where v_ij . r_ij < 0 (Monaghan's switch, for shocks "
        "and impacts); 'all': on every pair, a shear viscosity nu = alpha h c0 / (2 (d + 2))",
    )
    nu: float | None = Field(
        None,
        ge=0.0,
        allow_inf_nan=False,
        description="kinematic viscosity [m^2/s] the term represents (alpha h c_bar replaced by "
        "2 (d + 2) nu); only with pairs: all and without alpha or beta",
    )

    @model_validator(mode="after")
    def _nu_only_where_it_holds(self) -> MonaghanParams:
        if self.nu is None:
            return self
        if self.pairs != "all":
            raise ValueError(
                "nu = alpha h c0 / (2 (d + 2)) holds only when Pi_ij acts on every pair: "
                "set pairs: all, or give alpha instead of nu"
            )
        if self.alpha is not None or self.beta != 0.0:
            raise ValueError("give nu or alpha (and beta), not both: nu sets the linear term")
        return self


class MonaghanArtificial(PairViscosity):
    """Monaghan's artificial viscosity (eq. 9).

    .. math::
        \\Pi_{ij} = \\begin{cases} \\dfrac{-\\alpha \\bar c_{ij} \\mu_{ij} + \\beta \\mu_{ij}^2}{\\bar\\rho_{ij}}
        & \\mathbf v_{ij}\\cdot\\mathbf r_{ij} < 0 \\\\ 0 & \\text{otherwise} \\end{cases},\\qquad
        \\mu_{ij} = \\frac{h\\, \\mathbf v_{ij}\\cdot\\mathbf r_{ij}}{r_{ij}^2 + \\eta h^2}

    with ``v_ij = v_i - v_j``, ``r_ij = r_i - r_j`` and the means of sound speed
    and density. It enters the momentum equation beside the pressure term,
    ``dv_i/dt -= sum_j m_j Pi_ij gamma_ij`` with the formulation's pair gradient
    ``gamma_ij`` (``grad_i W_ij`` uncorrected). The paper uses alpha = 0.01, beta = 0.

    With ``pairs: all`` the switch is off and ``Pi_ij`` acts on receding pairs
    too: the linear term is then a shear viscosity of kinematic viscosity
    ``nu = alpha h c0 / (2 (d + 2))`` (:func:`artificial_viscosity_nu`; the
    familiar ``alpha h c0 / 8`` in 2D) in the bulk of an incompressible flow.
    Giving ``nu`` instead of ``alpha`` replaces ``alpha c_bar h`` by
    ``2 (d + 2) nu``: the term is then independent of ``h`` and ``c``, as the
    Monaghan–Cleary form of a physical viscosity,
    ``Pi_ij = -2 (d + 2) nu v_ij . r_ij / (rho_bar (r^2 + eta h^2))``. ``nu``
    is refused with approaching-only pairs, where the equivalence does not
    hold (it delivers about half of it). On a square lattice the all-pairs
    term is anisotropic (see :func:`artificial_viscosity_nu`); the Morris
    form (``morris_laminar``) is not.
    """

    name = "monaghan_artificial"
    description = "Monaghan artificial viscosity Pi_ij (eq. 9), on approaching or on all pairs"
    reference = (
        "Monaghan (1992), ARA&A 30, 543, doi:10.1146/annurev.aa.30.090192.002551; "
        "Monaghan (1994), J. Comput. Phys. 110, 399, doi:10.1006/jcph.1994.1034; "
        "Monaghan (2005), Rep. Prog. Phys. 68, 1703, doi:10.1088/0034-4885/68/8/R01"
    )
    Params = MonaghanParams
    params: MonaghanParams
    examples = ({}, {"alpha": 0.1, "beta": 0.2}, {"alpha": 0.1, "pairs": "all"}, {"pairs": "all", "nu": 0.01})

    def fields(self, dim: int) -> Fields:
        if self.params.nu is not None:  # no sound speed
            return Fields(reads=("x", "v", "rho", "m"))
        return super().fields(dim)

    def _settings(self, ctx: CompileContext) -> tuple[float, float, float, bool, bool, float, int, int, int, int, int]:
        """The constants both the one-sided and the two-sided term compile in."""
        p = self.params
        alpha = DEFAULT_ALPHA if p.alpha is None else float(p.alpha)
        nu_coef = 2.0 * (ctx.dim + 2) * float(p.nu or 0.0)
        offsets = (ctx.off("v"), ctx.off("m"), ctx.off("rho"), ctx.off("c"))
        return (alpha, float(p.beta), float(p.eta), p.pairs == "all", p.nu is not None, nu_coef, ctx.dim, *offsets)

    def compile_pair(self, ctx: CompileContext) -> VectorPairTerm:
        alpha, beta, eta, every_pair, by_nu, nu_coef, dim, ov, om, orho, oc = self._settings(ctx)

        def accel(
            i: int, j: int, P: np.ndarray, rx: float, ry: float, rz: float, r: float, h: float, w: float, gx: float, gy: float, gz: float
        ) -> tuple[float, float, float]:
            vr = (P[i, ov] - P[j, ov]) * rx
            if dim > 1:
                vr += (P[i, ov + 1] - P[j, ov + 1]) * ry
            if dim > 2:
                vr += (P[i, ov + 2] - P[j, ov + 2]) * rz
            if vr >= 0.0 and not every_pair:
                return 0.0, 0.0, 0.0
            rhobar = 0.5 * (P[i, orho] + P[j, orho])
            if by_nu:
                f = P[j, om] * nu_coef * vr / (rhobar * (r * r + eta * h * h))
            else:
                mu = h * vr / (r * r + eta * h * h)
                cbar = 0.5 * (P[i, oc] + P[j, oc])
                f = -P[j, om] * (-alpha * cbar * mu + beta * mu * mu) / rhobar
            return f * gx, f * gy, f * gz

        return accel

    def compile_pair_both(self, ctx: CompileContext) -> VectorPairTermBoth:
        """Both ends of a pair at once: ``Pi_ij`` is symmetric, so it is computed once
        and weighted by ``m_j`` for ``i`` and by ``m_i`` for ``j``."""
        alpha, beta, eta, every_pair, by_nu, nu_coef, dim, ov, om, orho, oc = self._settings(ctx)

        def accel(
            i: int, j: int, P: np.ndarray, rx: float, ry: float, rz: float, r: float, h: float,
            wi: float, gx: float, gy: float, gz: float, wj: float, hx: float, hy: float, hz: float,
        ) -> tuple[float, float, float, float, float, float]:
            vr = (P[i, ov] - P[j, ov]) * rx
            if dim > 1:
                vr += (P[i, ov + 1] - P[j, ov + 1]) * ry
            if dim > 2:
                vr += (P[i, ov + 2] - P[j, ov + 2]) * rz
            if vr >= 0.0 and not every_pair:
                return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
            # the same expression as XSPH's, so that a scheme with both divides once
            inv_rhobar = 1.0 / (0.5 * (P[i, orho] + P[j, orho]))
            if by_nu:
                f = nu_coef * vr * inv_rhobar / (r * r + eta * h * h)
            else:
                mu = h * vr / (r * r + eta * h * h)
                cbar = 0.5 * (P[i, oc] + P[j, oc])
                f = -(-alpha * cbar * mu + beta * mu * mu) * inv_rhobar
            fi = P[j, om] * f
            fj = P[i, om] * f
            return fi * gx, fi * gy, fi * gz, fj * hx, fj * hy, fj * hz

        return accel

    def kinematic_viscosity(self, rho0: float) -> float | None:
        return self.params.nu

    def stability_viscosity(self, rho0: float) -> float | None:
        """``3 nu``: the all-pairs term is ``nu (lap v + 2 grad div v)``, so a compression
        wave decays at ``3 nu k^2``. With walls that reflect the normal velocity
        (``generalised_wall``) the plain ``0.125 h^2 / nu`` step blew up a Poiseuille
        channel within 40 steps; a third of it is stable."""
        return None if self.params.nu is None else 3.0 * float(self.params.nu)


class NewtonianParams(ParamsModel):
    mu: float = Field(1.0e-3, ge=0.0, allow_inf_nan=False, description="dynamic viscosity [Pa s] (water: 1e-3)")


class Newtonian(StressViscosity):
    """Newtonian viscous stress (eqs. 2 and 16).

    .. math::
        \\boldsymbol\\tau = 2\\mu\\Big(\\mathbf D - \\tfrac13 \\operatorname{tr}(\\mathbf D)\\,\\mathbf I\\Big),\\qquad
        \\mathbf D = \\tfrac12(\\nabla\\mathbf v + \\nabla\\mathbf v^T)

    with the velocity gradient from the (corrected) kernel gradient,
    ``grad v_i = sum_j V_j (v_j - v_i) (x) grad* K*_ij``. The factor 1/3 is the
    paper's (a three-dimensional fluid, also in plane flow). The formulation
    adds ``div tau`` to the momentum equation; the pressure part of the
    paper's ``T`` is the formulation's own.
    """

    name = "newtonian"
    description = "Newtonian viscous stress 2 mu (D - tr(D)/3 I) from the velocity gradient (eqs. 2, 16)"
    reference = "Bonet & Lok (1999), CMAME 180, 97, doi:10.1016/S0045-7825(99)00051-1; Mosqueira et al. (2002), eq. (16)"
    Params = NewtonianParams
    params: NewtonianParams

    def fields(self, dim: int) -> Fields:
        declared = super().fields(dim)  # adds and writes tau
        return Fields(reads=("gradv",), writes=declared.writes, adds=declared.adds)  # a constant mu: no rho

    def compile_stress(self, ctx: CompileContext) -> StressFunction:
        mu = float(self.params.mu)
        dim = ctx.dim

        def stress(gradv: np.ndarray, rho: float, tau: np.ndarray) -> None:
            tr = 0.0
            for a in range(dim):
                tr += gradv[a * dim + a]
            for a in range(dim):
                for b in range(dim):
                    d = 0.5 * (gradv[a * dim + b] + gradv[b * dim + a])
                    if a == b:
                        d -= tr / 3.0
                    tau[a * dim + b] = 2.0 * mu * d

        return stress

    def kinematic_viscosity(self, rho0: float) -> float | None:
        return self.params.mu / rho0


class MorrisLaminarParams(ParamsModel):
    mu: float = Field(1.0e-3, ge=0.0, allow_inf_nan=False, description="dynamic viscosity [Pa s] (water: 1e-3)")
    eta: float = Field(
        0.01, gt=0.0, allow_inf_nan=False, description="regulariser: r^2 + eta h^2 in the denominator"
    )


class MorrisLaminar(PairViscosity):
    """Laminar viscous term of Morris, Fox & Zhu (1997), eq. (8).

    .. math::
        \\left(\\frac{1}{\\rho}\\nabla\\cdot\\mu\\nabla\\mathbf v\\right)_i \\approx
        \\sum_j \\frac{m_j (\\mu_i + \\mu_j)}{\\rho_i \\rho_j}
        \\frac{\\mathbf r_{ij}\\cdot\\boldsymbol\\gamma_{ij}}{r_{ij}^2 + \\eta h^2}\\,\\mathbf v_{ij}

    with ``r_ij = r_i - r_j``, ``v_ij = v_i - v_j``, a constant dynamic
    viscosity ``mu_i = mu_j = mu`` and ``gamma_ij`` the pair gradient the
    formulation passes (``grad_i W_ij`` for plain kernels; ``r_ij . gamma_ij``
    is then ``r W'(r) <= 0``). Each pair term is along ``v_ij`` with a weight
    symmetric in ``i`` and ``j``, so the term conserves linear momentum and
    never raises the kinetic energy. It approximates the Laplacian of the
    velocity to second order on ordered particles without second kernel
    derivatives (Brookshaw 1985); it is the viscous term of the
    transport-velocity formulation (Adami, Hu & Adams 2013, with
    ``(V_i^2 + V_j^2)/m_i`` in place of ``2 m_j/(rho_i rho_j)``, equal for equal
    masses at equal densities).

    It does **not** vanish for a rigid rotation: ``v_ij = omega x r_ij`` is not
    zero, and the sum only cancels where the neighbourhood is symmetric (not at a
    free surface or on a disordered cloud), so angular momentum is not
    conserved. It declares ``vanishes_for = ("translation",)``; the conformance
    kit checks exactly that. The Newtonian stress (``newtonian``) and the
    all-pairs Monaghan term (``monaghan_artificial`` with ``pairs: all``, along
    ``r_ij``) are rotation-invariant choices.
    """

    name = "morris_laminar"
    description = "Morris, Fox & Zhu (1997) laminar viscosity, a pair term along v_ij"
    reference = "Morris, Fox & Zhu (1997), J. Comput. Phys. 136, 214, doi:10.1006/jcph.1997.5776"
    Params = MorrisLaminarParams
    params: MorrisLaminarParams
    vanishes_for = ("translation",)

    def fields(self, dim: int) -> Fields:
        return Fields(reads=("x", "v", "rho", "m"))

    def compile_pair(self, ctx: CompileContext) -> VectorPairTerm:
        two_mu = 2.0 * float(self.params.mu)
        eta = float(self.params.eta)
        dim = ctx.dim
        ov, om, orho = ctx.off("v"), ctx.off("m"), ctx.off("rho")

        def accel(
            i: int, j: int, P: np.ndarray, rx: float, ry: float, rz: float, r: float, h: float, w: float, gx: float, gy: float, gz: float
        ) -> tuple[float, float, float]:
            rg = rx * gx
            if dim > 1:
                rg += ry * gy
            if dim > 2:
                rg += rz * gz
            f = P[j, om] * two_mu / (P[i, orho] * P[j, orho]) * rg / (r * r + eta * h * h)
            ax = f * (P[i, ov] - P[j, ov])
            ay = f * (P[i, ov + 1] - P[j, ov + 1]) if dim > 1 else 0.0
            az = f * (P[i, ov + 2] - P[j, ov + 2]) if dim > 2 else 0.0
            return ax, ay, az

        return accel

    def kinematic_viscosity(self, rho0: float) -> float | None:
        return self.params.mu / rho0


@hookimpl
def sphkit_register(registry: Registry) -> None:
    registry.add(NoViscosity)
    registry.add(MonaghanArtificial)
    registry.add(Newtonian)
    registry.add(MorrisLaminar)
