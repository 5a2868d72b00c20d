"""The fused pre-pass of moment corrections (sphkit.numerics.chain.make_moment_pass) gives the
generic chain's correction data and velocity gradient to round-off, and is chosen only
when every kernel correction of the scheme promises the moment form."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sphkit.engine.assembly import SchemeParts, assemble
from sphkit.numerics.chain import MomentCorrection
from sphkit.contract.components import KernelCorrection
from sphkit.engine.stages import gradient_stage
from sphkit.testing import RateProbe
from sphkit.testing.strategies import clouds

CHAINS = [["kernel_renormalisation"], ["kernel_renormalisation", "gradient_correction"]]
#: (kernel, chain) pairs the fused pass is checked with, each in 1, 2 and 3 dimensions: both
#: chains with the cubic spline, the full chain with a kernel of another support (Wendland
#: C2, 2h) and with the Gaussian (3h, never exactly zero inside). The pass sees the kernel
#: only through its value and gradient, so not every kernel meets every chain (each pair
#: of them is a pipeline to compile).
COMBINATIONS = [("cubic_spline", CHAINS[0]), ("cubic_spline", CHAINS[1]), ("wendland_c2", CHAINS[1]), ("gaussian", CHAINS[1])]


def _parts(registry, corrections, kernel="cubic_spline"):
    return SchemeParts(
        registry.create("kernel", kernel),
        registry.create("eos", "tait", {"c0": 10.0}),
        registry.create("formulation", "stress_divergence"),
        registry.create("viscosity", "newtonian", {"mu": 1.0}),
        [registry.create("correction", c) for c in corrections],
    )


@settings(max_examples=25)
@given(cloud=clouds(), combination=st.sampled_from(COMBINATIONS))
def test_fused_pass_reproduces_the_generic_chain(registry, cloud, combination):
    kernel, chain = combination
    rng = np.random.default_rng(cloud.x.shape[0])
    v = rng.normal(size=cloud.x.shape)
    probe = RateProbe(_parts(registry, chain, kernel), cloud.x, v, cloud.rho, cloud.m, cloud.h, rho0=1000.0)
    pipeline = probe.pipeline
    assert pipeline.stages[1].name == "kernel corrections + velocity gradient"
    assert all(s.name != "velocity gradient" for s in pipeline.stages)
    fused_kd = probe.kd.copy()
    fused_gradv = probe.field("gradv").copy()
    nl = probe.neighbours
    kd = pipeline.chain.allocate(len(probe.P))
    buffers = probe.buffers
    buffers.kd = kd
    with probe.threads():  # the version of the generic loops the probe's size calls for
        generic_fallbacks = pipeline.chain.run_prepasses(probe.P, nl.offsets, nl.indices, kd, probe.h)
        gradient_stage(pipeline.context, (), ()).run(buffers)
    generic_gradv = probe.field("gradv")
    # round-off: the sums are the same, taken in another order
    scale_kd = np.abs(kd).max(axis=0) + 1e-300
    np.testing.assert_allclose(fused_kd / scale_kd, kd / scale_kd, rtol=0, atol=1e-11)
    scale_g = np.abs(generic_gradv).max() + 1e-300
    np.testing.assert_allclose(fused_gradv / scale_g, generic_gradv / scale_g, rtol=0, atol=1e-11)
    # a matrix at the fallback threshold may fall on either side of it
    assert np.abs(generic_fallbacks - probe.fallbacks).sum() <= 2


def test_a_correction_without_the_promise_keeps_the_generic_passes(registry):
    builtin = registry.create("correction", "kernel_renormalisation")
    assert isinstance(builtin, MomentCorrection)

    class Plain(KernelCorrection):
        name = "plain_renormalisation"
        description = "kernel renormalisation without the moment promise"
        reference = "-"
        consistency_order = 0

        def data_width(self, dim):
            return builtin.data_width(dim)

        def compile(self, dim, offset):
            return builtin.compile(dim, offset)

    parts = SchemeParts(
        registry.create("kernel", "cubic_spline"),
        registry.create("eos", "tait", {"c0": 10.0}),
        registry.create("formulation", "stress_divergence"),
        registry.create("viscosity", "newtonian", {"mu": 1.0}),
        [Plain()],
    )
    pipeline = assemble(parts, 2, 1000.0)
    names = [s.name for s in pipeline.stages]
    assert "kernel corrections" in names and "velocity gradient" in names
    assert pipeline.chain.from_moments is None


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_fused_and_generic_rates_agree_on_a_lattice_block(registry, dim):
    n_side = {1: 40, 2: 14, 3: 7}[dim]
    axes = [np.arange(n_side) * 0.1] * dim
    x = np.stack([a.ravel() for a in np.meshgrid(*axes, indexing="ij")], axis=1)
    x += np.random.default_rng(dim).normal(scale=0.01, size=x.shape)
    v = np.sin(3.0 * x) + x[:, ::-1] ** 2
    rho = np.full(len(x), 1000.0)
    m = rho * 0.1**dim
    parts = _parts(registry, CHAINS[1])
    probe = RateProbe(parts, x, v, rho, m, 0.13, rho0=1000.0)
    nl = probe.neighbours
    kd = probe.pipeline.chain.allocate(len(x))
    with probe.threads():
        probe.pipeline.chain.run_prepasses(probe.P, nl.offsets, nl.indices, kd, probe.h)
    np.testing.assert_allclose(probe.kd, kd, rtol=1e-10, atol=1e-12 * np.abs(kd).max())
