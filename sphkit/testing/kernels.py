"""Measurements of a kernel's moments and derivatives, shared by the conformance
kit (:mod:`sphkit.testing.conformance`), sphkit's own tests
(``tests/test_kernels.py``) and ``benchmarks/kernel_moments.py``.

Every function works on a :class:`~sphkit.numerics.kernel_eval.CompiledKernel` (or on the
kernel's shape functions) at ``h = 1`` unless told otherwise.

What is measured, and the tolerances the kit and the tests apply
--------------------------------------------------------------------
- ``int W dV = 1``: composite Gauss-Legendre in ``r`` (:func:`radial_rule`, 240
  panels of 8 nodes on ``[0, R]``, with the surface factor ``S_d r^(d-1)``),
  within :data:`MASS_TOL` of one minus the mass a truncated kernel declares it
  loses (``Kernel.truncation_mass``).
- ``int x (x) grad W dV = -I``: the radial form ``(S_d/d) int r^d W'(r) dr`` (the
  tensor is isotropic), within :data:`MASS_TOL` of ``-(M - W(R-) |B_R|)``, the
  exact value for a kernel of mass ``M`` that jumps by ``W(R-)`` at its support
  radius ``R`` (``W(R-) = 0`` for a continuous kernel, giving ``-I``).
- First moment and full second-moment tensor as sums over a shifted Cartesian
  lattice (not symmetric about the origin, so nothing cancels by construction),
  through ``CompiledKernel.values`` and ``.gradients``: within
  :data:`LATTICE_TOL` plus ``J A dx``, a bound for the lattice-sum error of an
  integrand that jumps by ``J`` across the cut sphere of area ``A`` (zero for a
  continuous kernel); see :func:`first_moment_tolerance` and
  :func:`second_moment_tolerance`.
- ``dw/dq`` against a central difference of ``w`` with step :data:`DWDQ_STEP`:
  within :data:`DWDQ_TOL` of the kernel's largest slope ``max |dw/dq|``,
  anywhere in ``[step, R - step]`` (breakpoints included: for a C2 kernel the
  difference is O(step^2) there too).
- Gradients against central differences of the values in each direction, step
  :data:`GRADIENT_STEP` ``h``: within :data:`GRADIENT_TOL` of the largest
  gradient ``sigma max|w'| / h^(d+1)``.
- Scaling with ``h``: relative ``1e-12`` (values), ``1e-10`` of the largest
  gradient (gradients).
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from contextlib import contextmanager

import numba
import numpy as np

from sphkit.contract.components import Kernel
from sphkit.numerics.kernel_eval import CompiledKernel

__all__ = [
    "BALL_VOLUME",
    "DWDQ_STEP",
    "DWDQ_TOL",
    "GRADIENT_STEP",
    "GRADIENT_TOL",
    "LATTICE_CELLS",
    "LATTICE_TOL",
    "MASS_TOL",
    "SPHERE_AREA",
    "compiled_kernel",
    "cut_slope",
    "cut_sphere_area",
    "cut_value",
    "dwdq_fd_error",
    "expected_mass",
    "expected_second_moment",
    "first_moment_lattice",
    "first_moment_tolerance",
    "kernel_mass",
    "lattice",
    "lattice_spacing",
    "max_slope",
    "numba_threads",
    "radial_derivative",
    "radial_rule",
    "second_moment",
    "second_moment_lattice",
    "second_moment_tolerance",
]

MASS_TOL = 1e-8
LATTICE_TOL = 1e-6
DWDQ_STEP = 1e-5
DWDQ_TOL = 1e-7
GRADIENT_STEP = 1e-5
GRADIENT_TOL = 1e-6

#: Lattice cells per support radius for the lattice sums, by dimension.
LATTICE_CELLS = {1: 400, 2: 60, 3: 30}
#: Area of the unit sphere in R^d (the surface factor of a radial integral).
SPHERE_AREA = {1: 2.0, 2: 2.0 * math.pi, 3: 4.0 * math.pi}
#: Volume of the unit ball in R^d.
BALL_VOLUME = {1: 2.0, 2: math.pi, 3: 4.0 * math.pi / 3.0}

_COMPILED: dict[tuple[str, str, str, int], CompiledKernel] = {}


def compiled_kernel(kernel: Kernel, dim: int) -> CompiledKernel:
    """``CompiledKernel.build(kernel, dim)``, built once per process for each kernel
    class, parameter set and dimension, with its array functions already compiled
    (so that the first measurement does not pay for the compilation)."""
    key = (
        type(kernel).__module__,
        type(kernel).__qualname__,
        json.dumps(kernel.params.model_dump(mode="json"), sort_keys=True),
        dim,
    )
    ck = _COMPILED.get(key)
    if ck is None:
        ck = CompiledKernel.build(kernel, dim)
        ck.values(np.array([0.5]), 1.0)
        ck.gradients(np.full((1, dim), 0.5), 1.0)
        _COMPILED[key] = ck
    return ck


def radial_rule(radius: float, panels: int, order: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Composite Gauss-Legendre nodes and weights on ``[0, radius]``.

    With a panel count divisible by the support radius (240 is, for 2 and 3),
    integer breakpoints of piecewise kernels fall on panel edges.
    """
    x, w = np.polynomial.legendre.leggauss(order)
    edges = np.linspace(0.0, radius, panels + 1)
    half = 0.5 * np.diff(edges)
    mid = 0.5 * (edges[1:] + edges[:-1])
    nodes = (mid[:, None] + half[:, None] * x[None, :]).ravel()
    weights = (half[:, None] * w[None, :]).ravel()
    return nodes, weights


