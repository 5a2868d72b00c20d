"""Conformance checks of wall treatments: a force wall pushes away, within its range, as
the gradient of its potential; a particle wall compresses fluid that approaches it, holds
still water up, and brakes (no-slip) or lets slide (free-slip) fluid that flows along it."""

from __future__ import annotations

import numpy as np

from sphkit.engine.assembly import SchemeParts, assemble
from sphkit.contract.components import Boundary, ForceBoundary, ParticleBoundary
from sphkit.numerics.kernel_eval import as_compiled
from sphkit.contract.scene import SceneSetup, Walls
from sphkit.engine.simulation import Simulation
from sphkit.testing.conformance._framework import (
    BENCH_EOS,
    BENCH_KERNEL,
    Context,
    require,
)
from sphkit.numerics.timestep import TimestepControl


def boundary_behaviour(ctx: Context, boundary: Boundary, example: int | None) -> None:
    if isinstance(boundary, ParticleBoundary):
        for what in ("approach", "hydrostatic", "slip"):
            ctx.rec.run(f"boundary.walls_{what}", lambda what=what: _walls(ctx, boundary, what), dim=2, example=example)
        return
    if not isinstance(boundary, ForceBoundary):
        return
    for dim in ctx.dims_for((2, 3)):
        ctx.rec.run("boundary.force_pushes_away", lambda dim=dim: _force(ctx, boundary, dim, "away"), dim=dim, example=example)
        ctx.rec.run("boundary.force_range", lambda dim=dim: _force(ctx, boundary, dim, "range"), dim=dim, example=example)
        ctx.rec.run("boundary.potential", lambda dim=dim: _force(ctx, boundary, dim, "potential"), dim=dim, example=example)


def _force(ctx: Context, boundary: ForceBoundary, dim: int, what: str) -> str | None:
    parts = SchemeParts(
        ctx.create(BENCH_KERNEL), ctx.create(BENCH_EOS), ctx.reg().create("formulation", "symmetric"),
        ctx.reg().create("viscosity", "none"), [], [boundary],
    )
    pipeline = assemble(parts, dim, 1000.0, walls=True)
    context = pipeline.context
    accel = as_compiled(boundary.compile_force(context))
    h = 0.013
    reach = boundary.marker_range(h)
    lay = pipeline.layout
    P = lay.allocate(1)
    P[0, lay.offset("m")] = 1000.0 * (h / 1.3) ** dim
    W = np.zeros((1, dim + 2))
    W[0, dim] = P[0, lay.offset("m")]
    W[0, dim + 1] = 1.0
    rng = np.random.default_rng(dim)
    if what == "potential":
        phi_fn = boundary.potential(context)
        if phi_fn is None:
            return "the boundary declares no potential: its work is not in the total energy"
        phi = as_compiled(phi_fn)
    for r in np.linspace(0.05, 1.5, 30) * reach:
        e = rng.normal(size=3)
        e[dim:] = 0.0
        e /= np.linalg.norm(e)
        rx, ry, rz = r * e
        a = np.array(accel(0, 0, P, rx, ry, rz, r, h, W))
        if what == "away":
            require(float(a @ e) >= 0.0, f"the wall force at r = {r / h:.3g} h points towards the marker")
            side = np.linalg.norm(a - (a @ e) * e)
            require(side <= 1e-12 * (np.linalg.norm(a) + 1e-300), f"the wall force at r = {r / h:.3g} h is not central")
        elif what == "range":
            if r >= reach:
                require(not np.any(a), f"the wall force is not zero at r = {r / h:.3g} h, beyond marker_range = {reach / h:.3g} h")
        elif r < 0.95 * reach:
            step = 1e-6 * r
            dphi = (phi(0, 0, P, r + step, h, W) - phi(0, 0, P, r - step, h, W)) / (2.0 * step)
            magnitude = float(a @ e)
            require(
                abs(-dphi - magnitude) <= 1e-5 * abs(magnitude) + 1e-12,
                f"-dphi/dr = {-dphi:.6g} but the force is {magnitude:.6g} at r = {r / h:.3g} h",
            )
    return None


