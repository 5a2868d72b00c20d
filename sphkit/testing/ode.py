"""A test problem with a known solution for time integrators.

Each "particle" is a 1D oscillator whose density obeys a continuity-like law
that depends on position *and* velocity, as the SPH continuity equation does::

    dx/dt = v,   dv/dt = -x,   drho/dt = -rho x v

with the exact solution ``x = x0 cos t + v0 sin t`` and
``rho = rho0 exp(-(x^2 - x0^2)/2)``.
"""

from __future__ import annotations

import math

import numpy as np

from sphkit.contract.components import Integrator
from sphkit.contract.integrate import System


def _rates(P: np.ndarray, R: np.ndarray) -> None:
    x, v, rho = P[:, 0], P[:, 1], P[:, 2]
    R[:, 0] = v
    R[:, 1] = -x
    R[:, 2] = -rho * x * v


def exact(x0: np.ndarray, v0: np.ndarray, rho0: np.ndarray, t: float) -> np.ndarray:
    x = x0 * math.cos(t) + v0 * math.sin(t)
    v = -x0 * math.sin(t) + v0 * math.cos(t)
    rho = rho0 * np.exp(-(x * x - x0 * x0) / 2.0)
    return np.column_stack((x, v, rho))


def integrate(integrator: Integrator, steps: int, t_end: float = 2.0, seed: int = 0) -> float:
    """Integrate to ``t_end`` in ``steps`` equal steps; return the max error over all fields."""
    rng = np.random.default_rng(seed)
    n = 5
    x0 = rng.uniform(-1, 1, n)
    v0 = rng.uniform(-1, 1, n)
    rho0 = rng.uniform(0.5, 2.0, n)
    P = np.column_stack((x0, v0, rho0, np.zeros(n)))  # one auxiliary column, as in SPH
    system = System(P, 3, 1, lambda R, t: _rates(system.P, R))
    stepper = integrator.make_stepper(system)
    dt = t_end / steps
    for _ in range(steps):
        stepper.step(dt)
    assert abs(system.t - t_end) < 1e-9 * t_end
    return float(np.abs(P[:, :3] - exact(x0, v0, rho0, t_end)).max())


def observed_order(integrator: Integrator, steps: tuple[int, ...] = (40, 80, 160)) -> list[float]:
    """The order observed between successive halvings of the time step."""
    errors = [integrate(integrator, n) for n in steps]
    return [math.log2(errors[k] / errors[k + 1]) for k in range(len(errors) - 1)]
