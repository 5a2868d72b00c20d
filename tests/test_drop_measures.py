"""The drop's Lagrangian-map measure and the particle-noise diagnostic: what each recovers
exactly, what each is blind to, and the noise watch of the run loop."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import sphkit
from sphkit.contract.scene import SceneSetup, StateView
from sphkit.engine.simulation import Watchdog, noise_watch
from sphkit_builtins.metrics import affine_map, smoothed_velocity


def _lattice_disk(dx: float) -> np.ndarray:
    ax = np.arange(-1.0, 1.0 + 1e-9, dx)
    X, Y = np.meshgrid(ax, ax, indexing="ij")
    x = np.column_stack((X.ravel(), Y.ravel()))
    return x[np.hypot(x[:, 0], x[:, 1]) <= 1.0 + 1e-10]


def _setup(x0: np.ndarray, spacing: float, a_exact: float = 1.0, periods=(0.0, 0.0, 0.0)) -> SceneSetup:
    n = len(x0)
    return SceneSetup(
        dim=2, x=x0, v=np.zeros((n, 2)), rho=np.full(n, 1000.0), m=np.full(n, 1000.0 * spacing**2), spacing=spacing,
        rho0=1000.0, periods=periods, reference=lambda t: {"a_exact": a_exact if t > 0 else 1.0, "b_exact": 1.0 / a_exact if t > 0 else 1.0},
    )


def _view(x: np.ndarray, v: np.ndarray, rho: np.ndarray, initial: StateView | None = None, t: float = 1e-3) -> StateView:
    n = len(x)
    return StateView(t, x, v, rho, np.full(n, 1000.0 * 0.05**2), np.zeros(n), initial=initial)


def _metric(name: str, **params):
    return sphkit.build_registry().create("metric", name, params)


@settings(max_examples=30, deadline=None)
@given(
    a=st.floats(0.5, 2.0),
    shear=st.floats(-0.5, 0.5),
    angle=st.floats(-math.pi, math.pi),
    shift=st.tuples(st.floats(-2, 2), st.floats(-2, 2)),
)
def test_the_map_of_an_affine_motion_is_recovered_exactly(a, shear, angle, shift):
    """Any affine motion of the cloud: A and c to round-off, no non-affine displacement,
    and the semi-axes are R times A's singular values, whatever the rotation."""
    x0 = _lattice_disk(0.1)
    c, s = math.cos(angle), math.sin(angle)
    A = np.array([[c, -s], [s, c]]) @ np.array([[a, shear], [0.0, 1.0 / a]])
    x = x0 @ A.T + np.array(shift)
    A_fit, c_fit, rest = affine_map(x0, x)
    assert np.allclose(A_fit, A, atol=1e-10) and np.allclose(c_fit, shift, atol=1e-10)
    assert np.abs(rest).max() < 1e-9
    setup = _setup(x0, 0.1, a_exact=a)
    init = _view(x0, np.zeros_like(x0), np.full(len(x0), 1000.0), t=0.0)
    out = _metric("lagrangian_map").compute(_view(x, np.zeros_like(x), np.full(len(x), 1000.0), init), setup, 1e-3)
    sig = np.linalg.svd(A, compute_uv=False)
    assert sorted([out["a_map"], out["b_map"]]) == pytest.approx(sorted(sig), rel=1e-9)
    assert out["map_det"] == pytest.approx(1.0, abs=1e-9)  # det of a rotation times an area-preserving strain
    assert out["ab_error_map"] == pytest.approx(0.0, abs=1e-9)
    assert out["nonaffine_rms"] < 1e-7


def test_the_map_is_not_set_by_a_stray_tip_particle_and_the_volume_floor_is_separated():
    """A tip particle lagging by half a spacing moves the extents' ab by a quarter of a per
    cent and the map by less than 1e-5; a uniform compression shows in ab_error_map and in
    volume_change, and not in the map error beyond it."""
    dx = 0.05
    x0 = _lattice_disk(dx)
    setup = _setup(x0, dx)
    init = _view(x0, np.zeros_like(x0), np.full(len(x0), 1000.0), t=0.0)
    x = x0.copy()
    tip = int(np.argmax(x0[:, 0]))
    x[tip, 0] -= 0.5 * dx
    out = _metric("lagrangian_map").compute(_view(x, np.zeros_like(x), np.full(len(x), 1000.0), init), setup, 1e-3)
    extents = _metric("semi_axes").compute(_view(x, np.zeros_like(x), np.full(len(x), 1000.0), init), setup, 1e-3)
    assert abs(extents["ab_error_extent"]) > 5e-3
    assert abs(out["ab_error_map"]) < 1e-4 and out["nonaffine_rms"] > 0.005
    # the whole drop compressed by 0.2 % in area, its density up by as much
    k = math.sqrt(1.0 - 2e-3)
    rho = np.full(len(x0), 1000.0 / (1.0 - 2e-3))
    out = _metric("lagrangian_map").compute(_view(k * x0, np.zeros_like(x0), rho, init), setup, 1e-3)
    assert out["ab_error_map"] == pytest.approx(-2e-3, rel=1e-9)
    assert out["volume_change"] == pytest.approx(-2e-3, rel=1e-9)
    assert out["ab_error_map_net"] == pytest.approx(0.0, abs=1e-12)
    assert out["aspect_error_map"] == pytest.approx(0.0, abs=1e-12)