# -- particle walls ---------------------------------------------------------------------------

#: The flat wall of the particle-wall checks: a periodic strip of fluid above rows of wall
#: particles at y < 0 (spacing, columns, fluid rows, wall rows), water-like but small.
_DX, _COLUMNS, _ROWS, _LAYERS = 0.1, 12, 8, 4
_G = 1.0


def _walls(ctx: Context, boundary: ParticleBoundary, what: str) -> str | None:
    """One rate evaluation of a fluid strip on a flat wall, with the bench kernel, a
    linear EOS (c0 = 10), the symmetric formulation and Morris viscosity (nu = 0.01)."""
    X, Y = np.meshgrid((np.arange(_COLUMNS) + 0.5) * _DX, (np.arange(_ROWS) + 0.5) * _DX, indexing="ij")
    x = np.column_stack((X.ravel(), Y.ravel()))
    Xw, Yw = np.meshgrid((np.arange(_COLUMNS) + 0.5) * _DX, -(np.arange(_LAYERS) + 0.5) * _DX, indexing="ij")
    xw = np.column_stack((Xw.ravel(), Yw.ravel()))
    face = xw.copy()
    face[:, 1] = 0.0
    v = np.zeros_like(x)
    rho = np.ones(len(x))
    p_init = walls_p = None
    if what == "approach":
        v[:, 1] = -0.1  # the whole strip moves towards the wall
    elif what == "slip":
        v[:, 0] = 0.1  # a plug flow along a wall at rest
    else:
        H = _ROWS * _DX
        p_init, walls_p = _G * (H - x[:, 1]), _G * (H - xw[:, 1])
    setup = SceneSetup(
        dim=2, x=x, v=v, rho=rho, m=np.full(len(x), _DX * _DX), spacing=_DX, rho0=1.0,
        periods=(_COLUMNS * _DX, 0.0, 0.0),
        walls=Walls(xw, np.full(len(xw), _DX * _DX), np.ones(len(xw)), _DX, surface=face),
        p_init=p_init, walls_p=walls_p,
    )
    reg = ctx.reg()
    forces = [reg.create("body_force", "gravity", {"g": [0.0, -_G]})] if what == "hydrostatic" else []
    parts = SchemeParts(
        ctx.create(BENCH_KERNEL), reg.create("eos", "linear", {"c0": 10.0}), reg.create("formulation", "symmetric"),
        reg.create("viscosity", "morris_laminar", {"mu": 0.01}), [], [boundary], forces,
    )
    sim = Simulation(setup, parts, reg.create("integrator", "predictor_corrector"), 1.3, TimestepControl())
    lay = sim.layout
    R = np.zeros_like(sim.P)
    sim._evaluate(R, 0.0)
    fluid = sim.P[:, lay.offset("kind")] == 0.0 if "kind" in lay else np.ones(sim.P.shape[0], bool)
    first = fluid & (sim.P[:, 1] < _DX)
    ov = lay.offset("v")
    if what == "approach":
        drho = R[first, lay.offset("rho")]
        require(
            float(drho.min()) > 0.0,
            f"fluid moving towards the wall is not compressed next to it: drho/dt = {drho.min():.3g} on the first row "
            "(the wall lets the fluid through)",
        )
    elif what == "hydrostatic":
        ay = R[first, ov + 1]
        require(
            float(ay.min()) > -0.5 * _G,
            f"still water is not held up: the first row above the wall accelerates at {ay.min() / _G:.3g} g",
        )
    else:
        ax = R[first, ov]
        slip = boundary.slip()
        if slip == "no_slip":
            require(
                float(ax.max()) < -1e-3 * 0.01 * 0.1 / _DX**2,
                f"a declared no-slip wall does not brake a plug flow along it: du/dt = {ax.max():.3g} on the first row",
            )
        else:
            require(
                float(np.abs(ax).max()) <= 1e-6 * 0.01 * 0.1 / _DX**2,
                f"a declared free-slip wall drags a plug flow along it: du/dt = {ax.min():.3g} on the first row",
            )
    return None
