"""Conformance checks of kernels: moments, support, symmetry, derivatives, scaling."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numba
import numpy as np

from sphkit.contract.components import Kernel
from sphkit.testing import kernels as km
from sphkit.testing.conformance._framework import Context, require


def kernel_behaviour(ctx: Context, kernel: Kernel, example: int | None) -> None:
    support = kernel.support
    ok = ctx.rec.run(
        "kernel.support_radius",
        lambda: require(
            isinstance(support, int | float) and math.isfinite(support) and support > 0,
            f"support is {support!r}; expected a finite radius > 0 in units of h",
        ),
        example=example,
    )
    if not ok:
        return
    for dim in ctx.dims_for(kernel.dimensions):
        compiled: list[Any] = []
        if not ctx.rec.run("kernel.compiles", lambda: compiled.append(km.compiled_kernel(kernel, dim)), dim=dim, example=example):
            continue
        ck = compiled[0]
        slope = km.max_slope(kernel, dim)
        # pointwise checks evaluate a few points per call: one thread (a parallel launch costs
        # milliseconds on busy cores); the lattice sums switch to every thread themselves
        with km.numba_threads(1):
            for name, func in _KERNEL_CHECKS:
                ctx.rec.run(f"kernel.{name}", lambda func=func: func(ck, slope), dim=dim, example=example)


def _kernel_mass(ck: Any, slope: float) -> None:
    mass = km.kernel_mass(ck)
    expected = km.expected_mass(ck)
    require(
        abs(mass - expected) <= km.MASS_TOL,
        f"int W dV = {mass!r}, expected {expected!r} (1 - truncation_mass) within {km.MASS_TOL:g}: "
        "check normalisation(dim) (sigma_d) and truncation_mass(dim)",
    )


def _kernel_second_moment(ck: Any, slope: float) -> None:
    value = km.second_moment(ck)
    expected = km.expected_second_moment(ck)
    require(
        abs(value - expected) <= km.MASS_TOL,
        f"int x (x) grad W dV = {value!r} I, expected {expected!r} I within {km.MASS_TOL:g}: "
        "check dw/dq against w (sign and factor)",
    )


def _kernel_first_moment_lattice(ck: Any, slope: float) -> None:
    cells = km.LATTICE_CELLS[ck.dim]
    with km.numba_threads(numba.config.NUMBA_NUM_THREADS):
        moment = km.first_moment_lattice(ck, cells)
    tol = km.first_moment_tolerance(ck, cells)
    require(bool(np.all(np.abs(moment) <= tol)), f"lattice sum of x W = {moment.tolist()}, expected 0 within {tol:.3g}")


def _kernel_second_moment_lattice(ck: Any, slope: float) -> None:
    cells = km.LATTICE_CELLS[ck.dim]
    with km.numba_threads(numba.config.NUMBA_NUM_THREADS):
        tensor = km.second_moment_lattice(ck, cells)
    expected = km.expected_second_moment(ck) * np.eye(ck.dim)
    tol = km.second_moment_tolerance(ck, cells)
    err = float(np.abs(tensor - expected).max())
    require(err <= tol, f"lattice sum of x (x) grad W differs from {expected[0, 0]!r} I by {err:.3g} > {tol:.3g}")


def _directions(rng: np.random.Generator, n: int, dim: int) -> np.ndarray:
    v = rng.normal(size=(n, dim))
    return v / np.linalg.norm(v, axis=1)[:, None]


_H_SAMPLES = np.geomspace(1e-3, 1e3, 25)


def _kernel_support(ck: Any, slope: float) -> None:
    rng = np.random.default_rng(1)
    for h in _H_SAMPLES:
        radius = ck.support_radius(h)
        at = ck.values(np.array([radius]), h)[0]
        require(at == 0.0, f"W(support * h, h) = {at!r} for h = {h:g}; expected exactly 0")
        beyond = math.nextafter(radius, math.inf) * np.array([1.0, 1.0 + 1e-9, 1.5, 3.0])
        w = ck.values(beyond, h)
        require(bool(np.all(w == 0.0)), f"W(r, h) = {w.tolist()} beyond the support (h = {h:g}); expected 0")
        rij = (1.0 + 1e-12) * beyond[:, None] * _directions(rng, beyond.size, ck.dim)
        g = ck.gradients(rij, h)
        require(bool(np.all(g == 0.0)), f"grad W != 0 beyond the support (h = {h:g})")


def _kernel_non_negative(ck: Any, slope: float) -> None:
    fractions = np.linspace(0.0, 1.0, 1001)
    for h in (1e-3, 1.0, 1e3):
        w = ck.values(fractions * ck.support_radius(h), h)
        k = int(np.argmin(w))
        require(bool(np.all(w >= 0.0)), f"W < 0 inside the support: W({fractions[k]:.4g} R) = {w[k]!r} (h = {h:g})")


def _kernel_symmetry(ck: Any, slope: float) -> None:
    rng = np.random.default_rng(2)
    r = rng.uniform(0.0, 1.0, 200) * ck.support_radius_factor
    x = r[:, None] * _directions(rng, r.size, ck.dim)
    g_plus, g_minus = ck.gradients(x, 1.0), ck.gradients(-x, 1.0)
    require(bool(np.array_equal(g_minus, -g_plus)), "grad W(-x) != -grad W(x): the gradient must be odd")
    # radial: g parallel to x, |g - (g.x/|x|^2) x| = 0
    along = np.einsum("ij,ij->i", g_plus, x) / np.maximum(np.einsum("ij,ij->i", x, x), 1e-300)
    off = np.abs(g_plus - along[:, None] * x).max(initial=0.0)
    require(off <= 1e-12 * (np.abs(g_plus).max(initial=0.0) + 1e-300), f"grad W is not radial (off-axis part {off:.3g})")
    w_plus = ck.values(np.linalg.norm(x, axis=1), 1.0)
    w_minus = ck.values(np.linalg.norm(-x, axis=1), 1.0)
    require(bool(np.array_equal(w_plus, w_minus)), "W(-x) != W(x): the kernel must be even")


def _kernel_dwdq(ck: Any, slope: float) -> None:
    support = ck.support_radius_factor
    q = np.linspace(km.DWDQ_STEP, support - 2.0 * km.DWDQ_STEP, 3001)
    err = km.dwdq_fd_error(ck.kernel, ck.dim, q, slope=slope)
    k = int(np.argmax(err))
    require(
        err[k] <= km.DWDQ_TOL,
        f"dw/dq differs from a central difference of w by {err[k]:.3g} of max|dw/dq| at q = {q[k]:.6g} "
        f"(tolerance {km.DWDQ_TOL:g})",
    )


def _kernel_gradient_fd(ck: Any, slope: float) -> None:
    rng = np.random.default_rng(3)
    dim = ck.dim
    scale0 = ck.sigma * slope
    for _ in range(100):
        h = float(10.0 ** rng.uniform(-3, 3))
        step = km.GRADIENT_STEP * h
        r = rng.uniform(0.0, 1.0) * (ck.support_radius(h) - 2.0 * step)
        rij = r * _directions(rng, 1, dim)[0]
        gradient = ck.gradients(rij[None, :], h)[0]
        shifts = step * np.eye(dim)
        fd = (ck.values(np.linalg.norm(rij + shifts, axis=1), h) - ck.values(np.linalg.norm(rij - shifts, axis=1), h)) / (
            2.0 * step
        )
        scale = scale0 / h ** (dim + 1)
        err = float(np.abs(gradient - fd).max())
        require(
            err <= km.GRADIENT_TOL * scale,
            f"grad W differs from central differences of W by {err / scale:.3g} of max|grad W| at "
            f"r = {r / h:.6g} h, h = {h:.4g} (tolerance {km.GRADIENT_TOL:g})",
        )


def _kernel_h_scaling(ck: Any, slope: float) -> None:
    rng = np.random.default_rng(4)
    dim = ck.dim
    for _ in range(100):
        h = float(10.0 ** rng.uniform(-3, 3))
        fraction = rng.uniform(0.0, 1.2)
        if abs(fraction - 1.0) < 1e-9:
            continue
        r = fraction * ck.support_radius(h)
        value = ck.values(np.array([r]), h)[0]
        unit = ck.values(np.array([r / h]), 1.0)[0]
        require(
            abs(value - unit / h**dim) <= 1e-12 * abs(unit / h**dim) + 1e-300,
            f"W(r, h) = {value!r} but W(r/h, 1)/h^{dim} = {unit / h**dim!r} (h = {h:.4g})",
        )
        rij = r * _directions(rng, 1, dim)[0]
        g = ck.gradients(rij[None, :], h)[0]
        g1 = ck.gradients((rij / h)[None, :], 1.0)[0] / h ** (dim + 1)
        scale = ck.sigma * slope / h ** (dim + 1)
        require(
            float(np.abs(g - g1).max()) <= 1e-10 * scale + 1e-300,
            f"grad W(r, h) does not scale as grad W(r/h, 1)/h^{dim + 1} (h = {h:.4g})",
        )


_KERNEL_CHECKS: tuple[tuple[str, Callable[[Any, float], None]], ...] = (
    ("mass", _kernel_mass),
    ("second_moment", _kernel_second_moment),
    ("first_moment_lattice", _kernel_first_moment_lattice),
    ("second_moment_lattice", _kernel_second_moment_lattice),
    ("support", _kernel_support),
    ("non_negative", _kernel_non_negative),
    ("symmetry", _kernel_symmetry),
    ("dwdq_finite_difference", _kernel_dwdq),
    ("gradient_finite_difference", _kernel_gradient_fd),
    ("h_scaling", _kernel_h_scaling),
)
