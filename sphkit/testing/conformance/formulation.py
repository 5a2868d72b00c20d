"""Conformance checks of formulations, on random clouds and lattices.

Each check assembles the formulation with the reference kernel and EOS, no
viscosity, and three kernel chains: the plain kernel, kernel renormalisation
(reproduces constants) and kernel renormalisation with the gradient correction
(reproduces linear fields):

- ``formulation.fields``: the formulation's loop reads and writes exactly the
  fields it declares (every other column set to NaN changes nothing; every
  declared read changes something);
- ``formulation.momentum``: ``sum_i m_i dv_i/dt = 0`` to round-off where
  :meth:`~sphkit.contract.components.Formulation.conserves_momentum` says so, the
  measured residual reported otherwise;
- ``formulation.energy_balance``: the rate of the total energy,
  ``sum m v.dv/dt + sum m (p/rho^2) drho/dt``, vanishes (to round-off, relative to
  the gross power, :func:`sphkit.engine.energy.balance_residual`) where
  :meth:`~sphkit.contract.components.Formulation.conserves_energy` says so, the measured
  residual reported otherwise;
- ``formulation.galilean_invariance``: a uniform velocity added to every
  particle changes ``dv/dt`` and ``drho/dt`` by round-off only and ``dx/dt`` by
  that velocity;
- ``formulation.rest``: a periodic lattice of uniform density (and uniform,
  non-zero pressure) at rest stays at rest;
- the direction of the physics (:mod:`.physics`): ``formulation.pressure_direction``
  (a pressure gradient pushes towards low pressure, every chain),
  ``formulation.dissipation_sign`` (a formulation declared dissipative removes energy,
  on approaching pairs), ``formulation.density_smooths`` (no anti-diffusion at rest),
  ``formulation.scheme_terms`` (the scheme's viscosity, velocity filter and density
  term change the rates as each does alone; every chain, in the first dimension) and
  ``formulation.walls_rest`` (still water on particle walls under gravity, 2D).

Every check runs in the same periodic box (:data:`BOX`): the clouds lie in its middle,
away from its sides, so no pair wraps round and their rates are those of a free cloud
(to round-off), and the lattice of ``formulation.rest`` fills it. One pipeline then
serves all the checks of a chain, instead of a periodic and a non-periodic one (the
formulation's loop compiled once, not twice).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sphkit.engine.assembly import SchemeParts
from sphkit.contract.components import Component, Formulation
from sphkit.engine.energy import balance_residual
from sphkit.testing.conformance import physics
from sphkit.testing.conformance._bench import probe
from sphkit.testing.conformance._framework import BENCH_EOS, BENCH_KERNEL, Context, require
from sphkit.testing.probe import RateProbe
from sphkit.testing.stagecheck import stage_discrepancies
from sphkit.testing.strategies import Cloud, CloudSpec, cloud_specs

#: The kernel chains the checks run with: (label, corrections, consistency order).
CHAINS: tuple[tuple[str, tuple[str, ...], int | None], ...] = (
    ("plain kernel", (), None),
    ("kernel renormalisation", ("kernel_renormalisation",), 0),
    ("renormalisation + gradient correction", ("kernel_renormalisation", "gradient_correction"), 1),
)
#: Residuals below this (relative to the sum of the magnitudes of the terms) count as round-off.
ROUND_OFF = 1e-10
#: Side of the periodic box of every check (the clouds are about 1 wide, h at most 0.7).
BOX = physics.BOX


def formulation_behaviour(ctx: Context, formulation: Formulation, example: int | None) -> None:
    dims = ctx.dims_for((2, 3))
    for dim in dims:
        for label, names, order in CHAINS:
            chain = [ctx.reg().create("correction", n) for n in names]
            if order != 0:
                ctx.rec.run(
                    f"formulation.fields [{label}]",
                    lambda dim=dim, chain=chain: _fields(ctx, formulation, dim, chain),
                    dim=dim,
                    example=example,
                )
            for name, check in (("momentum", _momentum), ("energy_balance", _energy), ("galilean_invariance", _galilean)):
                ctx.rec.run(
                    f"formulation.{name} [{label}]",
                    lambda dim=dim, chain=chain, order=order, check=check: _over_clouds(ctx, formulation, dim, chain, order, check),
                    dim=dim,
                    example=example,
                )
            ctx.rec.run(
                f"formulation.rest [{label}]",
                lambda dim=dim, chain=chain: _rest(ctx, formulation, dim, chain),
                dim=dim,
                example=example,
            )
            ctx.rec.run(
                f"formulation.pressure_direction [{label}]",
                lambda dim=dim, chain=chain: physics.pressure_direction(ctx, formulation, dim, chain),
                dim=dim,
                example=example,
            )
            if dim == dims[0]:  # the framework's wiring, in the first dimension only (a pipeline per chain)
                ctx.rec.run(
                    f"formulation.scheme_terms [{label}]",
                    lambda dim=dim, chain=chain, order=order: physics.scheme_terms(ctx, formulation, dim, chain, order),
                    dim=dim,
                    example=example,
                )
        if formulation.dissipates():
            ctx.rec.run(
                "formulation.dissipation_sign",
                lambda dim=dim: physics.dissipation_sign(ctx, formulation, dim),
                dim=dim,
                example=example,
            )
        ctx.rec.run(
            "formulation.density_smooths",
            lambda dim=dim: physics.density_smooths(ctx, formulation, dim),
            dim=dim,
            example=example,
        )
    physics.walls_behaviour(ctx, formulation, example)


def _over_clouds(ctx: Context, f: Formulation, dim: int, chain: list[Component], order: int | None, check: Any) -> str | None:
    """Run ``check`` on random clouds; the largest residual of an undeclared property is the note."""
    residuals: list[float] = []
    ctx.hypothesis(_clouds(dim), lambda spec: check(ctx, f, spec, chain, order, residuals))
    if residuals:
        return f"not declared; measured relative residual up to {max(residuals):.3g}"
    return None


def _clouds(dim: int) -> Any:
    return cloud_specs(dims=(dim,), kinds=("jittered", "uniform"), min_n=30, max_n=200)


def _velocity(cloud: Any, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).normal(size=cloud.x.shape)


def _momentum(ctx: Context, f: Formulation, spec: Any, chain: list[Component], order: int | None, out: list[float]) -> None:
    cloud = spec.build()
    pr = probe(ctx, cloud, _velocity(cloud, spec.seed), f, None, chain, box=BOX)
    require(bool(np.all(np.isfinite(pr.R))), "the rates are not finite")
    if pr.fallbacks.sum():
        return  # a fallen-back correction is not the scheme the declaration is about
    m, a = pr.field("m"), pr.rate("v").reshape(cloud.n, -1)
    total = np.abs(m @ a).max()
    scale = float(np.sum(m * np.linalg.norm(a, axis=1)))
    residual = float(total / scale) if scale > 0 else 0.0
    if f.conserves_momentum(order):
        require(residual <= ROUND_OFF, f"declared to conserve momentum, but |sum m a| / sum m|a| = {residual:.3g}")
    else:
        out.append(residual)


def _energy(ctx: Context, f: Formulation, spec: Any, chain: list[Component], order: int | None, out: list[float]) -> None:
    cloud = spec.build()
    pr = probe(ctx, cloud, _velocity(cloud, spec.seed), f, None, chain, box=BOX)
    require(bool(np.all(np.isfinite(pr.R))), "the rates are not finite")
    if pr.fallbacks.sum():
        return
    residual = balance_residual(pr.field("m"), pr.field("v"), pr.rate("v"), pr.field("p"), pr.field("rho"), pr.rate("rho"))
    if f.conserves_energy(order):
        require(
            residual <= ROUND_OFF,
            f"declared to conserve energy, but |K + U| = {residual:.3g} of the gross power "
            "(K = sum m v.dv/dt, U = sum m p/rho^2 drho/dt; sphkit.engine.energy.balance_residual)",
        )
    else:
        out.append(residual)


def _galilean(ctx: Context, f: Formulation, spec: Any, chain: list[Component], order: int | None, out: list[float]) -> None:
    cloud = spec.build()
    v = _velocity(cloud, spec.seed)
    u0 = np.random.default_rng(spec.seed + 1).normal(size=cloud.dim)
    a = probe(ctx, cloud, v, f, None, chain, box=BOX)
    b = probe(ctx, cloud, v + u0, f, None, chain, box=BOX)
    speed = float(np.abs(v).max() + np.abs(u0).max())
    for name in ("v", "rho"):
        ra, rb = a.rate(name), b.rate(name)
        scale = float(np.abs(ra).max()) + 1e-300
        # velocity differences lose |u0| eps of accuracy, the rates are linear in them
        err = float(np.abs(ra - rb).max())
        require(
            err <= 1e-9 * scale * (1.0 + speed),
            f"adding a uniform velocity {u0.round(3).tolist()} changes d{name}/dt by {err:.3g} (scale {scale:.3g})",
        )
    drift = float(np.abs(b.rate("x") - a.rate("x") - u0).max())
    require(drift <= 1e-12 * speed * 10, f"dx/dt does not move with the added velocity (off by {drift:.3g})")


def _rest(ctx: Context, f: Formulation, dim: int, chain: list[Component]) -> None:
    k = {2: 16, 3: 8}[dim]
    spacing = BOX / k
    axes = [(np.arange(k) + 0.5) * spacing for _ in range(dim)]
    x = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, dim)
    rho = np.full(len(x), 1010.0)  # p > 0 everywhere: a uniform pressure must push nowhere
    cloud = Cloud(x, np.full(len(x), 1000.0 * spacing**dim), rho, 1.3 * spacing, "lattice")
    parts = SchemeParts(ctx.create(BENCH_KERNEL), ctx.create(BENCH_EOS), f, ctx.reg().create("viscosity", "none"), chain)
    pr = RateProbe(parts, x, np.zeros_like(x), rho, cloud.m, cloud.h, rho0=1000.0, periods=(BOX,) * dim + (0.0,) * (3 - dim))
    p = float(pr.field("p")[0])
    scale = p / 1010.0 / cloud.h  # |grad p / rho| of a pressure p varying over h
    a = float(np.abs(pr.rate("v")).max())
    require(a <= 1e-10 * scale, f"a uniform fluid at rest accelerates: max |dv/dt| = {a:.3g} (scale {scale:.3g})")
    drho = float(np.abs(pr.rate("rho")).max())
    require(drho <= 1e-10 * 1010.0, f"a uniform fluid at rest changes its density: max |drho/dt| = {drho:.3g}")
    dx = float(np.abs(pr.rate("x")).max())
    require(dx == 0.0, f"a fluid at rest moves: max |dx/dt| = {dx:.3g}")


def _fields(ctx: Context, f: Formulation, dim: int, chain: list[Component]) -> None:
    cloud = CloudSpec(dim, "jittered", 120, 1.5, 7).build()
    pr = probe(ctx, cloud, _velocity(cloud, 7), f, None, chain, box=BOX)
    stage = next(s for s in pr.pipeline.stages if s.provider == f.name)
    problems = stage_discrepancies(stage, pr.layout, pr.buffers)
    require(not problems, "; ".join(problems))
