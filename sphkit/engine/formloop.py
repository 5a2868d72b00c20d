"""The loop a formulation runs in: built by the framework from the formulation's pair physics.

A formulation gives its pair body, per-particle ``prepare``/``finish`` and the pair
gradients of its equations (:class:`sphkit.contract.components.Physics`,
:class:`sphkit.contract.components.Equations`); the scheme's other pair terms (pair viscosity,
viscous stress, density terms, velocity filters summed in the loop) come from the
assembly as :class:`SchemeTerms`. :func:`formulation_loop` joins them into one compiled
loop:

- ``mode="pairs"``: every pair ``i <= j`` once, its contributions added to both ends
  (:func:`sphkit.numerics.pairloop.pairwise_loop`), with the terms' two-sided forms;
- ``mode="gather"``: every particle sums over all its neighbours, with the one-sided
  terms (the reference the conformance kit holds the pair-once loop to).

Per pair: the formulation's contributions, then the pair viscosity and the stress,
added to the sum that is the rate of ``v`` (with the declared momentum and stress
gradients); the density terms (continuity gradient) and the velocity filters (kernel
value and gradient seen from ``i``) in sums of their own, added to the rates of ``rho``
and ``x`` after the formulation's ``finish``. Absent terms are not compiled in.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from sphkit.contract.components import Equations, Physics
from sphkit.contract.context import FormulationContext, Pair
from sphkit.contract.jit import njit, njit_parallel, prange
from sphkit.numerics.kernel_eval import as_compiled
from sphkit.numerics.pairloop import approach_signal, pairwise_loop, prepare_pass
from sphkit.numerics.terms import no_scalar_pair, no_scalar_term, no_stress_pair, no_stress_term, no_vector_pair, no_vector_term

#: A pair gradient seen from both ends, ``(cx, cy, cz, ex, ey, ez)``.
Vec6 = tuple[float, float, float, float, float, float]

__all__ = ["SchemeTerms", "formulation_loop", "gradient_of"]


@dataclass(frozen=True)
class SchemeTerms:
    """The scheme's pair terms besides the formulation's, each summed over its components
    (``None`` when the scheme has none of the kind).

    ``momentum(i, j, P, rx, ry, rz, r, h, w, gx, gy, gz) -> (ax, ay, az)``,
    ``stress(i, j, P, ci, cj, gx, gy, gz) -> (sx, sy, sz)``,
    ``continuity(...) -> float`` and ``advection(...) -> (dx, dy, dz)`` are one-sided;
    the ``*_pair`` forms give both ends (:mod:`sphkit.numerics.terms`).
    """

    momentum: Any = None
    momentum_pair: Any = None
    stress: Any = None
    stress_pair: Any = None
    continuity: Any = None
    continuity_pair: Any = None
    advection: Any = None
    advection_pair: Any = None
    #: Names for ``explain``: what each kind holds.
    labels: tuple[tuple[str, str], ...] = ()


def gradient_of(choice: str) -> Any:
    """``gradient(q) -> (cx, cy, cz, ex, ey, ez)``: the pair gradient ``choice`` (a
    :data:`sphkit.contract.components.PairGradient`) seen from ``i`` and from ``j``."""
    if choice == "evaluation_point":

        @njit(inline="always")
        def at_point(q: Pair) -> Vec6:
            return q.gx, q.gy, q.gz, q.hx, q.hy, q.hz

        return at_point
    if choice == "as_written":

        @njit(inline="always")
        def as_written(q: Pair) -> Vec6:
            return -q.hx, -q.hy, -q.hz, -q.gx, -q.gy, -q.gz

        return as_written
    if choice == "antisymmetric":

        @njit(inline="always")
        def antisymmetric(q: Pair) -> Vec6:
            cx = 0.5 * (q.gx - q.hx)
            cy = 0.5 * (q.gy - q.hy)
            cz = 0.5 * (q.gz - q.hz)
            return cx, cy, cz, -cx, -cy, -cz

        return antisymmetric
    raise ValueError(f"unknown pair gradient {choice!r}: one of evaluation_point, as_written, antisymmetric")


def _default_stress_weights(om: int, orho: int) -> Any:
    @njit(inline="always")
    def weights(P: np.ndarray, i: int, j: int) -> tuple[float, float]:
        mj = P[j, om]
        return mj / (P[i, orho] * P[i, orho]), mj / (P[j, orho] * P[j, orho])

    return weights


def _default_advection(oadv: int, dim: int) -> Any:
    @njit(inline="always")
    def advect(P: np.ndarray, i: int) -> tuple[float, float, float]:
        return (
            P[i, oadv],
            P[i, oadv + 1] if dim > 1 else 0.0,
            P[i, oadv + 2] if dim > 2 else 0.0,
        )

    return advect


@njit(inline="always")
def _nothing(P: np.ndarray, i: int) -> None:
    return None


@njit(inline="always")
def _no_finish(P: np.ndarray, i: int, s: np.ndarray) -> None:
    return None


@njit(inline="always")
def _add_nothing_both(
    S: np.ndarray, i: int, T: np.ndarray, tj: int, s: tuple[float, ...], ax: float, ay: float, az: float, bx: float, by: float, bz: float
) -> None:
    return None


@njit(inline="always")
def _add_nothing_own(S: np.ndarray, own: tuple[float, ...], ax: float, ay: float, az: float) -> None:
    return None


def _accumulate_both(elements: tuple[tuple[int, int], ...], width: int, sv: int) -> Any:
    """``add(S, i, T, tj, s, ax, ay, az, bx, by, bz)``: the pair's contributions ``s`` (i's
    elements, then j's from ``width`` on) added to row ``i`` of ``S`` and row ``tj`` of
    ``T``, with ``(ax, ay, az)`` / ``(bx, by, bz)`` added to the rate-of-v sum at ``sv``.
    One inlined function per element with its index a constant: the tuple is read by
    constant indices (a loop over a tuple would index it at run time, through memory)."""
    add: Any = _add_nothing_both
    for t, k in reversed(elements):
        extra = k - sv if sv <= k < sv + 3 else -1
        add = _add_element_both(t, t + width, k, extra, add)
    return add


def _add_element_both(t: int, tj_: int, k: int, extra: int, rest: Any) -> Any:
    @njit(inline="always")
    def add(
        S: np.ndarray, i: int, T: np.ndarray, tj: int, s: tuple[float, ...], ax: float, ay: float, az: float, bx: float, by: float, bz: float
    ) -> None:
        if extra == 0:
            S[i, k] += s[t] + ax
            T[tj, k] += s[tj_] + bx
        elif extra == 1:
            S[i, k] += s[t] + ay
            T[tj, k] += s[tj_] + by
        elif extra == 2:
            S[i, k] += s[t] + az
            T[tj, k] += s[tj_] + bz
        else:
            S[i, k] += s[t]
            T[tj, k] += s[tj_]
        rest(S, i, T, tj, s, ax, ay, az, bx, by, bz)

    return add


def _accumulate_own(elements: tuple[tuple[int, int], ...], sv: int) -> Any:
    """``add(S, own, ax, ay, az)``: a gather loop's one-sided form of :func:`_accumulate_both`
    (``S`` the particle's sums)."""
    add: Any = _add_nothing_own
    for t, k in reversed(elements):
        extra = k - sv if sv <= k < sv + 3 else -1
        add = _add_element_own(t, k, extra, add)
    return add


def _add_element_own(t: int, k: int, extra: int, rest: Any) -> Any:
    @njit(inline="always")
    def add(S: np.ndarray, own: tuple[float, ...], ax: float, ay: float, az: float) -> None:
        if extra == 0:
            S[k] += own[t] + ax
        elif extra == 1:
            S[k] += own[t] + ay
        elif extra == 2:
            S[k] += own[t] + az
        else:
            S[k] += own[t]
        rest(S, own, ax, ay, az)

    return add


def formulation_loop(
    physics: Physics, ctx: FormulationContext, terms: SchemeTerms, mode: str = "pairs", unchanged: tuple[str, ...] = ()
) -> Any:
    """``rates(P, R, offsets, indices, kd, h) -> float``: the compiled loop of a formulation
    with the scheme's terms, writing the rates of every evolved field the formulation's
    sums are the rates of, of ``v``, ``rho`` and ``x``, and a zero rate for the evolved
    fields in ``unchanged``. It returns PySPH's time-step signal when ``ctx.approach``
    asks for it (0 otherwise)."""
    if not isinstance(physics, Physics):
        raise TypeError(f"a formulation's compile(ctx) returns sphkit.contract.components.Physics, not {type(physics).__name__}")
    eq: Equations = ctx.equations
    dim = ctx.dim
    width = eq.width(dim)
    v_sum, rho_sum = eq.rate_sum("v"), eq.rate_sum("rho")
    assert v_sum is not None and rho_sum is not None  # checked by the assembly
    sv, srho = eq.slot(v_sum.name, dim), eq.slot(rho_sum.name, dim)
    # the framework's own sums after the formulation's: density terms, then velocity filters
    has_visc, has_stress = terms.momentum is not None, terms.stress is not None
    has_dens, has_adv = terms.continuity is not None, terms.advection is not None
    sd = width
    sa = width + (1 if has_dens else 0)
    total = sa + (dim if has_adv else 0)
    # the elements the pair body returns (vector components beyond dim are not read):
    # (element of the returned tuple, element of the sums)
    active: list[tuple[int, int]] = []
    t = 0
    for s in eq.sums:
        if not s.pairs:
            continue
        k = eq.slot(s.name, dim)
        active.extend((t + a, k + a) for a in range(dim if s.kind == "vector" else 1))
        t += s.width
    used = tuple(active)
    pair_width = eq.pair_width
    # where each rate goes: (element of the sums, column of R)
    src, dst = [], []
    for s in eq.sums:
        if s.rate_of is None or s.rate_of == "x":
            continue
        k, col = eq.slot(s.name, dim), ctx.off(s.rate_of)
        for a in range(dim if s.kind == "vector" else 1):
            src.append(k + a)
            dst.append(col + a)
    # an evolved field of the formulation's own without a sum does not change (a label)
    # (tuples, not arrays: a captured array makes the loop's cache key unfingerprintable, and
    # the loop would compile afresh in every process; (0,) stands in for none)
    constant_list = [ctx.off(name) + a for name in unchanged for a in range(ctx.layout[name].width)]
    n_constant = len(constant_list)
    constant = tuple(constant_list) if constant_list else (0,)
    src_t, dst_t = tuple(src), tuple(dst)
    n_rates = len(src_t)
    ox, orho = ctx.off("x"), ctx.off("rho")
    walls_only = eq.density_terms == "walls"
    is_wall = ctx.is_wall

    body_of = as_compiled(physics.pair)
    prepare = as_compiled(physics.prepare) if physics.prepare is not None else _nothing
    has_prepare = physics.prepare is not None
    own_finish = as_compiled(physics.finish) if physics.finish is not None else _no_finish
    advect = (
        as_compiled(physics.advection) if physics.advection is not None else _default_advection(ctx.off("vstar"), dim)
    )
    weights = (
        as_compiled(physics.stress_weights)
        if physics.stress_weights is not None
        else _default_stress_weights(ctx.off("m"), orho)
    )
    gm, gs, gc = ctx.momentum_gradient, ctx.stress_gradient, ctx.continuity_gradient
    both = ctx.chain.pair_both

    @njit(inline="always")
    def finish(P: np.ndarray, R: np.ndarray, kd: np.ndarray, i: int, s: np.ndarray, work: np.ndarray) -> None:
        own_finish(P, i, s)
        for k in range(n_rates):
            R[i, dst_t[k]] = s[src_t[k]]
        for k in range(n_constant):
            R[i, constant[k]] = 0.0
        if has_dens:
            if walls_only:
                if is_wall(P, i):
                    R[i, orho] += s[sd]
            else:
                R[i, orho] += s[sd]
        ux, uy, uz = advect(P, i)
        if has_adv:
            ux += s[sa]
            if dim > 1:
                uy += s[sa + 1]
            if dim > 2:
                uz += s[sa + 2]
        R[i, ox] = ux
        if dim > 1:
            R[i, ox + 1] = uy
        if dim > 2:
            R[i, ox + 2] = uz

    add_both = _accumulate_both(used, pair_width, sv)
    if mode == "pairs":
        # (absent terms are no-ops that the flags above keep out of the loop)
        momentum_pair = terms.momentum_pair if has_visc else no_vector_pair
        stress_pair = terms.stress_pair if has_stress else no_stress_pair
        continuity_pair = terms.continuity_pair if has_dens else no_scalar_pair
        advection_pair = terms.advection_pair if has_adv else no_vector_pair

        @njit(inline="always")
        def body(
            P: np.ndarray, kd: np.ndarray, i: int, j: int, rx: float, ry: float, rz: float, r: float, h: float,
            S: np.ndarray, T: np.ndarray, tj: np.int64,
        ) -> None:
            wi, gx, gy, gz, wj, hx, hy, hz = both(kd, i, j, r, rx, ry, rz, h)
            q = Pair(rx, ry, rz, r, h, wi, gx, gy, gz, wj, hx, hy, hz)
            s = body_of(P, i, j, q)  # i's contributions, then j's
            if has_visc or has_stress:
                ax = ay = az = bx = by = bz = -0.0
                if has_visc:
                    cx, cy, cz, ex, ey, ez = gm(q)
                    ax, ay, az, bx, by, bz = momentum_pair(i, j, P, rx, ry, rz, r, h, wi, cx, cy, cz, wj, ex, ey, ez)
                if has_stress:
                    cx, cy, cz, ex, ey, ez = gs(q)
                    ci, cj = weights(P, i, j)
                    di, dj = weights(P, j, i)
                    six, siy, siz, sjx, sjy, sjz = stress_pair(i, j, P, ci, cj, cx, cy, cz, di, dj, ex, ey, ez)
                    ax += six
                    ay += siy
                    az += siz
                    bx += sjx
                    by += sjy
                    bz += sjz
                add_both(S, i, T, tj, s, ax, ay, az, bx, by, bz)
            else:
                add_both(S, i, T, tj, s, -0.0, -0.0, -0.0, -0.0, -0.0, -0.0)
            if has_dens:
                ux, uy, uz, qx, qy, qz = gc(q)
                ddi, ddj = continuity_pair(i, j, P, rx, ry, rz, r, h, wi, ux, uy, uz, wj, qx, qy, qz)
                S[i, sd] += ddi
                T[tj, sd] += ddj
            if has_adv:
                fix, fiy, fiz, fjx, fjy, fjz = advection_pair(i, j, P, rx, ry, rz, r, h, wi, gx, gy, gz, wj, hx, hy, hz)
                S[i, sa] += fix
                T[tj, sa] += fjx
                if dim > 1:
                    S[i, sa + 1] += fiy
                    T[tj, sa + 1] += fjy
                if dim > 2:
                    S[i, sa + 2] += fiz
                    T[tj, sa + 2] += fjz

        return pairwise_loop(
            body, total, finish, ctx.separation, ctx.cut, prepare if has_prepare else None, approach=ctx.approach
        )
    if mode != "gather":
        raise ValueError(f"unknown loop mode {mode!r}: 'pairs' or 'gather'")
    return _gather_loop(ctx, terms, body_of, prepare, has_prepare, finish, weights, total, _accumulate_own(used, sv), sd, sa)


def _gather_loop(
    ctx: FormulationContext,
    terms: SchemeTerms,
    body_of: Any,
    prepare: Any,
    has_prepare: bool,
    finish: Any,
    weights: Any,
    total: int,
    add_own: Any,
    sd: int,
    sa: int,
) -> Any:
    """The same equations as a gather loop over the one-sided terms."""
    dim, separation, cut = ctx.dim, ctx.separation, ctx.cut
    both = ctx.chain.pair_both
    gm, gs, gc = ctx.momentum_gradient, ctx.stress_gradient, ctx.continuity_gradient
    has_visc, has_stress = terms.momentum is not None, terms.stress is not None
    has_dens, has_adv = terms.continuity is not None, terms.advection is not None
    momentum = terms.momentum if has_visc else no_vector_term
    stress = terms.stress if has_stress else no_stress_term
    continuity = terms.continuity if has_dens else no_scalar_term
    advection = terms.advection if has_adv else no_vector_term
    observe = ctx.approach is not None
    signal = approach_signal(ctx.approach)
    prepare_all = prepare_pass(prepare if has_prepare else None)

    @njit_parallel
    def loop(P: np.ndarray, R: np.ndarray, offsets: np.ndarray, indices: np.ndarray, kd: np.ndarray, h: float) -> float:
        n = P.shape[0]
        cut2 = (cut * h) * (cut * h)
        prepare_all(P)
        blocks = 64
        fastest = np.zeros(blocks)
        for b in prange(blocks):
            s = np.empty(total)
            work = np.empty(1)
            best = 0.0
            for i in range(b * n // blocks, (b + 1) * n // blocks):
                for c in range(total):
                    s[c] = 0.0
                for k in range(offsets[i], offsets[i + 1]):
                    j = indices[k]
                    rx, ry, rz, r = separation(P, i, j)
                    r2 = rx * rx + ry * ry + rz * rz
                    if r2 >= cut2:
                        continue
                    if observe and j != i:
                        best = signal(P, i, j, rx, ry, rz, r2, best)
                    wi, gx, gy, gz, wj, hx, hy, hz = both(kd, i, j, r, rx, ry, rz, h)
                    q = Pair(rx, ry, rz, r, h, wi, gx, gy, gz, wj, hx, hy, hz)
                    own = body_of(P, i, j, q)  # (j's half is not used: the compiler drops it)
                    ax = ay = az = -0.0
                    if has_visc:
                        cx, cy, cz, _ex, _ey, _ez = gm(q)
                        ax, ay, az = momentum(i, j, P, rx, ry, rz, r, h, wi, cx, cy, cz)
                    if has_stress:
                        cx, cy, cz, _ex, _ey, _ez = gs(q)
                        ci, cj = weights(P, i, j)
                        sx, sy, sz = stress(i, j, P, ci, cj, cx, cy, cz)
                        ax += sx
                        ay += sy
                        az += sz
                    add_own(s, own, ax, ay, az)
                    if has_dens:
                        ux, uy, uz, _qx, _qy, _qz = gc(q)
                        s[sd] += continuity(i, j, P, rx, ry, rz, r, h, wi, ux, uy, uz)
                    if has_adv:
                        fx, fy, fz = advection(i, j, P, rx, ry, rz, r, h, wi, gx, gy, gz)
                        s[sa] += fx
                        if dim > 1:
                            s[sa + 1] += fy
                        if dim > 2:
                            s[sa + 2] += fz
                finish(P, R, kd, i, s, work)
            fastest[b] = best
        return fastest.max()

    def rates(P: np.ndarray, R: np.ndarray, offsets: np.ndarray, indices: np.ndarray, kd: np.ndarray, h: float) -> float:
        return float(loop(P, R, offsets, indices, kd, h))

    return rates
