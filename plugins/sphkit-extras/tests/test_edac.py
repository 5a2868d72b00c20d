"""The EDAC formulation: its pressure equation term by term, what it conserves, a tank at
rest, and that it is written against sphkit's public modules only."""

from __future__ import annotations

import ast
import math
from pathlib import Path

import numpy as np
import pytest

import sphkit
from sphkit.testing.probe import RateProbe, SchemeParts
from sphkit_extras.edac import RHO_SUM, Edac

# The modules of sphkit a plugin may import: those the plugin guide names (it lists no set
# of its own; see the README's notes), and the testing helpers.
PUBLIC_MODULES = {"sphkit", "sphkit.contract.components", "sphkit.contract.context", "sphkit.contract.jit", "sphkit.contract.scene", "sphkit.contract.integrate"}


def lattice(n: int, dx: float) -> np.ndarray:
    g = (np.arange(n) + 0.5) * dx
    X, Y = np.meshgrid(g, g, indexing="ij")
    return np.column_stack([X.ravel(), Y.ravel()])


def probe_for(
    x: np.ndarray,
    v: np.ndarray,
    dx: float,
    *,
    eos: dict | None = None,
    rho: float = 1.0,
    periodic: bool = True,
    corrections: tuple[str, ...] = (),
    dp: np.ndarray | None = None,
    **params: float,
) -> RateProbe:
    """EDAC (no viscosity) evaluated on the cloud, its evolved pressure ``p`` the EOS's plus ``dp``."""
    registry = sphkit.build_registry()
    eos = eos or {"name": "linear", "c0": 10.0}
    parts = SchemeParts(
        kernel=registry.create("kernel", "cubic_spline", {}),
        eos=registry.create("eos", eos["name"], {k: val for k, val in eos.items() if k != "name"}),
        formulation=Edac(**params),
        viscosity=registry.create("viscosity", "none", {}),
        corrections=[registry.create("correction", c, {}) for c in corrections],
    )
    n = len(x)
    length = math.sqrt(n) * dx
    probe = RateProbe(
        parts,
        x,
        v,
        np.full(n, rho),
        np.full(n, rho * dx * dx),
        1.3 * dx,
        rho0=1.0,
        periods=(length, length, 0.0) if periodic else (0.0, 0.0, 0.0),
    )
    if dp is not None:
        # RateProbe starts the evolved pressure at the EOS's; change it and evaluate again
        probe.P[:, probe.layout.offset("p")] += dp
        probe.pipeline.evaluate(probe.buffers)
    return probe


def interior(x: np.ndarray, length: float, margin: float) -> np.ndarray:
    return np.all((x > margin) & (x < length - margin), axis=1)


def test_divergence_term_on_a_linear_velocity_field():
    """dp/dt = -rho c0^2 div v for v = A x + a uniform drift (to the lattice's kernel-sum
    accuracy), the same whatever the EOS; the fluid's density is not evolved."""
    n, dx = 24, 0.05
    x = lattice(n, dx)
    a, b = 0.3, -0.7
    v = np.column_stack([a * x[:, 0] + 0.2, b * x[:, 1] - 0.1])
    linear = probe_for(x, v, dx, eos={"name": "linear", "c0": 10.0}, rho=1.01, periodic=False)
    tait = probe_for(x, v, dx, eos={"name": "tait", "c0": 10.0}, rho=1.01, periodic=False)
    inner = interior(x, n * dx, 3.0 * dx)
    expected = -linear.field(RHO_SUM)[inner] * 10.0**2 * (a + b)
    assert np.allclose(linear.rate("p")[inner], expected, rtol=0.02)
    assert np.allclose(tait.rate("p"), linear.rate("p"), rtol=1e-12, atol=0.0)
    assert not np.allclose(tait.field("p"), linear.field("p"))  # the EOS pressures differ
    assert np.all(linear.rate("rho") == 0.0)


def test_summation_density_is_the_kernel_sum():
    n, dx = 16, 0.05
    x = lattice(n, dx)
    probe = probe_for(x, np.zeros_like(x), dx, rho=1.0)
    assert np.allclose(probe.field(RHO_SUM), 1.0, rtol=0.01)
    assert np.ptp(probe.field(RHO_SUM)) < 1e-12  # a periodic lattice: the same at every particle


