"""Every registered integrator reaches the order it declares, and the paper's
predictor-corrector costs one evaluation per step."""

from __future__ import annotations

import pytest

import sphkit
from sphkit.testing.ode import integrate, observed_order

INTEGRATORS = [e.name for e in sphkit.build_registry().entries("integrator")]


@pytest.mark.parametrize("name", INTEGRATORS)
def test_integrator_reaches_its_order(registry, name):
    integrator = registry.create("integrator", name)
    steps = (20, 40, 80) if integrator.order >= 4 else (40, 80, 160)
    orders = observed_order(integrator, steps)
    assert all(abs(p - integrator.order) < 0.3 for p in orders), orders


@pytest.mark.parametrize("name", INTEGRATORS)
def test_evaluations_per_step_as_declared(registry, name):
    from sphkit.contract.integrate import System
    import numpy as np

    integrator = registry.create("integrator", name)
    P = np.array([[1.0, 0.0, 1.0, 0.0]])
    calls = []

    def rates(R, t):
        calls.append(t)
        R[:, 0] = P[:, 1]
        R[:, 1] = -P[:, 0]
        R[:, 2] = 0.0

    system = System(P, 3, 1, rates)
    stepper = integrator.make_stepper(system)
    stepper.step(0.01)  # the first step may evaluate at t = 0 as well
    before = len(calls)
    for _ in range(10):
        stepper.step(0.01)
    assert (len(calls) - before) == 10 * integrator.evaluations_per_step


def test_error_shrinks_with_the_step(registry):
    pc = registry.create("integrator", "predictor_corrector")
    assert integrate(pc, 400) < integrate(pc, 100) / 10
