"""Conformance checks of integrators: observed orders and evaluations per step."""

from __future__ import annotations

from sphkit.contract.components import Integrator
from sphkit.testing import kernels as km
from sphkit.testing.conformance._framework import ORDER_TOL, Context, require


def integrator_behaviour(ctx: Context, integrator: Integrator, example: int | None) -> None:
    from sphkit.testing.integrators import (
        evaluations_per_step,
        order_steps,
        separable_observed_order,
    )
    from sphkit.testing.ode import observed_order

    order = integrator.order

    def general() -> None:
        observed = observed_order(integrator, order_steps(order))
        require(
            all(abs(p - order) < ORDER_TOL for p in observed),
            f"declared order {order}, observed {[round(p, 3) for p in observed]} on sphkit.testing.ode "
            "(rates depending on position and velocity)",
        )

    def separable() -> None:
        expected = integrator.separable_order or order
        observed = separable_observed_order(integrator)
        require(
            all(abs(p - expected) < ORDER_TOL for p in observed),
            f"declared separable order {expected}, observed {[round(p, 3) for p in observed]} "
            "(rates depending on position only)",
        )

    def evaluations() -> None:
        measured = evaluations_per_step(integrator)
        require(
            measured == integrator.evaluations_per_step,
            f"declared {integrator.evaluations_per_step} evaluation(s) per step, the stepper does {measured:g}",
        )

    with km.numba_threads(1):  # five particles: a parallel launch would cost more than the work
        ctx.rec.run("integrator.order", general, example=example)
        ctx.rec.run("integrator.separable_order", separable, example=example)
        ctx.rec.run("integrator.evaluations_per_step", evaluations, example=example)