def radial_derivative(ck: CompiledKernel, r: np.ndarray, h: float = 1.0) -> np.ndarray:
    """``dW/dr`` at distances ``r`` ``[n]``, from ``CompiledKernel.gradients`` along ``x``."""
    rij = np.zeros((r.size, ck.dim))
    rij[:, 0] = r
    return ck.gradients(rij, h)[:, 0]


def kernel_mass(ck: CompiledKernel, panels: int = 240) -> float:
    """``int W dV`` at ``h = 1``, by the radial quadrature."""
    r, w = radial_rule(ck.support_radius_factor, panels)
    return float(SPHERE_AREA[ck.dim] * np.sum(w * r ** (ck.dim - 1) * ck.values(r, 1.0)))


def second_moment(ck: CompiledKernel, panels: int = 240) -> float:
    """The diagonal entry of ``int x (x) grad W dV`` at ``h = 1``, by the radial quadrature.

    For a radial kernel the tensor is ``(S_d/d) int r^d W'(r) dr I``.
    """
    r, w = radial_rule(ck.support_radius_factor, panels)
    d = ck.dim
    return float(SPHERE_AREA[d] / d * np.sum(w * r**d * radial_derivative(ck, r)))


def cut_value(ck: CompiledKernel) -> float:
    """``W`` just inside the support radius at ``h = 1``: the jump at the cut."""
    return float(ck.values(np.array([math.nextafter(ck.support_radius_factor, 0.0)]), 1.0)[0])


def cut_slope(ck: CompiledKernel) -> float:
    """``|dW/dr|`` just inside the support radius at ``h = 1``."""
    r = np.array([math.nextafter(ck.support_radius_factor, 0.0)])
    return float(abs(radial_derivative(ck, r)[0]))


def expected_mass(ck: CompiledKernel) -> float:
    """``1 - truncation_mass``: the mass the kernel declares."""
    return 1.0 - ck.kernel.truncation_mass(ck.dim)


def expected_second_moment(ck: CompiledKernel) -> float:
    """``-(M - W(R-) |B_R|)``: integration by parts for a kernel with a jump at ``R``."""
    radius = ck.support_radius_factor
    return -(expected_mass(ck) - cut_value(ck) * BALL_VOLUME[ck.dim] * radius**ck.dim)


