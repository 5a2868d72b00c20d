"""PEFRL: the position-extended Forest-Ruth-like splitting (Omelyan, Mryglod & Folk 2002)."""

from __future__ import annotations

from sphkit import Registry, hookimpl
from sphkit.contract.components import Integrator
from sphkit.contract.integrate import Splitting, SplittingStepper, System

#: The coefficients of Omelyan, Mryglod & Folk (2002), eq. (20).
XI = 0.1786178958448091
LAMBDA = -0.2123418310626054
CHI = -0.06626458266981849

PEFRL_SPLITTING = Splitting(
    (
        ("drift", XI),
        ("kick", 0.5 * (1.0 - 2.0 * LAMBDA)),
        ("drift", CHI),
        ("kick", LAMBDA),
        ("drift", 1.0 - 2.0 * (CHI + XI)),
        ("kick", LAMBDA),
        ("drift", CHI),
        ("kick", 0.5 * (1.0 - 2.0 * LAMBDA)),
        ("drift", XI),
    )
)


class PEFRL(Integrator):
    """Position-extended Forest-Ruth-like (PEFRL) splitting.

    .. math::
        \\begin{aligned}
        &\\mathbf x \\mathrel{+}= \\xi\\,\\Delta t\\,\\mathbf v, &
        &\\mathbf v \\mathrel{+}= \\tfrac{1 - 2\\lambda}{2}\\Delta t\\,\\mathbf a, &
        &\\mathbf x \\mathrel{+}= \\chi\\,\\Delta t\\,\\mathbf v, &
        &\\mathbf v \\mathrel{+}= \\lambda\\,\\Delta t\\,\\mathbf a, &
        &\\mathbf x \\mathrel{+}= (1 - 2(\\chi + \\xi))\\Delta t\\,\\mathbf v, \\\\
        &\\mathbf v \\mathrel{+}= \\lambda\\,\\Delta t\\,\\mathbf a, &
        &\\mathbf x \\mathrel{+}= \\chi\\,\\Delta t\\,\\mathbf v, &
        &\\mathbf v \\mathrel{+}= \\tfrac{1 - 2\\lambda}{2}\\Delta t\\,\\mathbf a, &
        &\\mathbf x \\mathrel{+}= \\xi\\,\\Delta t\\,\\mathbf v &&
        \\end{aligned}

    with :math:`\\xi = 0.1786178958448091`, :math:`\\lambda =
    -0.2123418310626054`, :math:`\\chi = -0.06626458266981849`; the density
    (and any other evolved field) is kicked like the velocity, and a drift
    moves the particles with the filtered velocity when the scheme has one. It
    runs on :class:`sphkit.contract.integrate.SplittingStepper`, which evaluates the
    rates once per kick that follows a drift: **four evaluations per step**.

    **Order.** For rates that depend on the positions only (the Hamiltonian
    setting the method was designed for: ``dv/dt = a(x)``) PEFRL is fourth
    order and symplectic, with a smaller error constant than the Forest-Ruth
    scheme of the same cost (Omelyan et al. 2002). SPH rates also depend on the velocity and density
    (continuity, viscosity): a kick then evaluates them at a velocity and density
    predicted to the middle of the kick, a second-order approximation of the
    kick's own flow, and the composition is **second order**. So ``order = 2``
    (what an SPH simulation sees, checked on :mod:`sphkit.testing.ode`) and
    ``separable_order = 4`` (checked on :mod:`sphkit.testing.integrators`).
    For a second-order SPH step at a quarter of the cost, use ``leapfrog``.
    """

    name = "pefrl"
    description = "PEFRL splitting: 4th order for position-only forces, 2nd for SPH rates; 4 evaluations per step"
    reference = (
        "Omelyan, Mryglod & Folk (2002), Comput. Phys. Commun. 146, 188, doi:10.1016/S0010-4655(02)00451-4"
    )
    order = 2
    separable_order = 4
    evaluations_per_step = 4

    def make_stepper(self, system: System) -> SplittingStepper:
        return SplittingStepper(system, PEFRL_SPLITTING)


@hookimpl
def sphkit_register(registry: Registry) -> None:
    registry.add(PEFRL)
