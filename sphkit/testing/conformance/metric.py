"""Conformance checks of metrics: finite numbers by name, deterministic, and a summary."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from sphkit.contract.components import Metric
from sphkit.contract.scene import SceneSetup, StateView
from sphkit.testing.conformance._framework import Context, require

#: The scene a metric is checked on when no registered scene lists it among its defaults.
FALLBACK_SCENE = "elliptical_drop"


def metric_behaviour(ctx: Context, metric: Metric, example: int | None) -> None:
    found: list[SceneSetup] = []
    if not ctx.rec.run("metric.scene", lambda: found.append(_scene_for(ctx, metric.name)), example=example):
        return
    setup = found[0]
    view = _initial_view(setup)
    rows: list[dict[str, Any]] = []

    def compute() -> None:
        out = metric.compute(view, setup, 0.0)
        require(isinstance(out, dict) and out, f"compute returned {out!r}; expected a non-empty dict of numbers")
        bad = {k: v for k, v in out.items() if not (isinstance(k, str) and isinstance(v, int | float) and not isinstance(v, bool))}
        require(not bad, f"compute returned entries that are not numbers by name: {bad}")
        # NaN says "not defined at this time" (e.g. a rate at t = 0); infinities are errors
        infinite = [k for k, v in out.items() if math.isinf(v)]
        require(not infinite, f"compute returned infinite values for {infinite} on the initial state")
        require(any(math.isfinite(v) for v in out.values()), "compute returned no finite value on the initial state")
        again = metric.compute(view, setup, 0.0)
        same = all(a == b or (math.isnan(a) and math.isnan(b)) for a, b in zip(out.values(), again.values(), strict=True))
        require(list(again) == list(out) and same, "compute gives different numbers for the same state")
        rows.extend([{"t": 0.0, **out}, {"t": 0.0, **out}])

    if not ctx.rec.run("metric.compute", compute, example=example):
        return

    def summarise() -> None:
        out = metric.summarise(rows, setup)
        require(isinstance(out, dict), f"summarise returned {type(out).__name__}; expected a dict")
        bad = {k: v for k, v in out.items() if not (isinstance(k, str) and isinstance(v, int | float))}
        require(not bad, f"summarise returned entries that are not numbers by name: {bad}")

    ctx.rec.run("metric.summarise", summarise, example=example)


def _scene_for(ctx: Context, name: str) -> SceneSetup:
    reg = ctx.reg()
    for entry in reg.entries("scene"):
        setup = reg.create("scene", entry.name).build()
        if name in setup.default_metrics:
            return setup
    return reg.create("scene", FALLBACK_SCENE).build()


def _initial_view(s: SceneSetup) -> StateView:
    return StateView(t=0.0, x=s.x.copy(), v=s.v.copy(), rho=s.rho.copy(), m=s.m.copy(), p=np.zeros(s.n))
