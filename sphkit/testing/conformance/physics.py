"""Conformance checks of the direction of a formulation's physics: the signs the
structural checks (:mod:`.formulation`) cannot see.

- ``formulation.pressure_direction [chain]``: a pressure rising linearly along a random
  direction ``k`` (a lattice at rest, the density set by the EOS's inverse) accelerates
  the fluid against ``k``, by ``|grad p| / rho`` within a factor of two (the
  mass-weighted mean over the particles farther than the support from the cloud's edge);
- ``formulation.dissipation_sign`` (plain kernel; formulations whose ``dissipates()`` is
  true): the energy rate ``E' = sum m v.dv/dt + sum m (p/rho^2) drho/dt`` of the
  inviscid rates, at uniform density, is ``<= 0`` on a uniformly compressing cloud
  (every pair approaching), an expanding one (every pair receding), random velocities
  and a density bump at rest, and ``< 0`` on the compression: a dissipation that acts on
  receding pairs (``< 0`` on the expansion, zero on the compression) fails, and so does
  one that removes nothing; a formulation whose only dissipation is a density diffusion
  (zero on both radial flows) passes with ``< 0`` on the bump;
- ``formulation.density_smooths`` (plain kernel): at rest, with a density bump, the
  internal energy rate ``sum m (p/rho^2) drho/dt <= 0``: a continuity equation that
  diffuses density moves mass from high to low pressure, never the other way;
- ``formulation.scheme_terms [chain]``: the scheme's pair terms the framework adds (a
  pair viscosity, the ``xsph`` velocity filter, the ``density_diffusion`` term) change
  the rates exactly as each term does alone: ``dv/dt`` by the viscosity's own pair term
  summed over the pairs with the formulation's declared momentum gradient (and it removes
  energy), ``dx/dt`` by the filter's sum, ``drho/dt`` by the density term's sum with the
  continuity gradient (nothing on the fluid for ``density_terms = "walls"``), and nothing
  else (in the first dimension checked: one pipeline per chain);
- ``formulation.walls_rest [boundary]`` (2D): still water on a floor of wall particles
  (``dynamic_boundary``, ``generalised_wall``) in hydrostatic equilibrium under
  ``gravity``: the mean vertical acceleration of the interior and of the layer next to
  the wall is within 20 % of ``g`` of zero, the wall particles' ``dx/dt`` and ``dv/dt``
  are zero, every rate is finite.

The clouds and lattices lie in the middle of the periodic box of :mod:`.formulation`
(:data:`BOX`), so these checks share its compiled pipelines; the scheme-terms and wall
checks assemble a pipeline of their own per chain and per boundary.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from sphkit.engine.assembly import SchemeParts
from sphkit.contract.components import Component, Formulation
from sphkit.testing.conformance._bench import probe
from sphkit.testing.conformance._framework import BENCH_EOS, BENCH_KERNEL, Context, require
from sphkit.testing.probe import RateProbe
from sphkit.testing.strategies import Cloud

#: Side of the periodic box the clouds sit in the middle of (that of :mod:`.formulation`).
BOX = 8.0
#: Energy rates within this fraction of the gross power of zero are round-off.
ROUND_OFF = 1e-10
#: The range ``-a.k / (|grad p| / rho)`` may take in ``formulation.pressure_direction``.
PRESSURE_RATIO = (0.5, 2.0)
#: The largest mean vertical acceleration of still water on a wall, in units of ``g``.
REST_TOL = 0.2
#: Largest difference between a scheme term's effect on the rates and the term's own sum,
#: relative to the size of that sum (the two sides differ by the rounding of the
#: formulation's own terms in two compiled loops).
TERMS_TOL = 1e-8
#: Hypothesis draws of the checks on lattices (they differ in the direction and ``h`` only)
#: and of the scheme-terms check (a structural property, with a Python reference loop).
LATTICE_EXAMPLES = 3
TERMS_EXAMPLES = 3
#: The scheme terms added per kernel chain (by consistency order): a pair viscosity, the
#: velocity filter and the density term. Monaghan's term on approaching pairs, alpha = 1,
#: on the plain kernel, where it removes energy pair by pair; Morris' laminar term on the
#: corrected chains, where the declared momentum gradient matters.
TERM_VISCOSITY: dict[int | None, tuple[str, str, dict[str, Any]]] = {
    None: ("viscosity", "monaghan_artificial", {"alpha": 1.0, "pairs": "approaching"}),
    0: ("viscosity", "morris_laminar", {"mu": 1.0}),
    1: ("viscosity", "morris_laminar", {"mu": 1.0}),
}
TERM_FILTER = ("correction", "xsph", {"eps": 0.5})
TERM_DENSITY = ("correction", "density_diffusion", {"delta": 0.1})
#: The particle walls of ``formulation.walls_rest``.
WALL_BOUNDARIES = ("dynamic_boundary", "generalised_wall")


def _fraction(rate: float, gross: float) -> float:
    return rate / gross if gross > 0.0 else 0.0


# -- the pressure pushes towards low pressure ----------------------------------------------


def pressure_direction(ctx: Context, f: Formulation, dim: int, chain: list[Component]) -> str | None:
    """A lattice at rest whose EOS pressure rises linearly along a random direction ``k``
    (by 4 % of its mean across the lattice): the interior accelerates against ``k`` by
    about ``|grad p| / rho``.

    A lattice, not a jittered cloud: a uniform pressure pushes nowhere only where the
    neighbourhoods are symmetric, and the mean pressure is 25 times its variation. Every
    built-in pressure is the EOS's of the density column at the start (EDAC evolves ``p``
    from there), EDAC's volumes from the summation density, which on a
    lattice of masses ``rho dx^dim`` is the density column to the lattice's accuracy; the
    transport-velocity background pressure moves the particles (``dv_transport``), not
    ``dv/dt``."""
    from hypothesis import strategies as st

    eos: Any = ctx.create(BENCH_EOS)
    rho0 = 1000.0
    c0 = float(eos.reference_sound_speed(rho0))
    k = {2: 20, 3: 12}[dim]
    dx = 1.0 / k
    axes = [(np.arange(k) + 0.5) * dx for _ in range(dim)]
    x = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, dim)
    centre = x.mean(axis=0)
    p0 = 0.1 * rho0 * c0 * c0
    gradient = 0.04 * p0  # over the lattice's width of 1
    notes: list[float] = []

    def body(args: Any) -> None:
        seed, h_factor = args
        e = np.random.default_rng(seed).normal(size=dim)
        e /= np.linalg.norm(e)
        p = p0 + gradient * ((x - centre) @ e)
        rho = np.asarray(eos.density(p + eos.background_pressure(rho0), rho0), dtype=np.float64)
        m = rho * dx**dim
        h = h_factor * dx
        pr = probe(ctx, Cloud(x, m, rho, h, "lattice"), np.zeros_like(x), f, None, chain, rho0=rho0, box=BOX)
        a = pr.rate("v").reshape(len(x), -1)
        require(bool(np.all(np.isfinite(a))), "the rates are not finite")
        support = pr.pipeline.chain.kernel.support_radius(h)
        lo, hi = x.min(axis=0), x.max(axis=0)
        inner = np.all((x - lo > support) & (hi - x > support), axis=1)
        mi = m[inner]
        mean = (mi[:, None] * a[inner]).sum(axis=0) / mi.sum()
        expected = gradient / float(rho[inner].mean())
        along = float(mean @ e)
        across = float(np.linalg.norm(mean - along * e))
        where = f"(direction k = {np.round(e, 3).tolist()}, h = {h_factor:.3g} dx, {int(inner.sum())} interior particles)"
        require(
            along < 0.0,
            f"a pressure rising along k accelerates the fluid towards high pressure (mean a.k = {along:+.3g} against "
            f"the expected -|grad p|/rho = {-expected:.3g}): check the sign of the pressure term {where}",
        )
        ratio = -along / expected
        require(
            PRESSURE_RATIO[0] <= ratio <= PRESSURE_RATIO[1],
            f"a linear pressure pushes the fluid towards low pressure, but by {ratio:.3g} times |grad p|/rho "
            f"(mean a.k = {along:.3g}, expected {-expected:.3g}; allowed {PRESSURE_RATIO[0]}..{PRESSURE_RATIO[1]}): "
            f"check the weights of the pressure term {where}",
        )
        require(
            across <= 0.5 * expected,
            f"the pressure force is not along the pressure gradient: the mean acceleration has {across:.3g} across k "
            f"(|grad p|/rho = {expected:.3g}) {where}",
        )
        notes.append(ratio)

    strategy = st.tuples(st.integers(0, 2**31 - 1), st.floats(1.2, 1.5))
    ctx.hypothesis(strategy, body, at_most=LATTICE_EXAMPLES)
    if notes:
        return f"-a.k / (|grad p|/rho) from {min(notes):.3g} to {max(notes):.3g}"
    return None


# -- dissipation has the right sign ---------------------------------------------------------


def _clouds(dim: int) -> Any:
    from sphkit.testing.strategies import cloud_specs

    return cloud_specs(dims=(dim,), kinds=("jittered", "uniform"), min_n=30, max_n=200, rho_noise=0.0)


def _at_rest_with_bump(ctx: Context, f: Formulation, cloud: Cloud) -> tuple[float, float]:
    """``(U, S)`` on ``cloud`` at rest with a density bump (2 %) in its middle: the internal
    energy rate ``sum m (p/rho^2) drho/dt`` of the fluid and the gross power."""
    centre = 0.5 * (cloud.x.min(axis=0) + cloud.x.max(axis=0))
    r2 = np.sum((cloud.x - centre) ** 2, axis=1)
    rho = 1010.0 * (1.0 + 0.02 * np.exp(-r2 / (2.0 * 0.2**2)))
    volume = cloud.m / cloud.rho
    pr = probe(ctx, Cloud(cloud.x, rho * volume, rho, cloud.h, cloud.kind), np.zeros_like(cloud.x), f, None, [], box=BOX)
    require(bool(np.all(np.isfinite(pr.R))), "the rates are not finite")
    return pr.energy_rate()


def dissipation_sign(ctx: Context, f: Formulation, dim: int) -> str | None:
    """The energy rate of a formulation declared dissipative, at uniform density (where an
    energy-consistent formulation's pressure work cancels its internal energy change pair by
    pair): ``<= 0`` on a compressing, an expanding and a random velocity field, ``< 0`` on
    the compression. A formulation whose only dissipation is a density diffusion (nothing on
    the compression nor on the expansion) is held to removing energy from a density bump at
    rest instead."""
    rates: list[float] = []

    def body(spec: Any) -> None:
        cloud = spec.build()
        cloud = Cloud(cloud.x, cloud.m, np.full(cloud.n, 1010.0), cloud.h, cloud.kind)  # p > 0
        centre = 0.5 * (cloud.x.min(axis=0) + cloud.x.max(axis=0))
        rng = np.random.default_rng(spec.seed)
        compression, expansion = "on a compressing cloud (every pair approaching)", "on an expanding cloud (every pair receding)"
        bump = "on a density bump at rest"
        fields = {
            compression: -(cloud.x - centre),
            expansion: cloud.x - centre,
            "on a cloud with random velocities": 0.5 * rng.normal(size=cloud.x.shape),
        }
        measured = {}
        for what, v in fields.items():
            pr = probe(ctx, cloud, v, f, None, [], box=BOX)
            require(bool(np.all(np.isfinite(pr.R))), "the rates are not finite")
            measured[what] = pr.energy_rate()
        measured[bump] = _at_rest_with_bump(ctx, f, cloud)
        for what, (rate, gross) in measured.items():
            require(
                rate <= ROUND_OFF * gross,
                f"declared dissipative, but it adds energy at the rate E' = {rate:+.3g} {what} "
                f"({_fraction(rate, gross):+.3g} of the gross power {gross:.3g}; E' = sum m v.dv/dt + sum m p/rho^2 drho/dt)",
            )

        def removes(what: str) -> bool:
            rate, gross = measured[what]
            return rate < -ROUND_OFF * gross

        ec = measured[compression][0]
        if removes(expansion):
            require(
                removes(compression),
                f"declared dissipative, but on a cloud whose pairs all approach it removes no energy (E' = {ec:.3g}), "
                f"while on one whose pairs all recede it does (E' = {measured[expansion][0]:.3g}): is the dissipation "
                "applied to receding pairs?",
            )
        else:
            require(
                removes(compression) or removes(bump),
                f"declared dissipative, but on a cloud whose pairs all approach it removes no energy (E' = {ec:.3g}), "
                f"nor on a density bump at rest (E' = {measured[bump][0]:.3g}): is the "
                "dissipation applied to receding pairs, or missing?",
            )
        rates.append(_fraction(ec, measured[compression][1]))

    ctx.hypothesis(_clouds(dim), body)
    if rates:
        return f"on the compression E'/S from {min(rates):.3g} to {max(rates):.3g}"
    return None


def density_smooths(ctx: Context, f: Formulation, dim: int) -> str | None:
    """At rest, with a density bump: ``U = sum m (p/rho^2) drho/dt <= 0``. A continuity
    equation that diffuses density (a Riemann solver's interface velocity) moves mass from
    high to low pressure and lowers the internal energy; one that does nothing at rest has
    ``U = 0``."""
    rates: list[float] = []

    def body(spec: Any) -> None:
        rate, gross = _at_rest_with_bump(ctx, f, spec.build())
        require(
            rate <= ROUND_OFF * gross,
            f"drho/dt at rest moves mass towards high pressure: anti-diffusive (on a density bump at rest the internal "
            f"energy rate sum m p/rho^2 drho/dt = {rate:+.3g} > 0, {_fraction(rate, gross):+.3g} of its gross {gross:.3g})",
        )
        rates.append(_fraction(rate, gross))

    ctx.hypothesis(_clouds(dim), body)
    if rates and min(rates) < -ROUND_OFF:
        return f"diffuses density at rest: U/S down to {min(rates):.3g}"
    return None


# -- each term of a scheme changes the rates as it does alone ----------------------------------


class _PairTable:
    """The listed pairs of a probe within the support, with both ends' corrected kernels,
    for a reference loop in Python over a term's own (one-sided) pair function."""

    def __init__(self, pr: RateProbe):
        i, j, w, g = pr.pairs()
        n = pr.P.shape[0]
        key = i * n + j
        order = np.argsort(key)
        back = order[np.searchsorted(key[order], j * n + i)]
        require(bool(np.all(key[back] == j * n + i)), "the neighbour list is not symmetric")
        x = np.zeros((n, 3))
        x[:, : pr.dim] = pr.field("x")
        r = x[i] - x[j]
        dist = np.sqrt(np.sum(r * r, axis=1))
        cut = pr.pipeline.chain.kernel.support_radius(pr.h)
        keep = dist < cut
        self.pr = pr
        self.i, self.j, self.w, self.g, self.back = i[keep], j[keep], w[keep], g[keep], back
        self.g_back = g[back][keep]  # G_ji: the pair seen from j
        self.r, self.dist = r[keep], dist[keep]

    def gradient(self, choice: str) -> np.ndarray:
        """The pair gradient ``choice`` seen from ``i`` (:func:`sphkit.engine.formloop.gradient_of`)."""
        if choice == "evaluation_point":
            return self.g
        if choice == "as_written":
            return -self.g_back
        if choice == "antisymmetric":
            return 0.5 * (self.g - self.g_back)
        raise ValueError(f"unknown pair gradient {choice!r}")

    def total(self, term: Callable[..., Any], gradient: np.ndarray, vector: bool) -> np.ndarray:
        """``sum_j term(i, j, P, r_ij, r, h, w_i, gamma)`` for every particle, in a Python loop."""
        P, h, n = self.pr.P, self.pr.h, self.pr.P.shape[0]
        out = np.zeros((n, 3)) if vector else np.zeros(n)
        rows = zip(
            self.i.tolist(), self.j.tolist(), self.r.tolist(), self.dist.tolist(), self.w.tolist(), gradient.tolist(),
            strict=True,
        )
        for a, b, (rx, ry, rz), r, w, (gx, gy, gz) in rows:
            out[a] += term(a, b, P, rx, ry, rz, r, h, w, gx, gy, gz)
        return out[:, : self.pr.dim] if vector else out


def scheme_terms(ctx: Context, f: Formulation, dim: int, chain: list[Component], order: int | None) -> str | None:
    """The rates with a pair viscosity, ``xsph`` and ``density_diffusion`` less those without
    them: ``dv/dt`` changes by the viscosity's own term (the declared momentum gradient),
    ``dx/dt`` by the filter's, ``drho/dt`` by the density term's (the continuity gradient;
    nothing on the fluid when ``density_terms`` is ``"walls"``), each compared with a
    Python loop over the component's own pair function.

    Two states separate the terms in one pipeline: random velocities (the viscosity and
    the filter act; ``drho/dt`` is compared only when the formulation does not read the
    filtered velocity, which the filter changes) and rest (only the density term acts)."""
    reg = ctx.reg()
    viscosity: Any = ctx.create(TERM_VISCOSITY[order])
    flt: Any = ctx.create(TERM_FILTER)
    density: Any = ctx.create(TERM_DENSITY)
    equations = f.equations(dim)
    reads_vstar = "vstar" in f.fields(dim).reads
    walls_only = equations.density_terms == "walls"
    none: Any = reg.create("viscosity", "none")
    labels = f"{viscosity.name}, {flt.name}, {density.name}"
    powers: list[float] = []

    def compare(rate: str, what: str, got: np.ndarray, expected: np.ndarray, base: np.ndarray, where: str) -> None:
        size = float(np.abs(expected).max(initial=0.0))
        diff = float(np.abs(got - expected).max(initial=0.0))
        if size == 0.0:
            # the term vanishes in this state (or may not act here): nothing else may change the rate
            require(
                diff <= 1e-12 * float(np.abs(base).max(initial=0.0)) + 1e-300,
                f"{rate} changes by {diff:.3g} where {what} is zero: a term of the scheme ({labels}) acts where it "
                f"must not {where}",
            )
            return
        moved = float(np.abs(got).max(initial=0.0))
        require(
            moved > TERMS_TOL * size,
            f"{what}: {rate} with it equals {rate} without it (the term is {size:.3g}): the framework does not add it "
            f"{where}",
        )
        require(
            diff <= TERMS_TOL * size,
            f"{what}: {rate} with the scheme's terms less {rate} without them differs from the term's own sum over the "
            f"pairs by {diff:.3g} ({diff / size:.3g} of its size {size:.3g}; or another of the terms leaks into {rate}) "
            f"{where}",
        )

    def body(spec: Any) -> None:
        cloud = spec.build()
        rng = np.random.default_rng(spec.seed)
        for state in ("moving", "rest"):
            v = rng.normal(size=cloud.x.shape) if state == "moving" else np.zeros_like(cloud.x)
            base = probe(ctx, cloud, v, f, none, chain, box=BOX)
            full = probe(ctx, cloud, v, f, viscosity, [*chain, flt, density], box=BOX)
            require(bool(np.all(np.isfinite(full.R))), "the rates with the scheme's terms are not finite")
            table = _PairTable(full)
            fctx = full.pipeline.context
            dv = full.rate("v") - base.rate("v")
            dxdt = full.rate("x") - base.rate("x")
            drho = full.rate("rho") - base.rate("rho")
            visc = table.total(viscosity.compile_pair(fctx), table.gradient(equations.momentum), True)
            moved = table.total(flt.compile(fctx), table.g, True)
            diffusion = table.total(density.compile(fctx), table.gradient(equations.continuity), False)
            if walls_only:
                diffusion = np.zeros_like(diffusion)
            where = "(random velocities)" if state == "moving" else "(at rest, where only the density term acts)"
            compare(
                "dv/dt",
                f"the pair viscosity {viscosity.name} (its pair term with the declared momentum gradient "
                f"{equations.momentum!r})",
                dv, visc, base.rate("v"), where,
            )
            compare("dx/dt", f"the velocity filter {flt.name}", dxdt, moved, base.rate("x"), where)
            if state == "rest" or not reads_vstar:
                what = (
                    f"the density term {density.name} on the fluid of a formulation whose density terms act on wall "
                    "particles only (density_terms = 'walls')"
                    if walls_only
                    else f"the density term {density.name} (its pair term with the declared continuity gradient "
                    f"{equations.continuity!r})"
                )
                compare("drho/dt", what, drho, diffusion, base.rate("rho"), where)
            if state == "moving":
                power = float(np.sum(cloud.m * np.einsum("ij,ij->i", v, dv)))
                scale = float(np.sum(cloud.m * np.linalg.norm(v, axis=1) * np.linalg.norm(dv, axis=1)))
                require(
                    power < -1e-12 * scale,
                    f"the pair viscosity {viscosity.name} adds energy in this formulation's scheme: its power "
                    f"sum m v.(dv/dt with it - without) = {power:+.3g} (scale {scale:.3g}) on random velocities",
                )
                powers.append(power / scale)

    from sphkit.testing.strategies import cloud_specs

    strategy = cloud_specs(dims=(dim,), kinds=("jittered", "uniform"), min_n=30, max_n=120)
    ctx.hypothesis(strategy, body, at_most=TERMS_EXAMPLES)
    if powers:
        return f"{labels}; the viscosity's power / scale from {min(powers):.3g} to {max(powers):.3g}"
    return None


# -- walls and gravity ---------------------------------------------------------------------

#: Still water on a floor: spacing, columns (periodic), fluid rows, wall rows, gravity.
_DX, _COLUMNS, _ROWS, _LAYERS, _G = 0.1, 10, 16, 4, 1.0


def walls_rest(ctx: Context, f: Formulation, boundary_name: str) -> str | None:
    """Still water ``_ROWS`` deep on ``_LAYERS`` rows of wall particles, periodic along the
    floor, in hydrostatic equilibrium (``p = rho0 g (H - y)``, the density by the EOS's
    inverse, masses ``rho dx^2``; the wall particles continue the hydrostatic pressure
    below the floor) under the ``gravity`` body force, one rate evaluation with the plain
    kernel and no viscosity: the interior (farther than the support from the floor and
    from the free top) and the layer within the support of the floor each have a mean
    vertical acceleration within ``REST_TOL g`` of zero (on this lattice both are within
    1 % of ``g`` for every built-in formulation; the free top, whose support is cut, is
    not judged);
    the wall particles do not move (``dx/dt = dv/dt = 0``); no rate is NaN."""
    reg = ctx.reg()
    eos: Any = ctx.create(BENCH_EOS)
    rho0 = 1000.0
    X, Y = np.meshgrid((np.arange(_COLUMNS) + 0.5) * _DX, (np.arange(_ROWS) + 0.5) * _DX, indexing="ij")
    Xw, Yw = np.meshgrid((np.arange(_COLUMNS) + 0.5) * _DX, -(np.arange(_LAYERS) + 0.5) * _DX, indexing="ij")
    x = np.vstack((np.column_stack((X.ravel(), Y.ravel())), np.column_stack((Xw.ravel(), Yw.ravel()))))
    wall = np.zeros(len(x), dtype=bool)
    wall[X.size :] = True
    surface = x[wall].copy()
    surface[:, 1] = 0.0
    H = _ROWS * _DX
    p = rho0 * _G * (H - x[:, 1])
    rho = np.asarray(eos.density(p + eos.background_pressure(rho0), rho0), dtype=np.float64)
    m = rho * _DX**2
    kernel: Any = ctx.create(BENCH_KERNEL)
    none: Any = reg.create("viscosity", "none")
    boundary: Any = reg.create("boundary", boundary_name)
    gravity: Any = reg.create("body_force", "gravity", {"g": [0.0, -_G]})
    parts = SchemeParts(kernel, eos, f, none, [], [boundary], [gravity])
    h = 1.3 * _DX
    pr = RateProbe(
        parts, x, np.zeros_like(x), rho, m, h, rho0=rho0, periods=(_COLUMNS * _DX, 0.0, 0.0), wall=wall,
        wall_surface=surface,
    )
    R = pr.R
    bad = ~np.all(np.isfinite(R), axis=1)
    require(not bad.any(), f"still water on {boundary_name}: {int(bad.sum())} particles have rates that are not finite")
    for name in ("x", "v"):
        moved = float(np.abs(pr.rate(name)[wall]).max())
        require(moved == 0.0, f"the wall particles of {boundary_name} move: max |d{name}/dt| = {moved:.3g} on a wall particle")
    support = pr.pipeline.chain.kernel.support_radius(h)
    y, ay = x[:, 1], pr.rate("v")[:, 1]
    means = []
    for what, layer in (
        ("the interior's", ~wall & (y > support) & (y < H - support)),
        ("the layer next to the wall (within the support of it)", ~wall & (y <= support)),
    ):
        mean = float(np.sum(m[layer] * ay[layer]) / np.sum(m[layer]))
        require(
            abs(mean) <= REST_TOL * _G,
            f"still water on {boundary_name} under gravity is not at rest: {what} mean vertical acceleration is "
            f"{mean / _G:+.3g} g (allowed {REST_TOL:g} g): the pressure gradient does not balance gravity",
        )
        means.append(mean / _G)
    return f"mean a_y = {means[0]:+.3g} g in the interior, {means[1]:+.3g} g next to the wall"


def walls_behaviour(ctx: Context, f: Formulation, example: int | None, boundaries: Sequence[str] = WALL_BOUNDARIES) -> None:
    """``formulation.walls_rest [boundary]`` for each boundary, in 2D."""
    if not ctx.dims_for((2,)):
        return
    for name in boundaries:
        ctx.rec.run(f"formulation.walls_rest [{name}]", lambda name=name: walls_rest(ctx, f, name), dim=2, example=example)
