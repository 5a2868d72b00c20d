"""Conservation, signs and dissipation of the momentum/continuity forms and viscosity models."""

from __future__ import annotations

import numpy as np

from sphkit.contract.components import Fields
import pytest
from hypothesis import given
from hypothesis import strategies as st

from sphkit.engine.assembly import SchemeParts
from sphkit.testing import RateProbe
from sphkit.testing.strategies import Cloud, clouds


def make_parts(registry, formulation, viscosity="none", corrections=(), eos=("tait", {"c0": 20.0}), fparams=None, vparams=None):
    return SchemeParts(
        registry.create("kernel", "cubic_spline"),
        registry.create("eos", eos[0], eos[1]),
        registry.create("formulation", formulation, fparams or {}),
        registry.create("viscosity", viscosity, vparams or {}),
        [registry.create("correction", c) for c in corrections],
    )


def run_probe(registry, cloud, v, **kw):
    return RateProbe(make_parts(registry, **kw), cloud.x, v, cloud.rho, cloud.m, cloud.h, rho0=1000.0)


def total_force(cloud, a):
    return cloud.m @ a, cloud.m @ np.abs(a)


def torque(x, f):
    if x.shape[1] == 2:
        return float(np.sum(x[:, 0] * f[:, 1] - x[:, 1] * f[:, 0]))
    return np.sum(np.cross(x, f), axis=0)


VISCOUS_SYMMETRIC = [
    dict(formulation="symmetric", viscosity="monaghan_artificial", vparams={"alpha": 1.0, "beta": 1.0}),
    dict(formulation="symmetric", viscosity="none", corrections=("xsph",)),
    dict(
        formulation="symmetric",
        viscosity="monaghan_artificial",
        corrections=("kernel_renormalisation", "gradient_correction"),
        fparams={"corrected_pairing": "antisymmetric"},
    ),
    dict(formulation="stress_divergence", viscosity="newtonian", vparams={"mu": 5.0}, corrections=("kernel_renormalisation",)),
    dict(
        formulation="stress_divergence",
        viscosity="monaghan_artificial",
        corrections=("kernel_renormalisation", "gradient_correction"),
    ),
]


@pytest.mark.parametrize("config", VISCOUS_SYMMETRIC, ids=lambda c: f"{c['formulation']}-{c['viscosity']}-{'+'.join(c.get('corrections', ())) or 'plain'}-{c.get('fparams', {}).get('corrected_pairing', '')}")
@given(cloud=clouds(dims=(1, 2, 3)), seed=st.integers(0, 10_000))
def test_linear_momentum_is_conserved(registry, config, cloud, seed):
    v = np.random.default_rng(seed).normal(scale=3.0, size=cloud.x.shape)
    probe = run_probe(registry, cloud, v, **config)
    net, scale = total_force(cloud, probe.rate("v"))
    assert np.all(np.abs(net) <= 1e-11 * max(scale.max(), 1e-300))


@pytest.mark.parametrize(
    "config",
    [
        dict(formulation="symmetric", viscosity="monaghan_artificial", vparams={"alpha": 1.0}),
        dict(
            formulation="stress_divergence",
            viscosity="newtonian",
            vparams={"mu": 5.0},
            corrections=("kernel_renormalisation", "gradient_correction"),
        ),
    ],
    ids=["symmetric-plain", "stress_divergence-corrected"],
)
@given(cloud=clouds(dims=(2, 3), kinds=("jittered", "uniform")), seed=st.integers(0, 10_000))
def test_angular_momentum_is_conserved(registry, config, cloud, seed):
    v = np.random.default_rng(seed).normal(scale=3.0, size=cloud.x.shape)
    probe = run_probe(registry, cloud, v, **config)
    if config["formulation"] == "stress_divergence" and probe.fallbacks.any():
        return  # a fallback particle gives up first-order consistency, hence exact torque balance
    f = cloud.m[:, None] * probe.rate("v")
    t = torque(cloud.x - cloud.x.mean(0), f)
    scale = np.sum(np.linalg.norm(cloud.x - cloud.x.mean(0), axis=1) * np.linalg.norm(f, axis=1))
    assert np.all(np.abs(t) <= 1e-10 * scale)


def lattice(n_side=14, dim=2, h_factor=1.3):
    dx = 1.0 / n_side
    axes = [np.arange(n_side) * dx for _ in range(dim)]
    x = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, dim)
    return x, dx, h_factor * dx


