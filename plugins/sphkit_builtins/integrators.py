"""Time integrators: the paper's predictor-corrector (eq. 17), leap-frog, a
DualSPHysics-style symplectic scheme, forward Euler and classical RK4."""

from __future__ import annotations

import numpy as np

from sphkit import Registry, hookimpl
from sphkit.contract.components import Integrator
from sphkit.contract.integrate import (
    ButcherTable,
    RungeKuttaStepper,
    Splitting,
    SplittingStepper,
    System,
    copy_evolved,
    filter_correction,
)
from sphkit.contract.jit import njit_particles, prange


class PredictorCorrector(Integrator):
    """The predictor-corrector of Mosqueira et al. (2002), eq. (17).

    .. math::
        \\begin{aligned}
        \\mathbf v_{n/2} &= \\mathbf v_n + \\tfrac{\\Delta t}{2}\\dot{\\mathbf v}_{\\text{last}}, &
        \\mathbf x_{n/2} &= \\mathbf x_n + \\tfrac{\\Delta t}{2}(\\mathbf v_n + \\boldsymbol\\delta_{\\text{last}}), &
        \\rho_{n/2} &= \\rho_n + \\tfrac{\\Delta t}{2}\\dot\\rho_{\\text{last}} \\\\
        \\mathbf v_{n+\\frac12} &= \\mathbf v_n + \\tfrac{\\Delta t}{2}\\dot{\\mathbf v}_{n/2}, &
        \\mathbf x_{n+\\frac12} &= \\mathbf x_n + \\tfrac{\\Delta t}{2}(\\mathbf v_{n+\\frac12} + \\boldsymbol\\delta_{n/2}), &
        \\rho_{n+\\frac12} &= \\rho_n + \\tfrac{\\Delta t}{2}\\dot\\rho_{n/2} \\\\
        y_{n+1} &= 2 y_{n+\\frac12} - y_n
        \\end{aligned}

    How each rate is taken: the predictor uses the most recent rates, those
    evaluated at the previous step's predicted state (the paper's
    ``(dv/dt)_{i-1/2}``; at the first step, the rates at ``t = 0``), for the
    velocity *and* the density (the paper's ``(drho/dt)_i``, read as the latest
    available rate, so that a step costs one evaluation). The rates are then
    evaluated once, at the predicted state ``n/2``; the corrector uses them for
    ``v`` and ``rho`` (the paper's ``(drho/dt)_{i+1/2}`` is this same
    evaluation, not an implicit one). The position corrector uses the
    corrected velocity ``v_{n+1/2}`` as written, plus the velocity-filter
    correction ``delta = v* - v`` of the evaluation (zero without XSPH), since
    the schemes advect with ``v*``. The extrapolation gives
    ``v_{n+1} = v_n + dt a_{n/2}``, ``rho_{n+1} = rho_n + dt drho_{n/2}`` and
    ``x_{n+1} = x_n + dt (v_n + dt/2 a_{n/2} + delta_{n/2})``: second order.
    """

    name = "predictor_corrector"
    description = "Predictor-corrector at the half step with extrapolation (paper eq. 17)"
    reference = "Mosqueira et al. (2002), eq. (17); after Monaghan (1989), J. Comput. Phys. 82, 1, doi:10.1016/0021-9991(89)90032-6"
    order = 2
    evaluations_per_step = 1

    def make_stepper(self, system: System) -> _PredictorCorrectorStepper:
        return _PredictorCorrectorStepper(system)


class _PredictorCorrectorStepper:
    def __init__(self, system: System):
        self.s = system
        self.y0 = np.empty((system.n, system.n_evolved))
        self.last = np.empty((system.n, system.n_evolved))
        self.delta = np.empty((system.n, system.dim))
        self.started = False

    def step(self, dt: float) -> None:
        s = self.s
        if not self.started:
            self.last[:] = s.ensure_rates()
            filter_correction(s, self.delta)
            self.started = True
        copy_evolved(s, self.y0)
        t0 = s.t
        _half_step(s.P, self.y0, self.last, self.delta, 0.5 * dt, s.dim, s.n_evolved)
        s.t = t0 + 0.5 * dt
        s.state_changed()
        R = s.evaluate()
        filter_correction(s, self.delta)
        self.last[:] = R
        _pc_final(s.P, self.y0, R, self.delta, dt, s.dim, s.n_evolved)
        s.t = t0 + dt
        s.state_changed()


