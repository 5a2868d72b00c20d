"""A kernel compiled for one dimension: scalar functions for the hot loops and
array functions for everything else.

The scalar functions are what a scheme's pair loops call (they are captured as
closure constants and inlined by LLVM); the array functions evaluate values and
gradients on arrays of pairs, for tests, metrics and plugins written in numpy.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba.core.registry import CPUDispatcher

from sphkit.contract.components import Kernel, KernelFunction, KernelValueAndGradient, ShapeFunction
from sphkit.contract.errors import ConfigError, Problem
from sphkit.contract.jit import ThreadedLoop, njit, njit_parallel, prange

#: ``f(x, h, out) -> None``: a kernel evaluated on an array of pairs (``x`` distances ``[n]``
#: into ``out [n]``, or separations ``[n, dim]`` into gradients ``[n, dim]``).
ArrayFunction = Callable[[np.ndarray, float, np.ndarray], None]


def as_compiled(func: Callable[..., Any]) -> Any:
    """Return ``func`` compiled with :func:`sphkit.contract.jit.njit` unless it already is (a numba
    dispatcher, or a :class:`~sphkit.contract.jit.ThreadedLoop` from :func:`~sphkit.contract.jit.njit_parallel`)."""
    return func if isinstance(func, CPUDispatcher | ThreadedLoop) else njit(func)


@dataclass(frozen=True)
class CompiledKernel:
    """Kernel ``W(r, h) = sigma / h**dim * w(r/h)`` for one dimension.

    Attributes
    ----------
    value
        ``value(r, h) -> W``, compiled scalar function.
    gradient_factor
        ``gradient_factor(r, h) -> F`` with ``grad_i W_ij = F * (x_i - x_j)``;
        ``F = sigma / h**(dim+1) * w'(q) / r``, zero at ``r = 0``.
    value_and_gradient
        ``value_and_gradient(r, h) -> (W, F)``, the two at once: one test of the
        support and ``q = r * (1/h)`` once (within an ulp of ``value`` and ``gradient_factor``).
    support_radius_factor
        Support radius in units of ``h``.
    """

    kernel: Kernel
    dim: int
    value: KernelFunction
    gradient_factor: KernelFunction
    value_and_gradient: KernelValueAndGradient
    support_radius_factor: float
    sigma: float
    _values: ArrayFunction
    _gradients: ArrayFunction

    @classmethod
    def build(cls, kernel: Kernel, dim: int) -> CompiledKernel:
        if dim not in kernel.dimensions:
            raise ConfigError(
                [
                    Problem(
                        f"kernel {kernel.name!r} is not defined in {dim} dimensions",
                        expected=f"a dimension in {kernel.dimensions}",
                        found=str(dim),
                    )
                ]
            )
        w, dwdq = kernel.shape_functions(dim)
        w = as_compiled(w)
        dwdq = as_compiled(dwdq)
        sigma = float(kernel.normalisation(dim))
        support = float(kernel.support)
        value, gradient_factor, both = _make_scalar(w, dwdq, sigma, dim, support)
        values, gradients = _make_arrays(value, gradient_factor, dim)
        return cls(kernel, dim, value, gradient_factor, both, support, sigma, values, gradients)

    def support_radius(self, h: float) -> float:
        return self.support_radius_factor * h

    def values(self, r: np.ndarray, h: float) -> np.ndarray:
        """``W`` for an array of distances ``r`` ``[m]``."""
        r = np.ascontiguousarray(r, dtype=np.float64)
        out = np.empty_like(r)
        self._values(r.ravel(), float(h), out.ravel())
        return out

    def gradients(self, rij: np.ndarray, h: float) -> np.ndarray:
        """``grad_i W_ij`` for an array of separations ``rij = x_i - x_j`` ``[m, dim]``."""
        rij = np.ascontiguousarray(rij, dtype=np.float64).reshape(-1, self.dim)
        out = np.empty_like(rij)
        self._gradients(rij, float(h), out)
        return out


def _make_scalar(
    w: ShapeFunction, dwdq: ShapeFunction, sigma: float, dim: int, support: float
) -> tuple[KernelFunction, KernelFunction, KernelValueAndGradient]:
    # compare r with support*h (not r/h with support): the neighbour search uses
    # support*h, and fl(support*h)/h can fall below support

    @njit(inline="always")
    def value(r: float, h: float) -> float:
        if r >= support * h:
            return 0.0
        return sigma / h**dim * w(r / h)

    @njit(inline="always")
    def gradient_factor(r: float, h: float) -> float:
        if r >= support * h or r <= 0.0:
            return 0.0
        return sigma / h ** (dim + 1) * dwdq(r / h) / r

    @njit(inline="always")
    def value_and_gradient(r: float, h: float) -> tuple[float, float]:
        if r >= support * h:
            return 0.0, 0.0
        q = r * (1.0 / h)  # 1/h is the same for every pair: the compiler takes it out of the loop
        wv = sigma / h**dim * w(q)
        if r <= 0.0:
            return wv, 0.0
        return wv, sigma / h ** (dim + 1) * dwdq(q) / r

    return value, gradient_factor, value_and_gradient


def _make_arrays(value: KernelFunction, gradient_factor: KernelFunction, dim: int) -> tuple[ArrayFunction, ArrayFunction]:
    @njit_parallel
    def values(r: np.ndarray, h: float, out: np.ndarray) -> None:
        for k in prange(r.shape[0]):
            out[k] = value(r[k], h)

    @njit_parallel
    def gradients(rij: np.ndarray, h: float, out: np.ndarray) -> None:
        for k in prange(rij.shape[0]):
            r2 = 0.0
            for d in range(dim):
                r2 += rij[k, d] * rij[k, d]
            f = gradient_factor(np.sqrt(r2), h)
            for d in range(dim):
                out[k, d] = f * rij[k, d]

    return values, gradients
