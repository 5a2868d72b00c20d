"""Consistency conditions of the kernel corrections (paper eqs. 11-14) and XSPH (eq. 10)
on random particle clouds, including their edges (free surfaces) and sparse regions."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from sphkit.engine.assembly import SchemeParts
from sphkit.testing import RateProbe
from sphkit.testing.strategies import clouds


def parts(registry, corrections, formulation="symmetric", viscosity="none", kernel="cubic_spline"):
    return SchemeParts(
        registry.create("kernel", kernel),
        registry.create("eos", "tait", {"c0": 10.0}),
        registry.create("formulation", formulation),
        registry.create("viscosity", viscosity),
        [registry.create("correction", c) for c in corrections],
    )


def probe_for(registry, cloud, corrections, v=None, **kw):
    if v is None:
        v = np.zeros_like(cloud.x)
    return RateProbe(parts(registry, corrections, **kw), cloud.x, v, cloud.rho, cloud.m, cloud.h, rho0=1000.0)


def sums_by_row(i, values, n):
    out = np.zeros((n,) + values.shape[1:])
    np.add.at(out, i, values)
    return out


@given(cloud=clouds(), kernel=st.sampled_from(["cubic_spline", "wendland_c2", "quintic_spline"]))
def test_kernel_renormalisation_reproduces_constants(registry, cloud, kernel):
    probe = probe_for(registry, cloud, ["kernel_renormalisation"], kernel=kernel)
    i, j, w, g = probe.pairs()
    vol = cloud.m[j] / cloud.rho[j]
    s0 = sums_by_row(i, vol * w, cloud.n)
    s1 = sums_by_row(i, vol[:, None] * g[:, : cloud.dim], cloud.n)
    np.testing.assert_allclose(s0, 1.0, rtol=0, atol=1e-12)
    # gradient sums vanish relative to the size of the individual terms
    scale = sums_by_row(i, np.abs(vol[:, None] * g[:, : cloud.dim]), cloud.n).max()
    assert np.abs(s1).max() <= 1e-12 * scale


@given(cloud=clouds())
def test_gradient_correction_reproduces_linear_fields(registry, cloud):
    probe = probe_for(registry, cloud, ["kernel_renormalisation", "gradient_correction"])
    i, j, w, g = probe.pairs()
    d = cloud.dim
    vol = cloud.m[j] / cloud.rho[j]
    dr = cloud.x[j] - cloud.x[i]
    moment = sums_by_row(i, vol[:, None, None] * g[:, :d, None] * dr[:, None, :], cloud.n)
    ok = probe.fallbacks == 0
    err = np.abs(moment[ok] - np.eye(d)).max(axis=(1, 2)) if ok.any() else np.zeros(0)
    # round-off grows with the conditioning of the (accepted) correction matrix, bounded by min_rcond
    assert err.max(initial=0.0) <= 1e-9
    # fallback particles keep the renormalised gradient: still sum to zero, never NaN
    assert np.all(np.isfinite(g))
    # a random linear field: its gradient is exact at every corrected particle
    rng = np.random.default_rng(cloud.n)
    A = rng.normal(size=(d, d))
    b = rng.normal(size=d)
    u = cloud.x @ A.T + b
    grad = sums_by_row(i, vol[:, None, None] * (u[j] - u[i])[:, :, None] * g[:, None, :d], cloud.n)
    assert np.abs(grad[ok] - A).max(initial=0.0) <= 1e-8 * (1 + np.abs(A).max())


def test_gradient_correction_falls_back_for_isolated_particles(registry):
    # a dense cluster plus two far-away particles that see only themselves
    rng = np.random.default_rng(3)
    x = np.vstack([rng.random((60, 2)) * 0.3, [[5.0, 5.0], [9.0, 1.0]]])
    from sphkit.testing.strategies import Cloud

    cloud = Cloud(x, np.full(62, 1.0), np.full(62, 1000.0), 0.06, "custom")
    probe = probe_for(registry, cloud, ["kernel_renormalisation", "gradient_correction"])
    assert probe.fallbacks[-2:].tolist() == [1, 1]
    assert np.all(np.isfinite(probe.kd))
    assert np.all(np.isfinite(probe.R))


@given(cloud=clouds(dims=(2, 3)))
def test_velocity_gradient_and_divergence_exact_for_linear_fields(registry, cloud):
    d = cloud.dim
    rng = np.random.default_rng(7)
    A = rng.normal(size=(d, d))
    v = cloud.x @ A.T + rng.normal(size=d)
    probe = probe_for(
        registry, cloud, ["kernel_renormalisation", "gradient_correction"], v=v, formulation="stress_divergence"
    )
    ok = probe.fallbacks == 0
    gradv = probe.field("gradv").reshape(-1, d, d)
    assert np.abs(gradv[ok] - A).max(initial=0.0) <= 1e-8 * (1 + np.abs(A).max())
    drho = probe.rate("rho")
    np.testing.assert_allclose(drho[ok], -cloud.rho[ok] * np.trace(A), rtol=1e-8, atol=1e-8 * cloud.rho.max())


@given(cloud=clouds(dims=(2, 3), kinds=("jittered", "uniform"), rho_noise=0.0), seed=st.integers(0, 1000))
def test_xsph_smooths_velocity_and_keeps_momentum(registry, cloud, seed):
    """XSPH pulls each velocity towards its neighbours' (the paper's printed sign would push it away)."""
    from sphkit.testing.strategies import Cloud

    cloud = Cloud(cloud.x, np.full(cloud.n, cloud.m.mean()), cloud.rho, cloud.h, cloud.kind)
    v = np.random.default_rng(seed).normal(size=cloud.x.shape)
    probe = probe_for(registry, cloud, ["xsph"], v=v)
    vstar = probe.field("vstar")
    i, j, w, _ = probe.pairs()
    weights = cloud.m[j] * w / (0.5 * (cloud.rho[i] + cloud.rho[j]))
    towards = sums_by_row(i, weights[:, None] * (v[j] - v[i]), cloud.n)
    np.testing.assert_allclose(vstar - v, 0.5 * towards, rtol=1e-10, atol=1e-12)
    # symmetric weights: the correction is momentum-free ...
    np.testing.assert_allclose(cloud.m @ vstar, cloud.m @ v, rtol=0, atol=1e-9 * np.abs(cloud.m @ np.abs(v)).max())
    # ... and a contraction: the velocity variance does not grow, while the printed sign makes it grow
    var = lambda u: np.sum((u - u.mean(0)) ** 2)  # noqa: E731
    assert var(vstar) <= var(v) * (1 + 1e-12)
    assert var(v - 0.5 * towards) >= var(v)


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_uncorrected_chain_is_the_plain_kernel(registry, dim):
    rng = np.random.default_rng(dim)
    x = rng.random((40, dim))
    from sphkit.numerics.kernel_eval import CompiledKernel
    from sphkit.testing.strategies import Cloud

    cloud = Cloud(x, np.full(40, 1.0), np.full(40, 1000.0), 0.3, "custom")
    probe = probe_for(registry, cloud, [])
    i, j, w, g = probe.pairs()
    k = CompiledKernel.build(registry.create("kernel", "cubic_spline"), dim)
    r = np.linalg.norm(x[i] - x[j], axis=1)
    np.testing.assert_allclose(w, k.values(r, 0.3), rtol=1e-14)
    np.testing.assert_allclose(g[:, :dim], k.gradients(x[i] - x[j], 0.3), rtol=1e-13, atol=1e-14)
