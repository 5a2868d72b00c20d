"""Conformance checks of corrections: consistency of kernel corrections on random
clouds, velocity filters that smooth without changing momentum, and density terms that
smooth the density (never sharpen it)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from sphkit.contract.components import Correction, DensityTerm, KernelCorrection, VelocityFilter
from sphkit.testing.conformance._bench import probe, sums_by_row
from sphkit.testing.conformance._framework import Context, require

_CORRECTION_DIMS = (1, 2, 3)


def correction_behaviour(ctx: Context, correction: Correction, example: int | None) -> None:
    if isinstance(correction, KernelCorrection):
        _kernel_correction_behaviour(ctx, correction, example)
    elif isinstance(correction, VelocityFilter):
        _filter_behaviour(ctx, correction, example)
    elif isinstance(correction, DensityTerm):
        _density_term_behaviour(ctx, correction, example)


def _kernel_correction_behaviour(ctx: Context, correction: KernelCorrection, example: int | None) -> None:
    from sphkit.testing.strategies import cloud_specs

    before = [ctx.reg().create("correction", name) for name in getattr(correction, "requires_before", ())]
    chain = [*before, correction]
    order = getattr(correction, "consistency_order", None)
    for dim in ctx.dims_for(_CORRECTION_DIMS):
        width = correction.data_width(dim)
        ok = ctx.rec.run(
            "correction.data_width",
            lambda width=width: require(isinstance(width, int) and width >= 0, f"data_width({dim}) = {width!r}"),
            dim=dim,
            example=example,
        )
        if not ok:
            continue

        def body(spec: Any) -> None:
            cloud = spec.build()
            pr = probe(ctx, cloud, np.zeros_like(cloud.x), "symmetric", None, chain)
            _consistency(pr, cloud, order)

        name = "correction.finite" if order is None else f"correction.consistency_order_{order}"
        ctx.rec.run(name, lambda body=body, dim=dim: ctx.hypothesis(cloud_specs(dims=(dim,)), body), dim=dim, example=example)


def _consistency(pr: Any, cloud: Any, order: int | None) -> None:
    i, j, w, g = pr.pairs()
    d, n = cloud.dim, cloud.n
    require(
        bool(np.all(np.isfinite(w)) and np.all(np.isfinite(g)) and np.all(np.isfinite(pr.kd))),
        "the corrected kernel or the correction data is not finite (NaN or inf)",
    )
    require(bool(np.all(np.isfinite(pr.R))), "the rates are not finite")
    if order is None:
        return
    ok = pr.fallbacks == 0
    vol = cloud.m[j] / cloud.rho[j]
    gd = g[:, :d]
    s0 = sums_by_row(i, vol * w, n)
    err0 = np.abs(s0[ok] - 1.0).max(initial=0.0)
    require(err0 <= 1e-12, f"sum_j V_j K*_ij differs from 1 by {err0:.3g} (promised by consistency_order >= 0)")
    s1 = sums_by_row(i, vol[:, None] * gd, n)
    scale = sums_by_row(i, np.abs(vol[:, None] * gd), n).max(initial=0.0)
    err1 = np.abs(s1[ok]).max(initial=0.0)
    require(err1 <= 1e-12 * scale, f"sum_j V_j grad K*_ij = {err1:.3g}, not 0 (relative to the terms, {scale:.3g})")
    if order < 1:
        return
    dr = cloud.x[j] - cloud.x[i]
    moment = sums_by_row(i, vol[:, None, None] * gd[:, :, None] * dr[:, None, :], n)
    err = np.abs(moment[ok] - np.eye(d)).max(initial=0.0)
    require(err <= 1e-9, f"sum_j V_j grad K*_ij (x) (r_j - r_i) differs from I by {err:.3g} (consistency_order 1)")
    rng = np.random.default_rng(n)
    A = rng.normal(size=(d, d))
    u = cloud.x @ A.T + rng.normal(size=d)
    grad = sums_by_row(i, vol[:, None, None] * (u[j] - u[i])[:, :, None] * gd[:, None, :], n)
    gerr = np.abs(grad[ok] - A).max(initial=0.0)
    require(gerr <= 1e-8 * (1 + np.abs(A).max()), f"the gradient of a linear field is off by {gerr:.3g}")


def _filter_behaviour(ctx: Context, flt: VelocityFilter, example: int | None) -> None:
    from hypothesis import strategies as st

    from sphkit.testing.strategies import cloud_specs

    for dim in ctx.dims_for((2, 3)):
        strategy = st.tuples(cloud_specs(dims=(dim,), kinds=("jittered", "uniform"), rho_noise=0.0), st.integers(0, 10_000))
        ctx.rec.run(
            "correction.velocity_filter_smooths",
            lambda dim=dim, strategy=strategy: ctx.hypothesis(strategy, _filter_body(ctx, flt, dim)),
            dim=dim,
            example=example,
        )


def _filter_body(ctx: Context, flt: VelocityFilter, dim: int) -> Callable[[Any], None]:
    from sphkit.testing.strategies import with_equal_masses

    def body(args: Any) -> None:
        spec, seed = args
        cloud = with_equal_masses(spec.build())
        rng = np.random.default_rng(seed)
        u = rng.normal(size=dim)
        pr = probe(ctx, cloud, np.tile(u, (cloud.n, 1)), "symmetric", None, [flt])
        vstar = pr.rate("x")
        drift = float(np.abs(vstar - u).max())
        require(drift <= 1e-12 * float(np.abs(u).max()), f"a uniform velocity is changed by {drift:.3g}")
        v = rng.normal(size=cloud.x.shape)
        pr = probe(ctx, cloud, v, "symmetric", None, [flt])
        vstar = pr.rate("x")
        require(bool(np.all(np.isfinite(vstar))), "the filtered velocity is not finite")
        dp = np.abs(cloud.m @ vstar - cloud.m @ v).max()
        require(
            dp <= 1e-9 * float(np.abs(cloud.m @ np.abs(v)).max()),
            f"the filter changes the momentum by {dp:.3g} (equal masses, uniform density)",
        )

        def var(a: np.ndarray) -> float:
            return float(np.sum((a - a.mean(0)) ** 2))

        require(var(vstar) <= var(v) * (1 + 1e-12), f"the velocity variance grows: {var(v):.6g} -> {var(vstar):.6g}")

    return body


def _density_term_behaviour(ctx: Context, term: DensityTerm, example: int | None) -> None:
    from hypothesis import strategies as st

    from sphkit.testing.conformance.pairs import _applies
    from sphkit.testing.strategies import cloud_specs

    for dim in ctx.dims_for((2, 3)):
        if not _applies(ctx, term, dim):
            continue  # e.g. a term whose parameters fix the dimension (a gravity vector)
        strategy = st.tuples(cloud_specs(dims=(dim,), kinds=("jittered", "uniform"), rho_noise=0.0), st.integers(0, 10_000))
        ctx.rec.run(
            "correction.density_smooths",
            lambda strategy=strategy: ctx.hypothesis(strategy, _density_term_body(ctx, term)),
            dim=dim,
            example=example,
        )


def _density_term_body(ctx: Context, term: DensityTerm) -> Callable[[Any], None]:
    """At rest (the ``symmetric`` formulation, the plain kernel), the term's part of
    ``drho/dt`` (the rates with it less those without) on a density bump lowers the
    density variance: ``sum_i V_i (rho_i - mean) drho_i/dt < 0``.

    The part is taken as the change from a uniform density to the bump at fixed volumes
    ``V = m / rho`` (the masses scaled with the density), which removes what the term does
    to a uniform density: ``hydrostatic_density_diffusion`` takes out the hydrostatic
    difference of its gravity parameter, a constant gradient that pushes at the cloud's
    free edges whatever the bump."""

    from sphkit.testing.strategies import Cloud

    def body(args: Any) -> None:
        spec, seed = args
        cloud = spec.build()
        rng = np.random.default_rng(seed)
        volume = cloud.m / cloud.rho
        lo, hi = cloud.x.min(axis=0), cloud.x.max(axis=0)
        centre = lo + (hi - lo) * rng.uniform(0.3, 0.7, size=cloud.dim)
        width = float(rng.uniform(0.15, 0.3))
        base = 1010.0
        bump = base * (1.0 + 0.02 * np.exp(-np.sum((cloud.x - centre) ** 2, axis=1) / (2.0 * width**2)))

        def part(rho: np.ndarray) -> np.ndarray:
            state = Cloud(cloud.x, rho * volume, rho, cloud.h, cloud.kind)
            rest = np.zeros_like(cloud.x)
            rates = [probe(ctx, state, rest, "symmetric", None, terms).rate("rho") for terms in ([term], [])]
            require(bool(np.all(np.isfinite(rates[0]))), f"drho/dt with {term.name} is not finite")
            return rates[0] - rates[1]

        d = part(bump) - part(np.full(cloud.n, base))
        dev = bump - float(np.sum(volume * bump) / np.sum(volume))
        change = float(np.sum(volume * dev * d))
        scale = float(np.sum(volume * np.abs(dev) * np.abs(d)))
        require(
            change < -1e-12 * scale,
            f"the density term {term.name} is anti-diffusive: on a density bump at rest it raises the density variance, "
            f"sum V (rho - mean) drho/dt = {change:+.3g} (scale {scale:.3g}); a density term must move mass from high "
            "to low density"
            if change > 1e-12 * scale
            else f"the density term {term.name} does not smooth a density bump at rest: sum V (rho - mean) drho/dt = "
            f"{change:.3g} (scale {scale:.3g})",
        )

    return body
