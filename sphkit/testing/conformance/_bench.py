"""The reference scheme the behavioural checks assemble a component into."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from sphkit.engine.assembly import SchemeParts
from sphkit.contract.components import Component, Formulation, Viscosity
from sphkit.testing.conformance._framework import BENCH_EOS, BENCH_KERNEL, Context
from sphkit.testing.probe import RateProbe


def sums_by_row(i: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    """``out[k] = sum of values[p] over the pairs p with i[p] == k``."""
    out = np.zeros((n,) + values.shape[1:])
    np.add.at(out, i, values)
    return out


def probe(
    ctx: Context,
    cloud: Any,
    v: np.ndarray,
    formulation: str | Formulation,
    viscosity: Viscosity | None,
    corrections: Sequence[Component],
    rho0: float = 1000.0,
    box: float = 0.0,
    loop: str = "pairs",
) -> RateProbe:
    """The rates of ``cloud`` with velocities ``v`` under the reference kernel and EOS, the
    formulation (a component or a registered name), ``viscosity`` (default none) and ``corrections``.

    With ``box > 0`` the cloud is centred in a periodic box of that side (no pair wraps
    round when the box is wider than the cloud and twice the support: the rates are the
    free cloud's, to round-off), so that these checks and those of a periodic lattice in
    the same box run one compiled pipeline."""
    reg = ctx.reg()
    parts = SchemeParts(
        ctx.create(BENCH_KERNEL),
        ctx.create(BENCH_EOS),
        formulation if isinstance(formulation, Formulation) else reg.create("formulation", formulation),
        viscosity if viscosity is not None else reg.create("viscosity", "none"),
        list(corrections),
    )
    if box <= 0.0:
        return RateProbe(parts, cloud.x, v, cloud.rho, cloud.m, cloud.h, rho0=rho0, loop=loop)
    dim = cloud.x.shape[1]
    lo, hi = cloud.x.min(axis=0), cloud.x.max(axis=0)
    x = cloud.x + (0.5 * box - 0.5 * (lo + hi))
    pr = RateProbe(parts, x, v, cloud.rho, cloud.m, cloud.h, rho0=rho0, periods=(box,) * dim + (0.0,) * (3 - dim), loop=loop)
    # no pair may wrap round: the cloud's width and the support (twice, with room for the skin) fit the box
    support = pr.pipeline.chain.kernel.support_radius(cloud.h)
    if float(np.max(hi - lo)) + 2.5 * support > box:
        raise ValueError(f"a cloud {np.round(hi - lo, 3).tolist()} wide with a support of {support:.3g} does not fit a periodic box of {box}")
    return pr