def test_window_measures_are_the_max_and_rms_over_the_series():
    rows = [{"t": 0.0, "ab_error_map": 0.0}, {"t": 1.0, "ab_error_map": -0.03}, {"t": 2.0, "ab_error_map": 0.04}]
    out = _metric("lagrangian_map").summarise(rows, _setup(_lattice_disk(0.2), 0.2))
    assert out["ab_error_map_max"] == pytest.approx(0.04)
    assert out["ab_error_map_rms"] == pytest.approx(math.sqrt((0.03**2 + 0.04**2) / 2))


@pytest.mark.parametrize("periodic", [False, True])
def test_the_smoothed_velocity_reproduces_linear_fields_and_leaves_particle_noise(periodic):
    """The local linear fit is exact for an affine velocity field, at the free surface too (a
    Shepard average is not); alternating rows (a 2 dx wave) are left nearly whole as noise."""
    dx = 0.05 if not periodic else 0.025
    if periodic:
        ax = (np.arange(40) + 0.5) * dx
        X, Y = np.meshgrid(ax, ax, indexing="ij")
        x = np.column_stack((X.ravel(), Y.ravel()))
        periods = (1.0, 1.0)
        smooth = np.column_stack((np.sin(2 * np.pi * x[:, 0]), np.cos(2 * np.pi * x[:, 1])))
    else:
        x = _lattice_disk(dx)
        periods = ()
        smooth = x @ np.array([[-100.0, 3.0], [1.0, 100.0]]).T + np.array([2.0, -1.0])
    fit = smoothed_velocity(x, smooth, 3.0 * dx, periods)
    tol = 1e-10 if not periodic else 0.01  # a sine is linear only to O((k r)^2) over the fit
    assert np.abs(fit - smooth).max() < tol * np.abs(smooth).max()
    if periodic:  # the box shifted by half a period gives every particle the same fit: the edges wrap
        shifted = np.mod(x + 0.5, 1.0)
        assert np.allclose(smoothed_velocity(shifted, smooth, 3.0 * dx, periods), fit, atol=1e-12)
        assert not np.allclose(smoothed_velocity(shifted, smooth, 3.0 * dx), fit, atol=1e-4)
    rows = np.rint(x[:, 1] / dx - 0.5 * periodic).astype(int)
    wave = 0.01 * np.column_stack(((-1.0) ** rows, np.zeros(len(x))))
    # (the fit is linear in the field, so what it leaves of smooth + wave is its residual of each)
    left = wave - smoothed_velocity(x, wave, 3.0 * dx, periods)
    inner = np.hypot(*(x - x.mean(axis=0)).T) < 0.7 if not periodic else np.ones(len(x), bool)
    assert np.sum(left[inner] ** 2) / np.sum(wave[inner] ** 2) == pytest.approx(1.0, abs=0.35)


def test_the_noise_fraction_counts_particle_scale_energy_only():
    dx = 0.05
    x = _lattice_disk(dx)
    setup = _setup(x, dx)
    v = np.column_stack((-100.0 * x[:, 0], 100.0 * x[:, 1]))
    metric = _metric("particle_noise")
    clean = metric.compute(_view(x, v, np.full(len(x), 1000.0)), setup, 1e-3)
    assert clean["noise_fraction"] < 1e-25
    rng = np.random.default_rng(4)
    noisy = v + rng.normal(scale=1.0, size=v.shape)
    out = metric.compute(_view(x, noisy, np.full(len(x), 1000.0)), setup, 1e-3)
    injected = np.sum((noisy - v) ** 2) / np.sum(noisy**2)
    # the fit takes up about (dim + 1) / (neighbours) of white noise and no more
    assert 0.5 * injected < out["noise_fraction"] < injected


def _series(values, t_end=8.0):
    return [{"t": t_end * k / (len(values) - 1), "noise_fraction": v} for k, v in enumerate(values)]


def test_the_noise_watch_passes_a_linear_or_quadratic_rise_and_flags_an_exponential_one():
    t = np.linspace(0.0, 8.0, 41)
    dog = Watchdog()
    assert noise_watch(_series(1e-6 * t), 8.0, dog)["noise_flagged"] == 0.0
    assert noise_watch(_series(1e-6 * t**2), 8.0, dog)["noise_growth"] == pytest.approx(4.0, rel=1e-9)
    assert noise_watch(_series(1e-6 * t**2), 8.0, dog)["noise_flagged"] == 0.0
    out = noise_watch(_series(1e-6 * (1.0 + t) * np.exp(np.maximum(t - 4.0, 0.0))), 8.0, dog)
    assert out["noise_flagged"] == 1.0
    # exp(t - 4) (1 + t) grows by more than 4 within 2 s first at t = 5.2 s (e^1.2 ... the interpolation of the rows)
    assert 4.8 <= out["noise_onset"] <= 5.6
    assert noise_watch(_series(1e-6 * t), 8.0, Watchdog(noise_growth=None)) == {}
    assert noise_watch(_series(1e-6 * t)[:15], 8.0, dog) == {}  # not yet two windows of series
