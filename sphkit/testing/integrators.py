"""Measurements of a time integrator: its observed order and its cost.

:func:`sphkit.testing.ode.observed_order` measures the order on a problem whose
density rate depends on position *and* velocity, as SPH continuity does: that is
the order an integrator declares as ``order``. :func:`separable_observed_order`
measures it on a problem whose rates depend on positions only::

    dx/dt = v,   dv/dt = -x,   drho/dt = -x / 10

with ``rho = rho0 - (x0 sin t + v0 (1 - cos t)) / 10``: the setting symplectic
splittings are built for, where a high-order splitting can show an order its
kicks lose on velocity-dependent rates. An integrator may declare that order
as ``separable_order`` (the conformance kit's convention; default ``order``).
"""

from __future__ import annotations

import math

import numpy as np

from sphkit.contract.components import Integrator
from sphkit.contract.integrate import System

__all__ = ["evaluations_per_step", "order_steps", "separable_error", "separable_observed_order"]


def order_steps(order: int) -> tuple[int, ...]:
    """Step counts (to ``t = 2``) at which an integrator of ``order`` is measured:
    coarse enough to stay above round-off, fine enough to be asymptotic."""
    return (20, 40, 80) if order >= 4 else (40, 80, 160)


def _separable_rates(P: np.ndarray, R: np.ndarray) -> None:
    R[:, 0] = P[:, 1]
    R[:, 1] = -P[:, 0]
    R[:, 2] = -0.1 * P[:, 0]


def _separable_exact(x0: np.ndarray, v0: np.ndarray, rho0: np.ndarray, t: float) -> np.ndarray:
    x = x0 * math.cos(t) + v0 * math.sin(t)
    v = -x0 * math.sin(t) + v0 * math.cos(t)
    rho = rho0 - 0.1 * (x0 * math.sin(t) + v0 * (1.0 - math.cos(t)))
    return np.column_stack((x, v, rho))


def separable_error(integrator: Integrator, steps: int, t_end: float = 2.0, seed: int = 0) -> float:
    """Integrate the separable problem to ``t_end`` in ``steps`` steps; the max error over all fields."""
    rng = np.random.default_rng(seed)
    n = 5
    x0 = rng.uniform(-1, 1, n)
    v0 = rng.uniform(-1, 1, n)
    rho0 = rng.uniform(0.5, 2.0, n)
    P = np.column_stack((x0, v0, rho0, np.zeros(n)))
    system = System(P, 3, 1, lambda R, t: _separable_rates(system.P, R))
    stepper = integrator.make_stepper(system)
    dt = t_end / steps
    for _ in range(steps):
        stepper.step(dt)
    if abs(system.t - t_end) > 1e-9 * t_end:
        raise AssertionError(f"after {steps} steps of {dt:g} the time is {system.t!r}, not {t_end!r}")
    return float(np.abs(P[:, :3] - _separable_exact(x0, v0, rho0, t_end)).max())


def separable_observed_order(integrator: Integrator, steps: tuple[int, ...] | None = None) -> list[float]:
    """The order observed on the separable problem between successive halvings of the step."""
    order = int(integrator.separable_order or integrator.order)
    steps = steps or order_steps(order)
    errors = [separable_error(integrator, n) for n in steps]
    return [math.log2(errors[k] / errors[k + 1]) for k in range(len(errors) - 1)]


def evaluations_per_step(integrator: Integrator, steps: int = 10, dt: float = 0.01) -> float:
    """Rate evaluations per step, counted over ``steps`` steps after a first one
    (which may evaluate at ``t = 0`` as well)."""
    P = np.array([[1.0, 0.0, 1.0, 0.0]])
    calls: list[float] = []

    def rates(R: np.ndarray, t: float) -> None:
        calls.append(t)
        R[:, 0] = P[:, 1]
        R[:, 1] = -P[:, 0]
        R[:, 2] = 0.0

    system = System(P, 3, 1, rates)
    stepper = integrator.make_stepper(system)
    stepper.step(dt)
    before = len(calls)
    for _ in range(steps):
        stepper.step(dt)
    return (len(calls) - before) / steps
