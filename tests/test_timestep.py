"""Time-step control: PySPH's criterion (pair signal speed, start-up ramp) against a
direct computation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sphkit.contract.errors import ConfigError
from sphkit.numerics.neighbours import build_neighbours
from sphkit.contract.registry import build_registry
from sphkit.run.case import build_simulation
from sphkit.numerics.state import Layout
from sphkit.study import load_study_text
from sphkit.numerics.timestep import TimestepControl


def _state(n=300, seed=3):
    rng = np.random.default_rng(seed)
    layout = Layout.standard(2)
    layout.freeze()
    P = layout.allocate(n)
    P[:, layout["x"].slice] = rng.uniform(0.0, 1.0, size=(n, 2))
    P[:, layout["v"].slice] = rng.normal(scale=5.0, size=(n, 2))
    P[:, layout.offset("c")] = 20.0
    R = np.zeros((n, layout.n_evolved))
    R[:, layout["v"].slice] = rng.normal(scale=100.0, size=(n, 2))
    return layout, P, R


def test_pysph_criterion_matches_a_direct_computation():
    layout, P, R = _state()
    h, c0, support = 0.05, 30.0, 2.0
    nl = build_neighbours(P[:, :2].copy(), support * h * 1.1)
    control = TimestepControl("adaptive", cfl=0.3, force_factor=0.3, signal="pysph", c0=c0, support=support)
    assert control.uses_pairs
    dt, name = control.compute(P, R, layout, h, None, (nl.offsets, nl.indices))
    x, v = P[:, :2], P[:, 2:4]
    dx = x[:, None, :] - x[None, :, :]
    r2 = (dx**2).sum(-1)
    vr = ((v[:, None, :] - v[None, :, :]) * dx).sum(-1)
    inside = (r2 > 1e-12) & (r2 < (support * h) ** 2)
    signal = (np.abs(h * vr[inside] / r2[inside]) + c0).max()
    amax = np.sqrt((R[:, 2:4] ** 2).sum(-1)).max()
    expected = 0.3 * min(h / signal, math.sqrt(h / amax))
    assert dt == pytest.approx(expected, rel=1e-12)
    assert name in ("acoustic", "force")


def test_ramp_shortens_the_first_steps_as_pysph_does():
    layout, P, R = _state()
    plain = TimestepControl("adaptive", cfl=0.3)
    ramped = TimestepControl("adaptive", cfl=0.3, ramp_steps=50)
    dt, _ = plain.compute(P, R, layout, 0.05, None)
    for k in (0, 10, 49, 50, 200):
        dk, name = ramped.compute(P, R, layout, 0.05, None, step=k)
        fac = 0.5 * (math.sin(math.pi * (-0.5 + (k + 1) / 50.0)) + 1.0) if k < 50 else 1.0
        assert dk == pytest.approx(dt * fac, rel=1e-14)
        assert name.endswith("(ramp)") == (k < 50)


def test_pysph_criterion_without_pairs_is_an_error():
    layout, P, R = _state(20)
    with pytest.raises(ValueError, match="neighbour list"):
        TimestepControl("adaptive", signal="pysph", c0=10.0).compute(P, R, layout, 0.05, None)


def _case_simulation(timestep: str):
    text = f"""
study: ts
scene: {{name: elliptical_drop, layout: {{kind: lattice, dx: 0.1}}}}
scheme:
  kernel: wendland_c2
  h_factor: 1.3
  eos: {{name: tait, B: 2.85714e+8, gamma: 7}}
  formulation: symmetric
  viscosity: {{name: monaghan_artificial, alpha: 0.1}}
  corrections: [xsph]
  integrator: predictor_corrector
  timestep: {timestep}
run: {{t_end: 2.0e-5}}
"""
    registry = build_registry()
    case = next(iter(load_study_text(text, registry).cases()))
    return build_simulation(case, registry)


def test_a_study_selects_pysph_criterion_with_its_eos_sound_speed_and_kernel_support():
    sim = _case_simulation("{cfl: 0.3, force_factor: 0.3, signal: pysph, ramp_steps: 50}")
    control = sim.timestep
    assert (control.signal, control.ramp_steps) == ("pysph", 50)
    assert control.c0 == pytest.approx(math.sqrt(7 * 2.85714e8 / 1000.0), rel=1e-12)
    assert control.support == 2.0  # Wendland C2
    ramped = sim.run(2.0e-5, [2.0e-5]).steps
    plain = _case_simulation("{cfl: 0.3, force_factor: 0.3, signal: pysph}").run(2.0e-5, [2.0e-5]).steps
    assert ramped > plain  # the ramp shortens the first steps


def test_an_unknown_signal_is_refused_naming_the_choices():
    with pytest.raises(ConfigError) as err:
        _case_simulation("{signal: fastest}")
    assert "timestep.signal" in str(err.value) and "pysph" in str(err.value)
