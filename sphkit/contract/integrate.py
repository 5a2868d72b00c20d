"""What a time integrator works on, and the generic steppers built-ins are made of.

An integrator sees a :class:`System`: the packed particle array ``P`` whose
first ``n_evolved`` columns are the evolved state ``y = [x | v | rho | ...]``,
and ``evaluate()``, which fills ``R[n, n_evolved]`` with ``dy/dt`` at the
current ``P``. The position rate ``R[:, x]`` is the advection velocity (``v``,
or ``v*`` with XSPH), so ``delta = R[:, x] - v`` is the filter's correction.

Two generic steppers cover most methods as data:

- :class:`RungeKuttaStepper`, an explicit Runge-Kutta method from its Butcher
  table (Euler, RK4, ...);
- :class:`SplittingStepper`, a sequence of drifts (``x += c dt (v + delta)``)
  and kicks (``v += c dt a``, ``rho += c dt drho/dt``), re-evaluating rates
  only when positions changed since the last evaluation (leap-frog, position
  Verlet, Forest-Ruth-like methods), at the time-centred velocity and density.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sphkit.contract.jit import njit_parallel, njit_particles, prange


class System:
    """The state an integrator advances.

    Attributes
    ----------
    P
        Packed particle array ``[n, ncols]``; columns ``[0, n_evolved)`` are evolved.
    R
        Rates ``[n, n_evolved]`` from the last :meth:`evaluate`.
    dim
        Space dimensions; ``x`` is columns ``[0, dim)``, ``v`` is ``[dim, 2 dim)``,
        the other evolved fields (density first) ``[2 dim, n_evolved)``.
    t
        Current time (integrators advance it through :meth:`advance_time`).
    """

    def __init__(self, P: np.ndarray, n_evolved: int, dim: int, evaluate: Callable[[np.ndarray, float], None]):
        self.P = P
        self.n_evolved = n_evolved
        self.dim = dim
        self.R = np.zeros((P.shape[0], n_evolved))
        self._evaluate = evaluate
        self.t = 0.0
        self.evaluations = 0
        #: Whether ``R`` holds the rates of the current ``P`` (integrators clear it when they move P).
        self.rates_current = False

    @property
    def n(self) -> int:
        return self.P.shape[0]

    def evaluate(self) -> np.ndarray:
        """Compute the rates at the current state into ``R`` (and return it)."""
        self._evaluate(self.R, self.t)
        self.evaluations += 1
        self.rates_current = True
        return self.R

    def ensure_rates(self) -> np.ndarray:
        """The rates at the current state, evaluating only if they are stale."""
        return self.R if self.rates_current else self.evaluate()

    def state_changed(self) -> None:
        self.rates_current = False


# -- compiled block updates ------------------------------------------------------------


@njit_particles
def _lincomb(out: np.ndarray, a: np.ndarray, b: np.ndarray, cb: float, c0: int, c1: int) -> None:
    """``out[:, c0:c1] = a[:, c0:c1] + cb * b[:, c0:c1]``."""
    for i in prange(out.shape[0]):
        for c in range(c0, c1):
            out[i, c] = a[i, c] + cb * b[i, c]


@njit_particles
def _store_delta(R: np.ndarray, P: np.ndarray, dim: int, delta: np.ndarray) -> None:
    """``delta = R_x - v`` at the state the rates were evaluated at."""
    for i in prange(P.shape[0]):
        for a in range(dim):
            delta[i, a] = R[i, a] - P[i, dim + a]


def copy_evolved(system: System, out: np.ndarray | None = None) -> np.ndarray:
    """A copy of the evolved block ``y``."""
    if out is None:
        return np.array(system.P[:, : system.n_evolved])
    _copy_block(out, system.P, system.n_evolved)
    return out


def filter_correction(system: System, out: np.ndarray | None = None) -> np.ndarray:
    """``delta = R_x - v`` for the rates in ``system.R`` (zero without a velocity filter)."""
    if out is None:
        out = np.empty((system.n, system.dim))
    _store_delta(system.R, system.P, system.dim, out)
    return out


# -- Runge-Kutta from a Butcher table ---------------------------------------------------------


@dataclass(frozen=True)
class ButcherTable:
    """An explicit Runge-Kutta method: ``a`` (strictly lower triangular), ``b``, ``c``."""

    a: tuple[tuple[float, ...], ...]
    b: tuple[float, ...]
    c: tuple[float, ...]

    def __post_init__(self) -> None:
        s = len(self.b)
        if len(self.a) != s or len(self.c) != s:
            raise ValueError("Butcher table: a, b and c must have the same number of stages")
        for i, row in enumerate(self.a):
            if len(row) != s or any(row[j] != 0.0 for j in range(i, s)):
                raise ValueError("Butcher table: a must be strictly lower triangular (explicit method)")
        if abs(sum(self.b) - 1.0) > 1e-12:
            raise ValueError("Butcher table: the weights b must sum to 1")


class RungeKuttaStepper:
    """Explicit Runge-Kutta over the evolved block, one evaluation per stage."""

    def __init__(self, system: System, table: ButcherTable):
        self.system = system
        self.table = table
        s = len(table.b)
        self.y0 = np.empty((system.n, system.n_evolved))
        #: the stage rates ``k[i] = f(t_n + c_i dt, y_n + dt sum_j a_ij k_j)``, ``[s, n, n_evolved]``
        self.k = np.empty((s, system.n, system.n_evolved))
        self._a = np.array([list(row) for row in table.a], dtype=np.float64)
        self._b = np.array(table.b, dtype=np.float64)

    def step(self, dt: float) -> None:
        sys_, tab = self.system, self.table
        ne = sys_.n_evolved
        P = sys_.P
        copy_evolved(sys_, self.y0)
        t0 = sys_.t
        for i in range(len(tab.b)):
            if i > 0:
                _combine(P, self.y0, self.k, self._a[i], i, dt, ne)
                sys_.t = t0 + tab.c[i] * dt
                sys_.state_changed()
                _copy_block(self.k[i], sys_.evaluate(), ne)
            else:
                _copy_block(self.k[0], sys_.ensure_rates(), ne)
        _combine(P, self.y0, self.k, self._b, len(tab.b), dt, ne)
        sys_.t = t0 + dt
        sys_.state_changed()


@njit_particles
def _combine(P: np.ndarray, y0: np.ndarray, k: np.ndarray, coeffs: np.ndarray, stages: int, dt: float, ne: int) -> None:
    """``P[:, :ne] = y0 + sum_{j < stages} (dt coeffs[j]) k[j]``, the terms added in
    order of ``j`` and zero coefficients skipped (as a sequence of axpys would)."""
    for i in prange(P.shape[0]):
        for c in range(ne):
            y = y0[i, c]
            for j in range(stages):
                if coeffs[j] != 0.0:
                    y = y + (dt * coeffs[j]) * k[j, i, c]
            P[i, c] = y


@njit_particles
def _copy_block(out: np.ndarray, a: np.ndarray, ne: int) -> None:
    for i in prange(out.shape[0]):
        for c in range(ne):
            out[i, c] = a[i, c]


# -- splitting methods ---------------------------------------------------------------------


@dataclass(frozen=True)
class Splitting:
    """A splitting method: a sequence of ``("drift", c)`` and ``("kick", c)`` substeps.

    The drift coefficients sum to one and so do the kick coefficients.
    """

    steps: tuple[tuple[str, float], ...]

    def __post_init__(self) -> None:
        for kind, _ in self.steps:
            if kind not in ("drift", "kick"):
                raise ValueError(f"splitting substep must be 'drift' or 'kick', not {kind!r}")
        for kind in ("drift", "kick"):
            total = sum(c for k, c in self.steps if k == kind)
            if abs(total - 1.0) > 1e-12:
                raise ValueError(f"splitting: {kind} coefficients sum to {total}, not 1")

    @property
    def evaluations_per_step(self) -> int:
        """Rate evaluations per step once running: kicks with a drift since the previous kick."""
        kinds = [k for k, _ in self.steps]
        count = 0
        for idx, kind in enumerate(kinds):
            if kind != "kick":
                continue
            back = idx - 1
            while kinds[back % len(kinds)] != "kick":  # walk back cyclically to the previous kick
                if kinds[back % len(kinds)] == "drift":
                    count += 1
                    break
                back -= 1
        return max(count, 1)


class SplittingStepper:
    """Advance a :class:`System` by a :class:`Splitting`.

    A kick uses the rates at the current positions: it evaluates them when the
    positions moved since the last evaluation and reuses them otherwise (so a
    kick-drift-kick step costs one evaluation). SPH rates also depend on the
    velocity and density (continuity, viscosity), which a kick changes
    impulsively; the evaluation therefore sees them at the centre of the
    impulse: the kicks between two drifts form one impulse of total
    coefficient ``C``, and before evaluating, the velocity and density are
    predicted to ``y + (C/2) dt dy/dt`` with the previous rates (then
    restored). This keeps the method's order for velocity-dependent rates and
    changes nothing for forces that depend on positions only.
    """

    def __init__(self, system: System, splitting: Splitting):
        self.system = system
        self.splitting = splitting
        self.delta = np.zeros((system.n, system.dim))
        self.saved = np.zeros((system.n, system.n_evolved))
        self._have_rates = False
        self._moved = False
        kinds = [k for k, _ in splitting.steps]
        coeffs = [c for _, c in splitting.steps]
        m = len(kinds)
        self._impulse = []
        for idx, kind in enumerate(kinds):
            total = 0.0
            if kind == "kick":
                # the run of kicks around idx, cyclically, bounded by drifts
                back = idx
                while kinds[(back - 1) % m] == "kick" and (back - 1) % m != idx:
                    back -= 1
                fwd = back
                while True:
                    total += coeffs[fwd % m]
                    if kinds[(fwd + 1) % m] != "kick" or (fwd + 1) % m == back % m:
                        break
                    fwd += 1
            self._impulse.append(total)

    def step(self, dt: float) -> None:
        s = self.system
        ne, dim = s.n_evolved, s.dim
        t0 = s.t
        drifted = 0.0
        for idx, (kind, c) in enumerate(self.splitting.steps):
            if kind == "drift":
                if not self._have_rates:
                    s.ensure_rates()
                    filter_correction(s, self.delta)
                    self._have_rates = True
                _drift_with(s.P, self.delta, c * dt, dim)
                drifted += c
                s.t = t0 + drifted * dt
                self._moved = True
                s.state_changed()
            else:
                if not self._have_rates:
                    s.ensure_rates()  # the start: state and rates are synchronous
                    self._have_rates = True
                    filter_correction(s, self.delta)
                elif self._moved:
                    half = 0.5 * self._impulse[idx] * dt
                    self.saved[:, dim:] = s.P[:, dim:ne]
                    _lincomb(s.P, s.P, s.R, half, dim, ne)
                    s.state_changed()
                    s.evaluate()
                    filter_correction(s, self.delta)
                    s.P[:, dim:ne] = self.saved[:, dim:]
                self._moved = False
                _lincomb(s.P, s.P, s.R, c * dt, dim, ne)
        s.t = t0 + dt
        s.state_changed()


@njit_particles
def _drift_with(P: np.ndarray, delta: np.ndarray, c: float, dim: int) -> None:
    for i in prange(P.shape[0]):
        for a in range(dim):
            P[i, a] += c * (P[i, dim + a] + delta[i, a])



# -- checkpoints -----------------------------------------------------------------------------


def stepper_state(stepper: object) -> tuple[dict[str, np.ndarray], dict[str, object]]:
    """A stepper's state for a checkpoint: its numpy arrays (and lists of arrays) and
    its plain numbers and flags. References to the :class:`System` and other
    objects are structure, rebuilt with the stepper, not state."""
    arrays: dict[str, np.ndarray] = {}
    scalars: dict[str, object] = {}
    for name, value in vars(stepper).items():
        if isinstance(value, np.ndarray):
            arrays[name] = np.array(value)
        elif isinstance(value, bool | int | float) or value is None:
            scalars[name] = value
        elif isinstance(value, list) and value and all(isinstance(v, np.ndarray) for v in value):
            scalars[f"{name}#len"] = len(value)
            for k, v in enumerate(value):
                arrays[f"{name}[{k}]"] = np.array(v)
    return arrays, scalars


def restore_stepper(stepper: object, arrays: dict[str, np.ndarray], scalars: dict[str, object]) -> None:
    """Undo :func:`stepper_state` on a freshly made stepper of the same kind."""
    for name, value in scalars.items():
        if name.endswith("#len"):
            base = name[: -len("#len")]
            target = getattr(stepper, base)
            for k in range(int(value)):  # type: ignore[call-overload]
                target[k][...] = arrays[f"{base}[{k}]"]
        else:
            setattr(stepper, name, value)
    for name, value in arrays.items():
        if "[" in name:
            continue
        current = getattr(stepper, name, None)
        if isinstance(current, np.ndarray) and current.shape == value.shape:
            current[...] = value
        else:
            setattr(stepper, name, np.array(value))
