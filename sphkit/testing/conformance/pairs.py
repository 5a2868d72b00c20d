"""Conformance check of pair terms seen from both ends: the framework's loop visits every
pair once with the terms' two-sided forms; the same rates must come out of its gather
loop over the one-sided terms (``RateProbe(..., loop="gather")``, :mod:`sphkit.engine.formloop`),
here with the built-in ``symmetric`` formulation."""

from __future__ import annotations

from typing import Any

import numpy as np

from sphkit.contract.components import Component, DensityTerm, PairViscosity, VelocityFilter
from sphkit.testing.conformance._bench import probe
from sphkit.testing.conformance._framework import Context, require

#: Largest difference between the pair-once and the gather rates, relative to the rates' size.
PAIR_ONCE_TOL = 1e-11


def pair_terms_behaviour(ctx: Context, component: Component, example: int | None) -> None:
    """For a pair viscosity, a velocity filter or a density term: the pair-once loop and
    the gather loop give the same rates."""
    if not isinstance(component, PairViscosity | VelocityFilter | DensityTerm):
        return
    from hypothesis import strategies as st

    from sphkit.testing.strategies import cloud_specs

    for dim in ctx.dims_for((2, 3)):
        if not _applies(ctx, component, dim):
            continue  # e.g. a term whose parameters fix the dimension (a gravity vector)
        strategy = st.tuples(cloud_specs(dims=(dim,)), st.integers(0, 10_000))
        ctx.rec.run(
            "pair_terms.both_ends_match_gather",
            lambda strategy=strategy: ctx.hypothesis(strategy, _body(ctx, component)),
            dim=dim,
            example=example,
        )


def _applies(ctx: Context, component: Component, dim: int) -> bool:
    """Whether a scheme with ``component`` assembles in ``dim`` dimensions."""
    from sphkit.contract.errors import ConfigError
    from sphkit.testing.strategies import CloudSpec

    cloud = CloudSpec(dim=dim, kind="uniform", n=8, h_factor=1.5, seed=0, rho_noise=0.0).build()
    viscosity = component if isinstance(component, PairViscosity) else None
    try:
        probe(ctx, cloud, np.zeros_like(cloud.x), "symmetric", viscosity, [] if viscosity else [component])
    except ConfigError:
        return False
    return True


def _body(ctx: Context, component: Component) -> Any:
    def body(args: Any) -> None:
        spec, seed = args
        cloud = spec.build()
        rng = np.random.default_rng(seed)
        v = rng.normal(size=cloud.x.shape)
        symmetric = ctx.reg().create("formulation", "symmetric")
        viscosity = component if isinstance(component, PairViscosity) else None
        corrections = [] if viscosity is not None else [component]
        once = probe(ctx, cloud, v, symmetric, viscosity, corrections)
        gather = probe(ctx, cloud, v, symmetric, viscosity, corrections, loop="gather")
        for field in ("x", "v", "rho"):
            a, b = once.rate(field), gather.rate(field)
            require(bool(np.all(np.isfinite(a))), f"the pair-once rate of {field} is not finite")
            scale = max(float(np.abs(b).max()), 1e-300)
            diff = float(np.abs(a - b).max())
            require(
                diff <= PAIR_ONCE_TOL * scale,
                f"d{field}/dt from the pair-once loop (the term seen from both ends) differs from the gather "
                f"loop's (the one-sided term) by {diff:.3g}, {diff / scale:.3g} of its size; a two-sided form "
                f"(compile_both / compile_pair_both) must equal the one-sided term called as (j, i, P, -rx, -ry, "
                f"-rz, r, h, wj, hx, hy, hz)",
            )

    return body