@njit_particles
def _half_step(
    P: np.ndarray, y0: np.ndarray, R: np.ndarray, delta: np.ndarray, half: float, dim: int, ne: int
) -> None:
    """Half a step from ``y0``: positions with the velocity (plus the filter's
    ``delta``), the other evolved fields with the rates ``R`` (the predictor of
    the predictor-corrector and of the symplectic scheme)."""
    for i in prange(P.shape[0]):
        for a in range(dim):
            P[i, a] = y0[i, a] + half * (y0[i, dim + a] + delta[i, a])
        for c in range(dim, ne):
            P[i, c] = y0[i, c] + half * R[i, c]


@njit_particles
def _pc_final(P: np.ndarray, y0: np.ndarray, R: np.ndarray, delta: np.ndarray, dt: float, dim: int, ne: int) -> None:
    for i in prange(P.shape[0]):
        for a in range(dim):
            v_half = y0[i, dim + a] + 0.5 * dt * R[i, dim + a]
            P[i, a] = y0[i, a] + dt * (v_half + delta[i, a])
        for c in range(dim, ne):
            P[i, c] = y0[i, c] + dt * R[i, c]


class LeapFrog(Integrator):
    """Kick-drift-kick leap-frog.

    .. math::
        \\mathbf v_{n+\\frac12} = \\mathbf v_n + \\tfrac{\\Delta t}{2}\\mathbf a_n,\\quad
        \\mathbf x_{n+1} = \\mathbf x_n + \\Delta t\\,(\\mathbf v_{n+\\frac12} + \\boldsymbol\\delta_n),\\quad
        \\mathbf v_{n+1} = \\mathbf v_{n+\\frac12} + \\tfrac{\\Delta t}{2}\\mathbf a_{n+1}

    with the density kicked like the velocity. One evaluation per step: the
    rates at ``x_{n+1}`` are evaluated once, with the velocity and density
    predicted to ``t_{n+1}`` (``v_{n+1/2} + dt/2 a_n``), and serve both the
    closing kick and the next step's opening kick. Second order, also for the
    velocity-dependent continuity and viscous terms (see
    :class:`sphkit.contract.integrate.SplittingStepper`).
    """

    name = "leapfrog"
    description = "Kick-drift-kick leap-frog, one evaluation per step"
    reference = "Verlet (1967), Phys. Rev. 159, 98, doi:10.1103/PhysRev.159.98; Hairer, Lubich & Wanner (2003), Acta Numerica 12, 399"
    order = 2
    evaluations_per_step = 1

    def make_stepper(self, system: System) -> SplittingStepper:
        return SplittingStepper(system, Splitting((("kick", 0.5), ("drift", 1.0), ("kick", 0.5))))


class Symplectic(Integrator):
    """Symplectic position-Verlet scheme as in DualSPHysics.

    .. math::
        \\begin{aligned}
        \\mathbf x_{n+\\frac12} &= \\mathbf x_n + \\tfrac{\\Delta t}{2}\\mathbf v^*_n, &
        \\mathbf v_{n+\\frac12} &= \\mathbf v_n + \\tfrac{\\Delta t}{2}\\mathbf a_n, &
        \\rho_{n+\\frac12} &= \\rho_n + \\tfrac{\\Delta t}{2}\\dot\\rho_n \\\\
        \\mathbf v_{n+1} &= \\mathbf v_{n+\\frac12} + \\tfrac{\\Delta t}{2}\\mathbf a_{n+\\frac12}, &
        \\mathbf x_{n+1} &= \\mathbf x_{n+\\frac12} + \\tfrac{\\Delta t}{2}(\\mathbf v_{n+1} + \\boldsymbol\\delta_{n+\\frac12}), &
        \\rho_{n+1} &= \\rho_n \\frac{2 - \\epsilon}{2 + \\epsilon},\\ \\
        \\epsilon = -\\frac{\\dot\\rho_{n+\\frac12}}{\\rho_{n+\\frac12}}\\Delta t
        \\end{aligned}

    Two evaluations per step (at ``n`` and at ``n + 1/2``); second order. The
    velocity corrector starts from ``v_n`` (as DualSPHysics' code does); the
    form ``v_{n+1/2} + dt/2 a_{n+1/2}`` sometimes printed for it is first order
    (our order test shows it).
    Other evolved fields beyond the density are updated as
    ``y_{n+1} = y_n + dt * dy/dt_{n+1/2}``.
    """

    name = "symplectic"
    description = "DualSPHysics-style symplectic position Verlet, two evaluations per step"
    reference = (
        "Leimkuhler, Reich & Skeel (1996), IMA Vol. Math. Appl. 82; Domínguez et al. (2022), Comp. Part. Mech. 9, "
        "867, doi:10.1007/s40571-021-00404-2"
    )
    order = 2
    evaluations_per_step = 2

    def make_stepper(self, system: System) -> _SymplecticStepper:
        return _SymplecticStepper(system)


