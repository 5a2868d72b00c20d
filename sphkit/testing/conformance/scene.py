"""Conformance checks of scenes: ``build()`` returns a valid set-up the watchdog accepts."""

from __future__ import annotations

import math

import numpy as np

from sphkit.contract.components import Scene
from sphkit.contract.scene import SceneSetup
from sphkit.engine.simulation import Watchdog
from sphkit.testing.conformance._framework import Context, require


def scene_behaviour(ctx: Context, scene: Scene, example: int | None) -> None:
    built: list[SceneSetup] = []

    def build() -> None:
        setup = scene.build()
        require(isinstance(setup, SceneSetup), f"build() returned {type(setup).__name__}; expected sphkit.contract.scene.SceneSetup")
        built.append(setup)

    if not ctx.rec.run("scene.builds", build, example=example):
        return
    setup = built[0]
    ctx.rec.run("scene.setup_is_valid", lambda: _valid(setup), example=example)
    ctx.rec.run("scene.watchdog_accepts_initial_state", lambda: _healthy(setup), example=example)
    if scene.dimension is not None:
        ctx.rec.run(
            "scene.dimension",
            lambda: require(setup.dim == scene.dimension, f"dimension = {scene.dimension} but build() gives {setup.dim}D"),
            example=example,
        )
    estimate = scene.estimate_particles()
    if estimate is not None:
        ctx.rec.run(
            "scene.estimate_particles",
            lambda: require(
                abs(estimate - setup.n) <= max(2, 0.1 * setup.n),
                f"estimate_particles() = {estimate} but build() places {setup.n} (more than 10 % off)",
            ),
            example=example,
        )
    if setup.default_metrics:
        names = set(ctx.reg().names("metric"))
        missing = [m for m in setup.default_metrics if m not in names]
        ctx.rec.run(
            "scene.default_metrics_registered",
            lambda: require(not missing, f"default_metrics names unregistered metrics: {missing}"),
            example=example,
        )
    if setup.reference is not None:
        ctx.rec.run("scene.reference", lambda: _reference(setup), example=example)


def _valid(s: SceneSetup) -> None:
    require(s.dim in (1, 2, 3), f"dim is {s.dim!r}; expected 1, 2 or 3")
    require(s.n >= 1, "the scene places no particles")
    for name, shape in (("x", (s.n, s.dim)), ("v", (s.n, s.dim)), ("rho", (s.n,)), ("m", (s.n,))):
        a = getattr(s, name)
        require(a.shape == shape, f"{name} has shape {a.shape}; expected {shape}")
        require(bool(np.all(np.isfinite(a))), f"{name} is not finite everywhere")
    require(bool(np.all(s.m > 0.0)), "a particle mass is not positive")
    require(bool(np.all(s.rho > 0.0)), "a particle density is not positive")
    require(math.isfinite(s.spacing) and s.spacing > 0.0, f"spacing is {s.spacing!r}; expected a length > 0")
    require(math.isfinite(s.rho0) and s.rho0 > 0.0, f"rho0 is {s.rho0!r}; expected a density > 0")
    require(len(s.periods) == 3 and all(p >= 0.0 for p in s.periods), f"periods is {s.periods!r}")
    for d, period in enumerate(s.periods[: s.dim]):
        if period > 0.0:
            x = s.x[:, d]
            require(bool(np.all((x >= 0.0) & (x < period))), f"x[:, {d}] leaves the periodic box [0, {period:g})")
    if s.p_init is not None:
        require(s.p_init.shape == (s.n,) and bool(np.all(np.isfinite(s.p_init))), "p_init must be a finite [n] array")
    if s.walls is not None:
        w = s.walls
        require(w.x.shape == (w.n, s.dim) and w.m.shape == (w.n,) and w.rho.shape == (w.n,), "walls arrays disagree in shape")
        require(bool(np.all(w.m > 0.0) and np.all(w.rho > 0.0)), "a wall particle's mass or density is not positive")
        require(w.spacing > 0.0, f"walls.spacing is {w.spacing!r}")
        require(s.bounds is not None, "a scene with walls gives the bounds the fluid must stay in")
        if s.walls_p is not None:
            require(s.walls_p.shape == (w.n,), "walls_p must be a [n_walls] array")


def _healthy(s: SceneSetup) -> None:
    lo, hi = Watchdog().density_band
    if s.p_init is None:
        ratio = s.rho / s.rho0
        require(
            bool(np.all((ratio >= lo) & (ratio <= hi))),
            f"initial densities leave the watchdog's band [{lo:g}, {hi:g}] rho0: {ratio.min():.3g}..{ratio.max():.3g}",
        )
    if s.bounds is not None:
        lower, upper = (np.asarray(b, dtype=float) for b in s.bounds)
        outside = int(np.count_nonzero(np.any((s.x < lower) | (s.x > upper), axis=1)))
        require(outside == 0, f"{outside} fluid particle(s) start outside the scene's bounds")


def _reference(s: SceneSetup) -> None:
    assert s.reference is not None
    for t in (0.0, 1e-3):
        ref = s.reference(t)
        require(isinstance(ref, dict), f"reference({t}) returned {type(ref).__name__}; expected a dict")
        # NaN says "no reference at this time" (e.g. outside measured data); infinities are errors
        bad = {k: v for k, v in ref.items() if not (isinstance(k, str) and isinstance(v, int | float) and not math.isinf(v))}
        require(not bad, f"reference({t}) has entries that are not numbers by name (or infinite): {bad}")
