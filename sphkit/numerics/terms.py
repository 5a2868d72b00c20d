"""Combining pair terms: the sum of several terms, and the term of none.

The assembly hands a formulation one function per kind of pair term (momentum,
continuity, advection, viscous stress), whatever the scheme has: the sum of its
components' terms, or a no-op. The no-ops return negative zero: ``a + (-0.0)``
is ``a`` for every ``a`` under IEEE arithmetic, so the compiler removes both the
call and the addition from the formulation's loop, and a scheme without a
component pays nothing for it (a positive zero could not be folded away, since
``-0.0 + 0.0`` is ``+0.0``).

Every pair term takes the arguments ``(i, j, P, rx, ry, rz, r, h, w, gx, gy, gz)``
(see :mod:`sphkit.contract.components`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Protocol, TypeVar

import numpy as np

from sphkit.contract.components import IsWall, ScalarPairTerm, ScalarPairTermBoth, VectorPairTerm, VectorPairTermBoth
from sphkit.contract.jit import njit
from sphkit.numerics.kernel_eval import as_compiled

T = TypeVar("T", bound=Callable[..., object])


class StressTerm(Protocol):
    """``stress(i, j, P, ci, cj, gx, gy, gz) -> (sx, sy, sz)``: the viscous stress of a pair
    in ``dv_i/dt``, ``(ci tau_i + cj tau_j) . g``."""

    def __call__(
        self, i: int, j: int, P: np.ndarray, ci: float, cj: float, gx: float, gy: float, gz: float, /
    ) -> tuple[float, float, float]: ...


class StressTermBoth(Protocol):
    """``stress(i, j, P, ci, cj, gx, gy, gz, di, dj, hx, hy, hz) -> (ax, ay, az, bx, by, bz)``:
    :class:`StressTerm` for ``i``, then ``stress(j, i, P, di, dj, hx, hy, hz)`` for ``j``."""

    def __call__(
        self, i: int, j: int, P: np.ndarray, ci: float, cj: float, gx: float, gy: float, gz: float,
        di: float, dj: float, hx: float, hy: float, hz: float, /,
    ) -> tuple[float, float, float, float, float, float]: ...


@njit(inline="always")
def no_vector_term(
    i: int, j: int, P: np.ndarray, rx: float, ry: float, rz: float, r: float, h: float, w: float, gx: float, gy: float, gz: float
) -> tuple[float, float, float]:
    return -0.0, -0.0, -0.0


@njit(inline="always")
def no_scalar_term(
    i: int, j: int, P: np.ndarray, rx: float, ry: float, rz: float, r: float, h: float, w: float, gx: float, gy: float, gz: float
) -> float:
    return -0.0


@njit(inline="always")
def no_stress_term(
    i: int, j: int, P: np.ndarray, ci: float, cj: float, gx: float, gy: float, gz: float
) -> tuple[float, float, float]:
    return -0.0, -0.0, -0.0


def _fold(terms: Sequence[T], nothing: T, add: Callable[[T, T], T]) -> T:
    """The compiled sum of ``terms`` by ``add`` (each compiled as needed), or ``nothing``."""
    if not terms:
        return nothing
    total = as_compiled(terms[0])
    for nxt in terms[1:]:
        total = add(total, as_compiled(nxt))
    return total


def sum_vector_terms(terms: Sequence[VectorPairTerm]) -> VectorPairTerm:
    """One compiled vector pair term: the sum of ``terms`` (compiled as needed), or the no-op."""
    return _fold(terms, no_vector_term, _add_vector)


def sum_scalar_terms(terms: Sequence[ScalarPairTerm]) -> ScalarPairTerm:
    """One compiled scalar pair term: the sum of ``terms`` (compiled as needed), or the no-op."""
    return _fold(terms, no_scalar_term, _add_scalar)


def _add_vector(a: VectorPairTerm, b: VectorPairTerm) -> VectorPairTerm:
    @njit(inline="always")
    def term(
        i: int, j: int, P: np.ndarray, rx: float, ry: float, rz: float, r: float, h: float, w: float, gx: float, gy: float, gz: float
    ) -> tuple[float, float, float]:
        ax, ay, az = a(i, j, P, rx, ry, rz, r, h, w, gx, gy, gz)
        bx, by, bz = b(i, j, P, rx, ry, rz, r, h, w, gx, gy, gz)
        return ax + bx, ay + by, az + bz

    return term


def _add_scalar(a: ScalarPairTerm, b: ScalarPairTerm) -> ScalarPairTerm:
    @njit(inline="always")
    def term(
        i: int, j: int, P: np.ndarray, rx: float, ry: float, rz: float, r: float, h: float, w: float, gx: float, gy: float, gz: float
    ) -> float:
        return a(i, j, P, rx, ry, rz, r, h, w, gx, gy, gz) + b(i, j, P, rx, ry, rz, r, h, w, gx, gy, gz)

    return term


def make_stress_term(dim: int, otau: int, neighbour_only: bool = False) -> StressTerm:
    """``stress(i, j, P, ci, cj, gx, gy, gz) = (ci tau_i + cj tau_j) . g`` for the
    row-major ``dim x dim`` stress stored from column ``otau`` (``neighbour_only``:
    ``cj tau_j . g``, ``ci`` not read)."""
    own = not neighbour_only

    @njit(inline="always")
    def stress(
        i: int, j: int, P: np.ndarray, ci: float, cj: float, gx: float, gy: float, gz: float
    ) -> tuple[float, float, float]:
        sx = 0.0
        sy = 0.0
        sz = 0.0
        for a in range(dim):
            s = 0.0
            for b in range(dim):
                t = cj * P[j, otau + a * dim + b]
                if own:
                    t = ci * P[i, otau + a * dim + b] + t
                s += t * (gx if b == 0 else (gy if b == 1 else gz))
            if a == 0:
                sx = s
            elif a == 1:
                sy = s
            else:
                sz = s
        return sx, sy, sz

    return stress


def make_is_wall(okind: int | None) -> IsWall:
    """``is_wall(P, i) -> bool``: whether row ``i`` is a wall particle (always ``False``
    when the scheme has no wall particles, ``okind is None``)."""
    if okind is None:

        @njit(inline="always")
        def never(P: np.ndarray, i: int) -> bool:
            return False

        return never
    ok = int(okind)

    @njit(inline="always")
    def is_wall(P: np.ndarray, i: int) -> bool:
        return P[i, ok] != 0.0

    return is_wall


def fluid_pairs_only(term: VectorPairTerm, is_wall: IsWall) -> VectorPairTerm:
    """``term`` on fluid-fluid pairs, the no-op on any pair with a wall particle."""

    @njit(inline="always")
    def fluid(
        i: int, j: int, P: np.ndarray, rx: float, ry: float, rz: float, r: float, h: float, w: float, gx: float, gy: float, gz: float
    ) -> tuple[float, float, float]:
        if is_wall(P, i) or is_wall(P, j):
            return -0.0, -0.0, -0.0
        return term(i, j, P, rx, ry, rz, r, h, w, gx, gy, gz)

    return fluid


# -- two-sided pair terms: a pair's contributions to both of its ends ---------------------------
#
# A loop that visits every pair once (:mod:`sphkit.numerics.pairloop`) needs each term seen from
# ``i`` and from ``j``: ``pair(i, j, P, rx, ry, rz, r, h, wi, gx, gy, gz, wj, hx, hy, hz)``
# returns the term's value for ``i`` (with the kernel value ``wi`` and gradient ``g``
# the formulation passes for ``i``) followed by its value for ``j`` (``wj``, ``hg``),
# exactly ``term(j, i, P, -rx, -ry, -rz, r, h, wj, hx, hy, hz)``. A component may
# compile its own two-sided form, sharing the arithmetic of the two ends; otherwise
# :func:`both_ends_vector` / :func:`both_ends_scalar` call the one-sided term twice.


def both_ends_vector(term: VectorPairTerm) -> VectorPairTermBoth:
    """The two-sided form of a one-sided vector pair term (the term called from both ends)."""
    term = as_compiled(term)

    @njit(inline="always")
    def pair(
        i: int, j: int, P: np.ndarray, rx: float, ry: float, rz: float, r: float, h: float,
        wi: float, gx: float, gy: float, gz: float, wj: float, hx: float, hy: float, hz: float,
    ) -> tuple[float, float, float, float, float, float]:
        ax, ay, az = term(i, j, P, rx, ry, rz, r, h, wi, gx, gy, gz)
        bx, by, bz = term(j, i, P, -rx, -ry, -rz, r, h, wj, hx, hy, hz)
        return ax, ay, az, bx, by, bz

    return pair


def both_ends_scalar(term: ScalarPairTerm) -> ScalarPairTermBoth:
    """The two-sided form of a one-sided scalar pair term."""
    term = as_compiled(term)

    @njit(inline="always")
    def pair(
        i: int, j: int, P: np.ndarray, rx: float, ry: float, rz: float, r: float, h: float,
        wi: float, gx: float, gy: float, gz: float, wj: float, hx: float, hy: float, hz: float,
    ) -> tuple[float, float]:
        return term(i, j, P, rx, ry, rz, r, h, wi, gx, gy, gz), term(j, i, P, -rx, -ry, -rz, r, h, wj, hx, hy, hz)

    return pair


@njit(inline="always")
def no_vector_pair(
    i: int, j: int, P: np.ndarray, rx: float, ry: float, rz: float, r: float, h: float,
    wi: float, gx: float, gy: float, gz: float, wj: float, hx: float, hy: float, hz: float,
) -> tuple[float, float, float, float, float, float]:
    return -0.0, -0.0, -0.0, -0.0, -0.0, -0.0


@njit(inline="always")
def no_scalar_pair(
    i: int, j: int, P: np.ndarray, rx: float, ry: float, rz: float, r: float, h: float,
    wi: float, gx: float, gy: float, gz: float, wj: float, hx: float, hy: float, hz: float,
) -> tuple[float, float]:
    return -0.0, -0.0


def sum_vector_pairs(pairs: Sequence[VectorPairTermBoth]) -> VectorPairTermBoth:
    """One two-sided vector term: the sum of ``pairs``, or the no-op."""
    return _fold(pairs, no_vector_pair, _add_vector_pairs)


def sum_scalar_pairs(pairs: Sequence[ScalarPairTermBoth]) -> ScalarPairTermBoth:
    """One two-sided scalar term: the sum of ``pairs``, or the no-op."""
    return _fold(pairs, no_scalar_pair, _add_scalar_pairs)


def _add_vector_pairs(a: VectorPairTermBoth, b: VectorPairTermBoth) -> VectorPairTermBoth:
    @njit(inline="always")
    def pair(
        i: int, j: int, P: np.ndarray, rx: float, ry: float, rz: float, r: float, h: float,
        wi: float, gx: float, gy: float, gz: float, wj: float, hx: float, hy: float, hz: float,
    ) -> tuple[float, float, float, float, float, float]:
        a0, a1, a2, a3, a4, a5 = a(i, j, P, rx, ry, rz, r, h, wi, gx, gy, gz, wj, hx, hy, hz)
        b0, b1, b2, b3, b4, b5 = b(i, j, P, rx, ry, rz, r, h, wi, gx, gy, gz, wj, hx, hy, hz)
        return a0 + b0, a1 + b1, a2 + b2, a3 + b3, a4 + b4, a5 + b5

    return pair


def _add_scalar_pairs(a: ScalarPairTermBoth, b: ScalarPairTermBoth) -> ScalarPairTermBoth:
    @njit(inline="always")
    def pair(
        i: int, j: int, P: np.ndarray, rx: float, ry: float, rz: float, r: float, h: float,
        wi: float, gx: float, gy: float, gz: float, wj: float, hx: float, hy: float, hz: float,
    ) -> tuple[float, float]:
        a0, a1 = a(i, j, P, rx, ry, rz, r, h, wi, gx, gy, gz, wj, hx, hy, hz)
        b0, b1 = b(i, j, P, rx, ry, rz, r, h, wi, gx, gy, gz, wj, hx, hy, hz)
        return a0 + b0, a1 + b1

    return pair


def fluid_pairs_only_both(pair: VectorPairTermBoth, is_wall: IsWall) -> VectorPairTermBoth:
    """A two-sided vector term on fluid-fluid pairs, the no-op on any pair with a wall particle."""

    @njit(inline="always")
    def fluid(
        i: int, j: int, P: np.ndarray, rx: float, ry: float, rz: float, r: float, h: float,
        wi: float, gx: float, gy: float, gz: float, wj: float, hx: float, hy: float, hz: float,
    ) -> tuple[float, float, float, float, float, float]:
        if is_wall(P, i) or is_wall(P, j):
            return -0.0, -0.0, -0.0, -0.0, -0.0, -0.0
        return pair(i, j, P, rx, ry, rz, r, h, wi, gx, gy, gz, wj, hx, hy, hz)

    return fluid


def both_ends_stress(stress: StressTerm) -> StressTermBoth:
    """The two-sided form of a stress term ``(ci tau_i + cj tau_j) . g``:
    ``(i, j, P, ci, cj, gx, gy, gz, di, dj, hx, hy, hz)`` gives the term for ``i``
    and ``stress(j, i, P, di, dj, hx, hy, hz)`` for ``j``."""

    @njit(inline="always")
    def pair(
        i: int, j: int, P: np.ndarray, ci: float, cj: float, gx: float, gy: float, gz: float,
        di: float, dj: float, hx: float, hy: float, hz: float,
    ) -> tuple[float, float, float, float, float, float]:
        ax, ay, az = stress(i, j, P, ci, cj, gx, gy, gz)
        bx, by, bz = stress(j, i, P, di, dj, hx, hy, hz)
        return ax, ay, az, bx, by, bz

    return pair


@njit(inline="always")
def no_stress_pair(
    i: int, j: int, P: np.ndarray, ci: float, cj: float, gx: float, gy: float, gz: float,
    di: float, dj: float, hx: float, hy: float, hz: float,
) -> tuple[float, float, float, float, float, float]:
    return -0.0, -0.0, -0.0, -0.0, -0.0, -0.0