@pytest.mark.parametrize(
    "config",
    [
        dict(formulation="symmetric"),
        dict(formulation="symmetric", corrections=("kernel_renormalisation", "gradient_correction")),
        dict(formulation="stress_divergence"),
        dict(formulation="stress_divergence", corrections=("kernel_renormalisation", "gradient_correction")),
    ],
    ids=["symmetric", "symmetric-corrected", "stress_divergence", "stress_divergence-corrected"],
)
def test_pressure_gradient_pushes_from_high_to_low_pressure(registry, config):
    """A linear pressure field gives dv/dt = -grad p / rho in the interior (signs of eqs. 8 and 15)."""
    x, dx, h = lattice(20)
    rho0, c0 = 1000.0, 20.0
    G = np.array([3.0e3, -2.0e3])
    p = G @ (x - 0.5).T
    rho = rho0 + p / c0**2  # linear EOS: p = c0^2 (rho - rho0)
    m = rho * dx * dx
    cloud = Cloud(x, m, rho, h, "lattice")
    probe = run_probe(registry, cloud, np.zeros_like(x), eos=("linear", {"c0": c0}), **config)
    # particles whose neighbours (within 2h) all have full supports themselves
    margin = 2 * 2 * h + 0.5 * dx
    interior = np.all((x > margin) & (x < 1 - dx - margin), axis=1)
    assert interior.sum() >= 16
    a = probe.rate("v")[interior]
    expected = -G / rho[interior][:, None]
    np.testing.assert_allclose(a, expected, rtol=0.03, atol=0.03 * np.abs(expected).max())


@pytest.mark.parametrize(
    "config",
    [
        dict(formulation="symmetric", viscosity="monaghan_artificial", vparams={"alpha": 1.0, "beta": 2.0}),
        dict(formulation="symmetric", viscosity="newtonian", vparams={"mu": 2.0}),
        dict(formulation="stress_divergence", viscosity="newtonian", vparams={"mu": 2.0}, corrections=("kernel_renormalisation",)),
        dict(
            formulation="stress_divergence",
            viscosity="newtonian",
            vparams={"mu": 2.0},
            corrections=("kernel_renormalisation", "gradient_correction"),
        ),
    ],
    ids=["monaghan", "newtonian-symmetric", "newtonian-stress_divergence-kr", "newtonian-stress_divergence-kr-gc"],
)
@given(cloud=clouds(dims=(2, 3), kinds=("jittered", "uniform"), rho_noise=0.0), seed=st.integers(0, 10_000))
def test_viscosity_dissipates_kinetic_energy(registry, config, cloud, seed):
    """With uniform density (no pressure forces), viscous forces never raise the kinetic energy."""
    v = np.random.default_rng(seed).normal(scale=2.0, size=cloud.x.shape)
    rho = np.full(cloud.n, 1000.0)
    cloud = Cloud(cloud.x, cloud.m, rho, cloud.h, cloud.kind)
    probe = run_probe(registry, cloud, v, **config)
    power = float(np.sum(cloud.m * np.einsum("ij,ij->i", v, probe.rate("v"))))
    scale = float(np.sum(cloud.m * np.linalg.norm(v, axis=1) * np.linalg.norm(probe.rate("v"), axis=1)))
    assert power <= 1e-12 * scale


@pytest.mark.parametrize(
    "config",
    [
        dict(formulation="symmetric", viscosity="monaghan_artificial", vparams={"alpha": 1.0}),
        dict(
            formulation="stress_divergence",
            viscosity="newtonian",
            vparams={"mu": 2.0},
            corrections=("kernel_renormalisation", "gradient_correction"),
        ),
    ],
    ids=["monaghan", "newtonian-corrected"],
)
@given(cloud=clouds(dims=(2,), kinds=("jittered", "uniform")), omega=st.floats(-5, 5), u=st.floats(-3, 3))
def test_viscosity_vanishes_for_rigid_motion(registry, config, cloud, omega, u):
    x = cloud.x
    v = np.column_stack((-omega * x[:, 1] + u, omega * x[:, 0]))
    rho = np.full(cloud.n, 1000.0)
    cloud = Cloud(x, cloud.m, rho, cloud.h, cloud.kind)
    probe = run_probe(registry, cloud, v, **config)
    # a particle whose gradient correction fell back has an inexact velocity gradient, hence a
    # spurious stress, felt by its neighbours: check the particles clear of any fallback
    i, j = probe.neighbours.to_pairs()
    tainted = np.zeros(cloud.n, dtype=bool)
    np.logical_or.at(tainted, i, probe.fallbacks[j] > 0)
    a = probe.rate("v")[~tainted]
    assert np.abs(a).max(initial=0.0) <= 1e-9 * (abs(omega) + abs(u) + 1.0) / cloud.h


