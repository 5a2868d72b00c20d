"""The periodic box: the Taylor–Green scene and metric, and conservation of momentum.

(Neighbour search across the box faces against brute force on the periodic images is in
``test_neighbours.py``.)
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sphkit.run.case import build_simulation
from sphkit.contract.scene import StateView
from sphkit.study import load_study_text
from sphkit_builtins.periodic import TaylorGreen, TaylorGreenMetric, taylor_green_velocity

BOX_STUDY = """
study: periodic_box
scene: {{name: taylor_green, n: 16, perturbation: 0.3, seed: 3}}
scheme:
  kernel: cubic_spline
  h_factor: 1.3
  eos: {{name: linear, c0: 10.0, background_pressure: 1.0}}
  formulation: symmetric
  viscosity: {{name: monaghan_artificial, alpha: 0.1}}
  corrections: [xsph]
  integrator: predictor_corrector
  timestep: {{mode: fixed, dt: {dt}}}
variants:
  standard: {{}}
  corrected:
    formulation: stress_divergence
    viscosity: {{name: newtonian, mu: 0.01}}
    corrections: [kernel_renormalisation]
  standard_corrected_antisymmetric:
    formulation: {{name: symmetric, corrected_pairing: antisymmetric}}
    corrections: [kernel_renormalisation, gradient_correction]
