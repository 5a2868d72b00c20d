"""Every registered kernel, in every dimension it declares: moments, support, sign,
derivatives and scaling.

The measurements (quadratures, lattice sums, finite differences) and their
tolerances are :mod:`sphkit.testing.kernels`, shared with the conformance kit
and ``benchmarks/kernel_moments.py``; its docstring explains each tolerance.
These tests explore them with hypothesis; the kit runs the same checks on
fixed samples.

The property tests evaluate a handful of points per example, so they run numba
with one thread: launching a parallel region costs milliseconds when the cores
are busy (another test worker, another job), microseconds otherwise. The lattice
tests, on arrays of 10^4 to 10^5 points, use every thread.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numba
import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

import sphkit
from sphkit import Kernel
from sphkit.numerics.kernel_eval import CompiledKernel
from sphkit.testing.kernels import (
    DWDQ_STEP,
    DWDQ_TOL,
    GRADIENT_STEP,
    GRADIENT_TOL,
    LATTICE_CELLS,
    MASS_TOL,
    compiled_kernel,
    dwdq_fd_error,
    expected_mass,
    expected_second_moment,
    first_moment_lattice,
    first_moment_tolerance,
    kernel_mass,
    max_slope,
    numba_threads,
    second_moment,
    second_moment_lattice,
    second_moment_tolerance,
)

#: Mass a truncated kernel loses against its untruncated normalisation, from
#: closed forms, to check the kernels' own ``truncation_mass`` independently.
TRUNCATED_MASS: dict[str, dict[int, float]] = {
    "gaussian": {
        1: math.erfc(3.0),
        2: math.exp(-9.0),
        3: math.erfc(3.0) + 6.0 / math.sqrt(math.pi) * math.exp(-9.0),
    },
}


# -- the cases -------------------------------------------------------------------


@dataclass(frozen=True)
class KernelCase:
    """A registered kernel compiled for one of its dimensions."""

    compiled: CompiledKernel
    #: ``max |dw/dq|`` on the support.
    slope: float

    @property
    def kernel(self) -> Kernel:
        return self.compiled.kernel

    @property
    def dim(self) -> int:
        return self.compiled.dim

    @property
    def support(self) -> float:
        return self.compiled.support_radius_factor

    @property
    def gradient_scale(self) -> float:
        """``sigma max|w'|`` (the largest ``|grad W|`` at ``h = 1``)."""
        return self.compiled.sigma * self.slope


def _kernel_params() -> list[object]:
    registry = sphkit.build_registry()
    return [
        pytest.param((entry.component, dim), id=f"{entry.name}-{dim}d")
        for entry in registry.entries("kernel")
        for dim in entry.component.dimensions
    ]


@pytest.fixture(scope="module", params=_kernel_params())
def case(request: pytest.FixtureRequest) -> KernelCase:
    cls, dim = request.param
    kernel = cls()
    # compiled now (once per process, shared with the conformance kit), not inside a timed example
    compiled = compiled_kernel(kernel, dim)
    return KernelCase(compiled, max_slope(kernel, dim))


@pytest.fixture(scope="module", autouse=True)
def _one_numba_thread() -> Iterator[None]:
    with numba_threads(1):
        yield


def test_builtin_kernels_are_registered() -> None:
    names = set(sphkit.build_registry().names("kernel"))
    assert {"cubic_spline", "quintic_spline", "wendland_c2", "wendland_c4", "gaussian"} <= names


# -- moments ---------------------------------------------------------------------


def test_mass_is_one(case: KernelCase) -> None:
    mass = kernel_mass(case.compiled)
    assert abs(mass - expected_mass(case.compiled)) <= MASS_TOL
    assert abs(mass - 1.0) <= (1.0 - expected_mass(case.compiled)) + MASS_TOL


def test_declared_truncation_mass_matches_closed_forms(case: KernelCase) -> None:
    expected = TRUNCATED_MASS.get(case.kernel.name, {}).get(case.dim)
    if expected is not None:
        assert case.kernel.truncation_mass(case.dim) == pytest.approx(expected, rel=1e-12)


def test_second_moment_is_minus_identity(case: KernelCase) -> None:
    diagonal = second_moment(case.compiled)
    assert abs(diagonal - expected_second_moment(case.compiled)) <= MASS_TOL
    if case.kernel.truncation_mass(case.dim) == 0.0:
        assert abs(diagonal + 1.0) <= MASS_TOL


def test_first_moment_vanishes_on_a_lattice(case: KernelCase) -> None:
    cells = LATTICE_CELLS[case.dim]
    ck = case.compiled
    tol = first_moment_tolerance(ck, cells)
    with numba_threads(numba.config.NUMBA_NUM_THREADS):
        moment = first_moment_lattice(ck, cells)
    np.testing.assert_array_less(np.abs(moment), tol)


def test_second_moment_tensor_on_a_lattice(case: KernelCase) -> None:
    cells = LATTICE_CELLS[case.dim]
    ck = case.compiled
    tol = second_moment_tolerance(ck, cells)
    with numba_threads(numba.config.NUMBA_NUM_THREADS):
        tensor = second_moment_lattice(ck, cells)
    expected = expected_second_moment(ck) * np.eye(case.dim)
    np.testing.assert_array_less(np.abs(tensor - expected), tol)