def test_damping_term_is_the_laplacian_of_the_pressure():
    """At rest, a pressure mode decays at nu_edac k^2, nu_edac = alpha h c0 / 8."""
    n, dx = 32, 1.0 / 32
    x = lattice(n, dx)
    k = 2.0 * math.pi
    dp = 0.1 * np.cos(k * x[:, 0])
    probe = probe_for(x, np.zeros_like(x), dx, dp=dp, alpha=0.5)
    nu = 0.5 * 1.3 * dx * 10.0 / 8.0
    assert np.allclose(probe.rate("p"), -nu * k**2 * dp, atol=0.03 * nu * k**2 * 0.1)
    undamped = probe_for(x, np.zeros_like(x), dx, dp=dp, alpha=0.0)
    assert np.all(undamped.rate("p") == 0.0)


def test_a_fluid_at_rest_with_any_uniform_pressure_change_stays_at_rest():
    n, dx = 16, 1.0 / 16
    x = lattice(n, dx)
    probe = probe_for(x, np.zeros_like(x), dx, eos={"name": "linear", "c0": 10.0, "background_pressure": 1.0}, dp=np.full(n * n, 3.5))
    assert np.abs(probe.rate("v")).max() < 1e-10
    assert np.abs(probe.rate("p")).max() < 1e-10


@pytest.mark.parametrize("corrections", [(), ("kernel_renormalisation", "gradient_correction")], ids=["plain", "corrected"])
def test_momentum_is_conserved_with_a_pressure_change(corrections):
    """The kit checks momentum at the EOS's pressure; here the EDAC pressure differs from it."""
    rng = np.random.default_rng(3)
    n, dx = 14, 1.0 / 14
    x = lattice(n, dx) + rng.uniform(-0.2, 0.2, (n * n, 2)) * dx
    v = rng.normal(size=(n * n, 2))
    probe = probe_for(x % 1.0, v, dx, corrections=corrections, dp=rng.normal(size=n * n))
    force = probe.rate("v") * probe.field("m")[:, None]
    assert np.abs(force.sum(axis=0)).max() < 1e-12 * np.abs(force).sum()


def test_a_tank_at_rest_stays_at_rest(tmp_path):
    """Still water between dynamic wall particles, under gravity, for 0.5 s (50 H / c0)."""
    study_file = tmp_path / "tank.yaml"
    study_file.write_text(
        """
study: edac_tank
scene: {name: hydrostatic_tank, width: 1.0, depth: 1.0, dx: 0.1, wall_layers: 3}
scheme:
  kernel: cubic_spline
  h_factor: 1.3
  eos: {name: linear, c0: 40.0}
  formulation: edac
  viscosity: {name: monaghan_artificial, alpha: 0.02}
  integrator: predictor_corrector
  timestep: {mode: adaptive, cfl: 0.3}
  boundaries: [dynamic_boundary]
  body_forces: [{name: gravity, g: [0.0, -9.81]}]
variants: {edac: {}}
run: {t_end: 0.5, output_times: [0.5], series_interval: 0.05}
"""
    )
    study = sphkit.load_study(study_file)
    case = sphkit.run_case(study, "edac", tmp_path / "out")
    assert case.status == "completed", case.reason
    speed_scale = math.sqrt(9.81 * 1.0)
    assert case.series["v_max"].max() < 0.003 * speed_scale
    assert case.series["drift"].abs().max() < 0.01 * 0.1


def test_edac_imports_only_public_modules():
    import sphkit_extras.edac as module

    source = Path(module.__file__).read_text()
    imported = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom) and node.module:
            imported.add(node.module)
        elif isinstance(node, ast.Import):
            imported.update(alias.name for alias in node.names)
    from_sphkit = {name for name in imported if name == "sphkit" or name.startswith("sphkit.")}
    assert from_sphkit, "edac.py imports nothing of sphkit?"
    assert from_sphkit <= PUBLIC_MODULES, from_sphkit - PUBLIC_MODULES
