"""Time-step control: fixed, or adaptive from the acoustic, force and viscous criteria.

.. math::
    \\Delta t = \\min\\Big( C_{cfl} \\frac{h}{\\max_i (c_i + |\\mathbf v_i|)},\\;
        C_f \\sqrt{\\frac{h}{\\max_i |\\mathbf a_i|}},\\; C_\\nu \\frac{h^2}{\\nu} \\Big)

(Monaghan 1992; Morris, Fox & Zhu 1997), each factor a parameter, optionally
capped by ``dt_max``. The viscous criterion applies only when the viscosity
model has a kinematic viscosity.

PySPH's criterion (``signal="pysph"``, as PySPH 1.0b2's WCSPH momentum equation and
integrator compute it) takes the signal speed over the pairs within the kernel's
support instead, with the reference sound speed ``c0`` and no particle speed,

.. math::
    \\Delta t = C_{cfl} \\min\\Big( \\frac{h}{\\max_{ij} \\big(c_0 + h |\\mathbf v_{ij}\\cdot\\mathbf r_{ij}| / r_{ij}^2\\big)},\\;
        \\sqrt{\\frac{h}{\\max_i |\\mathbf a_i|}} \\Big)

(pairs with ``r_ij^2 > 1e-12``; set ``force_factor = cfl`` for PySPH's force limit) and,
with ``ramp_steps = N`` (PySPH's ``n_damp``, 50 in its examples), scales the first
``N`` steps ``k = 0, 1, ...`` by ``(sin(pi (k + 1)/N - pi/2) + 1)/2``. As in PySPH, the
pair signal is that of the last rate evaluation (the midpoint of the previous step with
the midpoint rule), measured in the formulation's pair loop when it is built with
:func:`sphkit.numerics.pairloop.pairwise_loop` (the built-ins); for other formulations a pass
over the pairs measures it at the step's start.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sphkit.contract.jit import njit_parallel, njit_particles, prange
from sphkit.numerics.state import Layout


@dataclass(frozen=True)
class TimestepControl:
    mode: str = "adaptive"
    cfl: float = 0.3
    force_factor: float = 0.25
    viscous_factor: float = 0.125
    dt: float | None = None
    dt_max: float | None = None
    #: ``"sound_and_speed"``: ``max_i (c_i + |v_i|)``; ``"pysph"``: PySPH's pair signal (see the module).
    signal: str = "sound_and_speed"
    #: PySPH's start-up ramp: the first ``ramp_steps`` steps are shortened (``0``: none).
    ramp_steps: int = 0
    #: For ``signal="pysph"``: the reference sound speed and the support radius in units of ``h``.
    c0: float = 0.0
    support: float = 2.0

    @property
    def uses_pairs(self) -> bool:
        """Whether :meth:`compute` needs the neighbour list (``pairs``)."""
        return self.mode != "fixed" and self.signal == "pysph"

    def compute(
        self,
        P: np.ndarray,
        R: np.ndarray,
        layout: Layout,
        h: float,
        nu: float | None,
        pairs: tuple[np.ndarray, np.ndarray] | None = None,
        step: int = 0,
        approach: float = math.nan,
    ) -> tuple[float, str]:
        """Return ``(dt, criterion)`` for the state ``P`` with rates ``R``, before step
        number ``step`` (from 0). For PySPH's criterion (:attr:`uses_pairs`), ``approach``
        is ``max |v_ij . r_ij| / r_ij^2`` over the pairs if the last rate evaluation
        measured it (as PySPH does, in its momentum equation), else ``pairs = (offsets,
        indices)`` gives the pairs to measure it on at ``P``."""
        if self.mode == "fixed":
            assert self.dt is not None
            return float(self.dt), "fixed"
        signal, amax = _maxima(P, R, layout.dim, layout.offset("v"), layout.offset("c"))
        if self.signal == "pysph" and math.isfinite(approach):
            signal = self.c0 + h * approach
        elif self.signal == "pysph":
            if pairs is None:
                raise ValueError("PySPH's time-step criterion needs the neighbour list or the measured pair signal")
            signal = _pair_signal(P, pairs[0], pairs[1], layout.dim, layout.offset("x"), layout.offset("v"), h, self.support * h, self.c0)
        elif self.signal != "sound_and_speed":
            raise ValueError(f"unknown time-step signal {self.signal!r}: 'sound_and_speed' or 'pysph'")
        candidates = {"acoustic": self.cfl * h / signal if signal > 0.0 else math.inf}
        if amax > 0.0:
            candidates["force"] = self.force_factor * math.sqrt(h / amax)
        if nu:
            candidates["viscous"] = self.viscous_factor * h * h / nu
        if self.dt_max is not None:
            candidates["dt_max"] = float(self.dt_max)
        name = min(candidates, key=candidates.__getitem__)
        dt = candidates[name]
        if step < self.ramp_steps:
            dt *= 0.5 * (math.sin(math.pi * (-0.5 + (step + 1) / float(self.ramp_steps))) + 1.0)
            name += " (ramp)"
        return dt, name


def _pair_signal(P: np.ndarray, offsets: np.ndarray, indices: np.ndarray, dim: int, ox: int, ov: int, h: float, radius: float, c0: float) -> float:
    """``max_ij (c0 + h |v_ij . r_ij| / r_ij^2)`` over the listed pairs closer than ``radius``."""
    return float(_pair_signal_loop(dim, ox, ov)(P, offsets, indices, h, radius * radius, c0))


@functools.cache
def _pair_signal_loop(dim: int, ox: int, ov: int) -> Callable[[np.ndarray, np.ndarray, np.ndarray, float, float, float], float]:
    """The compiled pass of :func:`_pair_signal` for one dimension and layout (the sums
    over the dimensions unrolled). Each unordered pair is visited once (``j > i``: the
    signal is symmetric) and compared by ``|v_ij . r_ij| > m r_ij^2`` with the largest
    ratio ``m`` so far, so that only a new maximum costs a division."""

    @njit_parallel
    def pair_signal(P: np.ndarray, offsets: np.ndarray, indices: np.ndarray, h: float, r2max: float, c0: float) -> float:
        n = P.shape[0]
        nchunks = max(1, min(n, 64))
        out = np.zeros(nchunks)
        for c in prange(nchunks):
            best = 0.0  # max |v_ij . r_ij| / r_ij^2 in this chunk
            for i in range(c * n // nchunks, (c + 1) * n // nchunks):
                for k in range(offsets[i], offsets[i + 1]):
                    j = indices[k]
                    if j <= i:
                        continue
                    dx = P[i, ox] - P[j, ox]
                    r2 = dx * dx
                    vr = (P[i, ov] - P[j, ov]) * dx
                    if dim > 1:
                        dy = P[i, ox + 1] - P[j, ox + 1]
                        r2 += dy * dy
                        vr += (P[i, ov + 1] - P[j, ov + 1]) * dy
                    if dim > 2:
                        dz = P[i, ox + 2] - P[j, ox + 2]
                        r2 += dz * dz
                        vr += (P[i, ov + 2] - P[j, ov + 2]) * dz
                    if r2 > 1e-12 and r2 < r2max and abs(vr) > best * r2:
                        best = abs(vr) / r2
            out[c] = best
        return c0 + h * out.max()

    return pair_signal


@njit_particles
def _maxima(P: np.ndarray, R: np.ndarray, dim: int, ov: int, oc: int) -> tuple[float, float]:
    """``max_i (c_i + |v_i|)`` and ``max_i |a_i|`` (the acceleration in ``R``'s ``v`` columns)."""
    n = P.shape[0]
    nchunks = max(1, min(n, 64))
    sig = np.zeros(nchunks)
    acc = np.zeros(nchunks)
    for c in prange(nchunks):
        s_max = 0.0
        a_max = 0.0
        for i in range(c * n // nchunks, (c + 1) * n // nchunks):
            v2 = 0.0
            a2 = 0.0
            for d in range(dim):
                v2 += P[i, ov + d] * P[i, ov + d]
                a2 += R[i, ov + d] * R[i, ov + d]
            s = P[i, oc] + math.sqrt(v2)
            if s > s_max:
                s_max = s
            if a2 > a_max:
                a_max = a2
        sig[c] = s_max
        acc[c] = a_max
    return sig.max(), math.sqrt(acc.max())