# -- support and sign ------------------------------------------------------------

smoothing_lengths = st.floats(1e-3, 1e3)
fractions = st.floats(0.0, 1.0)


def _direction(dim: int) -> st.SearchStrategy[np.ndarray]:
    components = st.lists(st.floats(-1.0, 1.0), min_size=dim, max_size=dim)
    vectors = components.map(np.array).filter(lambda v: np.linalg.norm(v) > 0.1)
    return vectors.map(lambda v: v / np.linalg.norm(v))


@given(h=smoothing_lengths, beyond=st.floats(0.0, 3.0), data=st.data())
def test_zero_outside_support(case: KernelCase, h: float, beyond: float, data: st.DataObject) -> None:
    ck = case.compiled
    # strictly beyond the support radius: see test_zero_at_the_support_radius
    r = math.nextafter(ck.support_radius(h), math.inf) * (1.0 + beyond)
    assert ck.values(np.array([r]), h)[0] == 0.0
    # the norm of a separation vector is rounded: keep it clear of the radius
    rij = (1.0 + 1e-12) * r * data.draw(_direction(case.dim))
    assert np.all(ck.gradients(rij[None, :], h) == 0.0)


def test_zero_at_the_support_radius(case: KernelCase) -> None:
    ck = case.compiled
    h = np.geomspace(1e-3, 1e3, 2001)
    r = np.array([ck.support_radius(hi) for hi in h])
    w = np.array([ck.values(np.array([ri]), hi)[0] for ri, hi in zip(r, h, strict=True)])
    # the kernel is compared with r >= support*h, the neighbour search's radius, so that a
    # pair exactly at the search radius contributes nothing (r/h >= support would not be exact)
    nonzero = np.flatnonzero(w != 0.0)
    assert nonzero.size == 0, f"W(support_radius(h), h) != 0 for {nonzero.size} of {h.size} h values"


@given(h=smoothing_lengths, fraction=fractions)
def test_non_negative_inside_support(case: KernelCase, h: float, fraction: float) -> None:
    ck = case.compiled
    r = fraction * ck.support_radius(h)
    assert ck.values(np.array([r]), h)[0] >= 0.0


# -- derivatives -----------------------------------------------------------------


@given(fraction=fractions)
def test_dwdq_matches_finite_difference(case: KernelCase, fraction: float) -> None:
    # the stencil stays in [0, support): w is only defined for q >= 0 and may jump at the cut
    q = DWDQ_STEP + fraction * (case.support - 3.0 * DWDQ_STEP)
    assert dwdq_fd_error(case.kernel, case.dim, np.array([q]), slope=case.slope)[0] <= DWDQ_TOL


def test_dwdq_matches_finite_difference_on_a_grid(case: KernelCase) -> None:
    q = np.linspace(DWDQ_STEP, case.support - 2.0 * DWDQ_STEP, 3001)
    assert np.max(dwdq_fd_error(case.kernel, case.dim, q, slope=case.slope)) <= DWDQ_TOL


@given(h=smoothing_lengths, fraction=fractions, data=st.data())
def test_gradient_matches_finite_difference_of_values(
    case: KernelCase, h: float, fraction: float, data: st.DataObject
) -> None:
    ck = case.compiled
    step = GRADIENT_STEP * h
    # keep the stencil inside the support, where W is smooth for every kernel
    r = fraction * (ck.support_radius(h) - 2.0 * step)
    rij = r * data.draw(_direction(case.dim))
    gradient = ck.gradients(rij[None, :], h)[0]
    shifts = step * np.eye(case.dim)
    plus = ck.values(np.linalg.norm(rij + shifts, axis=1), h)
    minus = ck.values(np.linalg.norm(rij - shifts, axis=1), h)
    fd = (plus - minus) / (2.0 * step)
    scale = case.gradient_scale / h ** (case.dim + 1)
    np.testing.assert_array_less(np.abs(gradient - fd), GRADIENT_TOL * scale)


@given(h=smoothing_lengths, fraction=st.floats(0.0, 1.2), data=st.data())
def test_scaling_with_h(case: KernelCase, h: float, fraction: float, data: st.DataObject) -> None:
    ck = case.compiled
    d = case.dim
    # r and r / h round differently, and so do |rij| and |rij / h|: stay clear of a jump at the cut
    assume(abs(fraction - 1.0) > 1e-9)
    r = fraction * ck.support_radius(h)
    value = ck.values(np.array([r]), h)[0]
    unit = ck.values(np.array([r / h]), 1.0)[0]
    assert value == pytest.approx(unit / h**d, rel=1e-12, abs=1e-300)

    rij = r * data.draw(_direction(d))
    gradient = ck.gradients(rij[None, :], h)[0]
    unit_gradient = ck.gradients((rij / h)[None, :], 1.0)[0]
    scale = case.gradient_scale / h ** (d + 1)
    np.testing.assert_array_less(np.abs(gradient - unit_gradient / h ** (d + 1)), 1e-10 * scale + 1e-300)