run: {{t_end: {t_end}}}
"""


def _case(registry, variant: str, t_end: float, dt: float):
    study = load_study_text(BOX_STUDY.format(t_end=t_end, dt=dt), registry)
    return next(c for c in study.cases() if c.variant == variant)


@pytest.mark.parametrize("variant", ["standard", "corrected", "standard_corrected_antisymmetric"])
def test_momentum_is_conserved_in_a_periodic_box(registry, variant):
    """On a perturbed lattice, with pairs across every face of the box, the pair forces
    cancel: the total momentum stays what it was to round-off over 40 steps (the forms
    that conserve it: symmetric, stress divergence with renormalised kernels,
    antisymmetrised corrected gradients)."""
    sim = build_simulation(_case(registry, variant, 0.02, 5.0e-4), registry)
    outcome = sim.run(0.02, [0.01, 0.02])
    assert outcome.status == "completed", outcome.reason
    assert outcome.steps == 40
    first, last = outcome.snapshots[0][1], outcome.snapshots[-1][1]
    scale = float(np.sum(first.m * np.linalg.norm(first.v, axis=1)))  # sum m |v|
    p0, p1 = first.m @ first.v, last.m @ last.v
    assert np.all(np.abs(p1 - p0) < 1e-13 * scale), (p0, p1, scale)
    # the particles did move across the faces (and the velocities changed)
    assert np.any(last.x < 0.0) or np.any(last.x > 1.0)
    assert float(np.max(np.abs(last.v - first.v))) > 1e-3


def test_the_taylor_green_scene_starts_from_the_exact_vortex():
    setup = TaylorGreen(n=20, U=2.0, length=2.0, Re=50.0, rho0=3.0).build()
    assert setup.n == 400 and setup.periods == (2.0, 2.0, 0.0) and setup.bounds is None
    x = setup.x
    assert x.min() > 0.0 and x.max() < 2.0
    np.testing.assert_allclose(setup.v, taylor_green_velocity(x, 2.0, 2.0))
    # gauge pressure: the vortex's -(rho0 U^2 / 4)(cos 2kx + cos 2ky); the EOS adds its background
    k = math.pi
    expected = -0.25 * 3.0 * 4.0 * (np.cos(2 * k * x[:, 0]) + np.cos(2 * k * x[:, 1]))
    np.testing.assert_allclose(setup.p_init, expected)
    ref = setup.reference(0.5)
    nu = 2.0 * 2.0 / 50.0
    assert ref["decay_rate_exact"] == pytest.approx(8 * math.pi**2 * nu / 4.0)
    # the perturbed lattice stays in the box
    moved = TaylorGreen(n=20, perturbation=0.4, seed=1).build().x
    assert moved.min() >= 0.0 and moved.max() < 1.0 and not np.allclose(moved, TaylorGreen(n=20).build().x)


def test_the_metric_is_exact_on_the_exact_solution():
    setup = TaylorGreen(n=24, Re=100.0).build()
    metric = TaylorGreenMetric()
    m = setup.m
    init = StateView(0.0, setup.x, setup.v, setup.rho, m, np.zeros(setup.n))
    t = 0.7
    decay = math.exp(-setup.reference(t)["decay_rate_exact"] * t)
    x = setup.x + 0.013  # the particles have moved: the metric evaluates the field where they are
    view = StateView(t, x, taylor_green_velocity(x, 1.0, 1.0) * decay, setup.rho, m, np.zeros(setup.n), initial=init)
    out = metric.compute(view, setup, t)
    assert out["l1_error"] == pytest.approx(0.0, abs=1e-14)
    assert out["amplitude"] == pytest.approx(decay, rel=1e-12) and out["amplitude_exact"] == pytest.approx(decay)
    assert out["ke_ratio"] == pytest.approx(decay**2, rel=2e-3)  # the moved sampling of |v|^2
    assert out["v_max"] == pytest.approx(out["v_max_exact"], rel=2e-2)
    at0 = metric.compute(init, setup, 0.0)
    assert at0["l1_error"] == 0.0 and at0["v_max_error"] == 0.0 and at0["amplitude"] == 1.0
    # noise orthogonal to the mode raises the kinetic energy, not the mode's amplitude
    rng = np.random.default_rng(2)
    noisy = StateView(t, x, view.v + 0.05 * decay * rng.normal(size=x.shape), setup.rho, m, np.zeros(setup.n), initial=init)
    out = metric.compute(noisy, setup, t)
    assert out["amplitude"] == pytest.approx(decay, rel=2e-2) and out["ke_ratio"] > 1.002 * decay**2
    assert out["l1_error"] > 0.03


def _synthetic_series(setup, rate: float, loss: float, tau: float = 0.05) -> list[dict[str, float]]:
    """Rows of a decay at ``rate`` after a transient of time scale ``tau`` that loses ``loss``
    of the amplitude: ``A(t) = (1 - loss (1 - exp(-t/tau))) exp(-rate t)``."""
    rows = []
    for t in np.arange(0.0, 2.0 + 1e-9, 0.02):
        a = (1.0 - loss * (1.0 - math.exp(-t / tau))) * math.exp(-rate * t)
        rows.append({"t": float(t), "amplitude": a, "ke_ratio": a * a, "l1_error": loss * (1.0 - math.exp(-t / tau))})
    return rows


def test_the_decay_rate_is_fitted_after_the_transient():
    """A synthetic decay at 1.03 times the exact rate after a transient that loses 20 % of
    the amplitude: the fit after t = 0.5 L/U gives the rate error (+3 %) and the loss (20 %)
    apart; a rate averaged since t = 0 would be 14 % off."""
    setup = TaylorGreen(n=16).build()
    b = setup.reference(0.0)["decay_rate_exact"]
    series = _synthetic_series(setup, 1.03 * b, 0.2)
    out = TaylorGreenMetric().summarise(series, setup)
    assert out["decay_rate_mode_error"] == pytest.approx(0.03, abs=1e-5)
    assert out["decay_rate_ke_error"] == pytest.approx(0.03, abs=1e-5)
    assert out["transient_loss_mode"] == pytest.approx(0.2, abs=1e-5)
    assert out["transient_loss_ke"] == pytest.approx(0.2, abs=1e-5)
    assert out["l1_error_max"] == pytest.approx(0.2, abs=1e-5) and out["fit_points"] == 76
    since_zero = -math.log(series[-1]["amplitude"]) / series[-1]["t"] / b - 1.0
    assert since_zero > 0.1
    # a window that starts inside the transient mixes the loss into the rate
    early = TaylorGreenMetric(fit_start=0.0, fit_end=0.3).summarise(series, setup)
    assert early["decay_rate_mode_error"] > 0.5
    # too few rows in the window: no rate, said so
    short = TaylorGreenMetric(fit_start=1.99).summarise(series, setup)
    assert short["fit_points"] == 1 and math.isnan(short["decay_rate_mode"])


def test_a_short_taylor_green_run_follows_the_exact_decay(registry):
    """Before the lattice distorts (t < 0.1 L/U), a 32 x 32 run stays close to the exact field."""
    text = """
study: tg_short
scene: {name: taylor_green, n: 32}
scheme:
  kernel: cubic_spline
  eos: {name: linear, c0: 10.0, background_pressure: 1.0}
  formulation: stress_divergence
  viscosity: {name: newtonian, mu: 0.01}
  corrections: [kernel_renormalisation, gradient_correction]
  integrator: predictor_corrector
run: {t_end: 0.05}
"""
    case = next(iter(load_study_text(text, registry).cases()))
    outcome = build_simulation(case, registry).run(0.05, [0.05])
    assert outcome.status == "completed", outcome.reason
    last = outcome.series[-1]
    assert last["l1_error"] < 0.02
    exact = math.exp(-8.0 * math.pi**2 * 0.01 * 0.05)
    assert last["amplitude"] == pytest.approx(exact, rel=2e-3)