def test_xsph_sets_the_advection_velocity(registry):
    x, dx, h = lattice(8)
    v = np.random.default_rng(0).normal(size=x.shape)
    cloud = Cloud(x, np.full(len(x), 1000 * dx * dx), np.full(len(x), 1000.0), h, "lattice")
    probe = run_probe(registry, cloud, v, formulation="symmetric", corrections=("xsph",))
    np.testing.assert_array_equal(probe.rate("x"), probe.field("vstar"))
    probe = run_probe(registry, cloud, v, formulation="symmetric")
    np.testing.assert_array_equal(probe.rate("x"), v)


@pytest.mark.parametrize("formulation", ["symmetric", "stress_divergence"])
def test_fusing_the_velocity_filter_changes_nothing(registry, formulation):
    """XSPH summed inside the formulation loop gives the same rates as its own pass."""
    import sphkit_builtins.formulations as forms

    cls = {"symmetric": forms.Symmetric, "stress_divergence": forms.StressDivergence}[formulation]

    class Unfused(cls):
        def fields(self, dim):  # claims to read neighbours' v*: the filter gets a pass of its own
            declared = super().fields(dim)
            return Fields(reads=(*declared.reads, "vstar"), writes=declared.writes, adds=declared.adds)

    x, dx, h = lattice(10)
    rng = np.random.default_rng(1)
    x = x + rng.uniform(-0.2 * dx, 0.2 * dx, size=x.shape)
    v = rng.normal(size=x.shape)
    rho = 1000.0 * (1 + 0.01 * rng.uniform(-1, 1, len(x)))
    cloud = Cloud(x, np.full(len(x), 1000 * dx * dx), rho, h, "jittered")
    fparams = {"continuity_velocity": "raw"} if formulation == "symmetric" else {}
    corrections = ("kernel_renormalisation", "gradient_correction", "xsph")
    fused = run_probe(registry, cloud, v, formulation=formulation, corrections=corrections, fparams=fparams)
    assert "vstar" not in fused.layout
    parts = make_parts(registry, formulation, corrections=corrections, fparams=fparams)
    parts.formulation = Unfused(parts.formulation.params)
    separate = RateProbe(parts, x, v, rho, cloud.m, h, rho0=1000.0)
    assert "vstar" in separate.layout
    np.testing.assert_allclose(fused.R, separate.R, rtol=1e-12, atol=1e-12 * np.abs(separate.R).max())


def test_a_formulation_initialises_its_own_field_and_the_outputs_carry_it(tmp_path):
    """An added evolved field gets its initial value from ``initialise`` (not zero), is
    advanced like the others (here with a zero rate: a Lagrangian label), appears in every
    view's ``fields`` and in the ParaView snapshots."""
    import sphkit_builtins.formulations as forms

    from sphkit.contract.components import FieldSpec
    from sphkit.contract.output import read_vtu
    from sphkit.contract.registry import build_registry
    from sphkit.run.case import _write_snapshots, build_simulation
    from sphkit.study import load_study_text

    class Labelled(forms.Symmetric):
        def fields(self, dim):
            declared = super().fields(dim)
            return Fields(declared.reads, declared.writes, (*declared.adds, FieldSpec("label", evolved=True)))

        def initialise(self, ctx):
            ox, ol = ctx.off("x"), ctx.off("label")

            def init(P):
                for i in range(P.shape[0]):
                    P[i, ol] = 10.0 + P[i, ox]

            return init

    registry = build_registry()
    study = load_study_text(
        "study: labelled\nscene: {name: elliptical_drop, layout: {kind: lattice, dx: 0.1}}\n"
        "scheme: {kernel: cubic_spline, eos: {name: tait, c0: 1000.0}, formulation: symmetric, integrator: euler}\n"
        "run: {t_end: 1.0e-4, output_times: [1.0e-4]}\n",
        registry,
    )
    case = next(iter(study.cases()))
    sim = build_simulation(case, registry)
    sim.parts.formulation = Labelled(sim.parts.formulation.params)
    sim = type(sim)(sim.setup, sim.parts, sim.integrator, case.scheme.h_factor, sim.timestep, sim.metrics)
    outcome = sim.run(1.0e-4, [1.0e-4])
    first, last = outcome.snapshots[0][1], outcome.snapshots[-1][1]
    np.testing.assert_array_equal(first.fields["label"], 10.0 + sim.setup.x[:, 0])
    np.testing.assert_array_equal(last.fields["label"], first.fields["label"])
    assert not np.array_equal(last.x, first.x)  # the particles moved, their labels did not
    _write_snapshots(tmp_path, outcome.snapshots, None, sim.h)
    _, data = read_vtu(tmp_path / "particles_0001.vtu")
    np.testing.assert_array_equal(data["label"], last.fields["label"])
    np.testing.assert_array_equal(data["h"], np.full(len(data["label"]), sim.h))