def lattice_spacing(ck: CompiledKernel, cells: int) -> float:
    return ck.support_radius_factor / cells


def lattice(ck: CompiledKernel, cells: int, offset: float = 0.3183) -> np.ndarray:
    """Points ``[n, dim]`` of a Cartesian lattice covering the support at ``h = 1``,
    ``cells`` spacings per support radius, shifted by ``offset`` spacings off the
    origin (so that no sum cancels by symmetry)."""
    dx = lattice_spacing(ck, cells)
    axis = (np.arange(-cells - 1, cells + 1) + offset) * dx
    axes = np.meshgrid(*([axis] * ck.dim), indexing="ij")
    return np.stack(axes, axis=-1).reshape(-1, ck.dim)


def first_moment_lattice(ck: CompiledKernel, cells: int) -> np.ndarray:
    """``int x W dV`` ``[dim]`` as a lattice sum."""
    x = lattice(ck, cells)
    w = ck.values(np.sqrt(np.sum(x * x, axis=1)), 1.0)
    return lattice_spacing(ck, cells) ** ck.dim * np.sum(x * w[:, None], axis=0)


def second_moment_lattice(ck: CompiledKernel, cells: int) -> np.ndarray:
    """``int x (x) grad W dV`` ``[dim, dim]`` as a lattice sum."""
    x = lattice(ck, cells)
    return lattice_spacing(ck, cells) ** ck.dim * np.einsum("ki,kj->ij", x, ck.gradients(x, 1.0))


def cut_sphere_area(ck: CompiledKernel) -> float:
    return SPHERE_AREA[ck.dim] * ck.support_radius_factor ** (ck.dim - 1)


def first_moment_tolerance(ck: CompiledKernel, cells: int) -> float:
    """Bound on ``|int x W dV|`` computed by :func:`first_moment_lattice`."""
    jump = ck.support_radius_factor * cut_value(ck)
    return LATTICE_TOL + jump * cut_sphere_area(ck) * lattice_spacing(ck, cells)


def second_moment_tolerance(ck: CompiledKernel, cells: int) -> float:
    """Bound on the error of :func:`second_moment_lattice` against :func:`expected_second_moment`."""
    jump = ck.support_radius_factor * cut_slope(ck)
    return LATTICE_TOL + jump * cut_sphere_area(ck) * lattice_spacing(ck, cells)


def dwdq_fd_error(
    kernel: Kernel, dim: int, q: np.ndarray, step: float = DWDQ_STEP, slope: float | None = None
) -> np.ndarray:
    """``|dw/dq - (w(q+s) - w(q-s)) / 2s| / max|dw/dq|`` at each ``q`` ``[n]``.

    ``slope`` is ``max|dw/dq|``, by default from :func:`max_slope`.
    """
    w, dwdq = kernel.shape_functions(dim)
    exact = np.array([dwdq(float(x)) for x in q])
    fd = np.array([(w(float(x) + step) - w(float(x) - step)) / (2.0 * step) for x in q])
    return np.abs(exact - fd) / (slope if slope is not None else max_slope(kernel, dim))


def max_slope(kernel: Kernel, dim: int) -> float:
    """``max |dw/dq|`` on a grid of 4001 points of ``[0, support]``."""
    _, dwdq = kernel.shape_functions(dim)
    return max(abs(dwdq(float(x))) for x in np.linspace(0.0, kernel.support, 4001))


@contextmanager
def numba_threads(n: int) -> Iterator[None]:
    """Run numba's parallel loops on ``n`` threads inside the block.

    Launching a parallel region costs milliseconds when the cores are busy, so
    checks that evaluate a handful of points run on one thread.
    """
    previous = numba.get_num_threads()
    numba.set_num_threads(max(1, min(n, numba.config.NUMBA_NUM_THREADS)))
    try:
        yield
    finally:
        numba.set_num_threads(previous)