class _SymplecticStepper:
    def __init__(self, system: System):
        self.s = system
        self.y0 = np.empty((system.n, system.n_evolved))
        self.delta = np.empty((system.n, system.dim))

    def step(self, dt: float) -> None:
        s = self.s
        R = s.ensure_rates()
        filter_correction(s, self.delta)
        copy_evolved(s, self.y0)
        t0 = s.t
        _half_step(s.P, self.y0, R, self.delta, 0.5 * dt, s.dim, s.n_evolved)
        s.t = t0 + 0.5 * dt
        s.state_changed()
        R = s.evaluate()
        filter_correction(s, self.delta)
        _sym_correct(s.P, self.y0, R, self.delta, dt, s.dim, s.n_evolved)
        s.t = t0 + dt
        s.state_changed()


@njit_particles
def _sym_correct(P: np.ndarray, y0: np.ndarray, R: np.ndarray, delta: np.ndarray, dt: float, dim: int, ne: int) -> None:
    for i in prange(P.shape[0]):
        for a in range(dim):
            v1 = y0[i, dim + a] + dt * R[i, dim + a]
            P[i, a] = P[i, a] + 0.5 * dt * (v1 + delta[i, a])
            P[i, dim + a] = v1
        c_rho = 2 * dim
        eps = -R[i, c_rho] / P[i, c_rho] * dt
        P[i, c_rho] = y0[i, c_rho] * (2.0 - eps) / (2.0 + eps)
        for c in range(c_rho + 1, ne):
            P[i, c] = y0[i, c] + dt * R[i, c]


class _ExplicitRungeKutta(Integrator):
    table: ButcherTable

    def make_stepper(self, system: System) -> RungeKuttaStepper:
        return RungeKuttaStepper(system, self.table)


class Euler(_ExplicitRungeKutta):
    """Forward Euler: ``y_{n+1} = y_n + dt f(y_n)``. First order; for tests and comparisons."""

    name = "euler"
    description = "Forward Euler, first order"
    reference = "Euler (1768), Institutiones calculi integralis; Hairer, Nørsett & Wanner (1993), Solving ODEs I"
    order = 1
    evaluations_per_step = 1
    table = ButcherTable(a=((0.0,),), b=(1.0,), c=(0.0,))


class Midpoint(_ExplicitRungeKutta):
    """Explicit midpoint rule (RK2): rates at ``t_n``, a half step, rates at the midpoint,
    a full step from ``y_n`` with them. Two evaluations per step; second order. This is
    PySPH's EPEC mode of its ``WCSPHStep``."""

    name = "midpoint"
    description = "Explicit midpoint rule (RK2, PySPH's EPEC), two evaluations per step"
    reference = "Hairer, Nørsett & Wanner (1993), Solving ODEs I, sec. II.1; Ramachandran et al. (2021), Comput. Fluids 226, doi:10.1016/j.compfluid.2021.104990"
    order = 2
    evaluations_per_step = 2
    table = ButcherTable(a=((0.0, 0.0), (0.5, 0.0)), b=(0.0, 1.0), c=(0.0, 0.5))


class RK4(_ExplicitRungeKutta):
    """Classical fourth-order Runge-Kutta (four evaluations per step)."""

    name = "rk4"
    description = "Classical fourth-order Runge-Kutta"
    reference = "Kutta (1901), Z. Math. Phys. 46, 435; Hairer, Nørsett & Wanner (1993), Solving ODEs I, sec. II.1"
    order = 4
    evaluations_per_step = 4
    table = ButcherTable(
        a=((0.0, 0.0, 0.0, 0.0), (0.5, 0.0, 0.0, 0.0), (0.0, 0.5, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0)),
        b=(1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0),
        c=(0.0, 0.5, 0.5, 1.0),
    )


@hookimpl
def sphkit_register(registry: Registry) -> None:
    for cls in (PredictorCorrector, LeapFrog, Symplectic, Midpoint, Euler, RK4):
        registry.add(cls)
