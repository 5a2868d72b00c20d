"""Particle shifting (Sun et al. 2017): it evens out a disordered cloud, keeps a free
surface where it is, leaves a perfect lattice and the wall particles alone."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from sphkit.run.case import build_simulation
from sphkit.study import load_study_text
from sphkit_builtins.shifting import _smallest_eigenvalue_py

#: A drop at rest (omega = 0: no pressure, no motion) on a random cloud; only the
#: shifting moves the particles.
DROP_AT_REST = """
study: shifting
scene: {{name: elliptical_drop, omega: 0.0, layout: {{kind: random, n: 600, seed: 4, min_separation: 0.5}}}}
scheme:
  kernel: cubic_spline
  eos: {{name: tait, B: 285.714e6}}
  formulation: symmetric
  viscosity: {{name: monaghan_artificial, alpha: 0.01}}
  corrections: {corrections}
  integrator: predictor_corrector
  timestep: {{mode: fixed, dt: 1.0e-9}}
variants: {{a: {{}}}}
run: {{t_end: 6.0e-8}}
outputs: {{snapshots: none}}
"""


def _spacing_stats(x: np.ndarray) -> tuple[float, float]:
    """Smallest nearest-neighbour distance, and the coefficient of variation of those distances."""
    d, _ = cKDTree(x).query(x, k=2)
    nn = d[:, 1]
    return float(nn.min()), float(nn.std() / nn.mean())


@given(st.integers(1, 3), st.lists(st.floats(-3, 3), min_size=9, max_size=9))
def test_the_smallest_eigenvalue_of_the_moment_matrix(dim, entries):
    m = np.array(entries).reshape(3, 3)
    block = m[:dim, :dim]
    expected = np.linalg.eigvalsh(0.5 * (block + block.T)).min()
    got = _smallest_eigenvalue_py(dim, *(m[a, b] if a < dim and b < dim else 0.0 for a in range(3) for b in range(3)))
    assert got == pytest.approx(expected, abs=1e-10 * (1.0 + np.abs(m).max()))


def test_shifting_evens_out_a_random_cloud_and_keeps_its_free_surface(registry):
    """60 applications on a 600-particle random disc: the spread of the nearest-neighbour
    distances falls by more than half, the closest pair moves apart, and the disc's radius
    grows by less than 5 % of the spacing (surface particles shift only along the surface)."""
    study = load_study_text(DROP_AT_REST.format(corrections="[{name: particle_shifting, mach: 0.1}]"), registry)
    outcome = build_simulation(next(iter(study.cases())), registry).run(6.0e-8, [0.0, 6.0e-8])
    assert outcome.status == "completed", outcome.reason
    first, last = outcome.snapshots[0][1], outcome.snapshots[-1][1]
    spacing = np.sqrt(np.pi / first.n)
    nn0, cv0 = _spacing_stats(first.x)
    nn1, cv1 = _spacing_stats(last.x)
    assert cv1 < 0.5 * cv0, (cv0, cv1)
    assert nn1 > 1.2 * nn0, (nn0, nn1)
    r0, r1 = np.linalg.norm(first.x, axis=1).max(), np.linalg.norm(last.x, axis=1).max()
    assert abs(r1 - r0) < 0.05 * spacing, (r0, r1, spacing)
    # at rest the density and the velocity stay what they were
    assert np.array_equal(last.rho, first.rho)
    assert np.abs(last.v).max() == 0.0


def test_without_velocity_the_default_prefactor_does_not_shift(registry):
    """Ma defaults to max |v| / c0 of the fluid: a drop at rest is left where it is."""
    study = load_study_text(DROP_AT_REST.format(corrections="[particle_shifting]"), registry)
    outcome = build_simulation(next(iter(study.cases())), registry).run(6.0e-8, [0.0, 6.0e-8])
    first, last = outcome.snapshots[0][1], outcome.snapshots[-1][1]
    assert np.array_equal(last.x, first.x)


PERIODIC_LATTICE = """
study: shifting_lattice
scene: {{name: taylor_green, n: 16, perturbation: 0.0, U: 1.0e-9}}
scheme:
  kernel: cubic_spline
  eos: {{name: linear, c0: 10.0, background_pressure: 1.0}}
  formulation: symmetric
  viscosity: {{name: monaghan_artificial, alpha: 0.1}}
  corrections: {corrections}
  integrator: predictor_corrector
  timestep: {{mode: fixed, dt: 5.0e-4}}
variants: {{a: {{}}}}
run: {{t_end: 0.01}}
outputs: {{snapshots: none}}
"""


def test_a_perfect_periodic_lattice_is_not_shifted(registry):
    """On a uniform lattice in a periodic box every sum of the shift cancels by symmetry:
    20 steps of a (very slow, so the lattice stays a lattice) Taylor-Green vortex with and
    without shifting at Ma = 0.1 stay equal to round-off."""
    runs = []
    for corrections in ("[]", "[{name: particle_shifting, mach: 0.1}]"):
        study = load_study_text(PERIODIC_LATTICE.format(corrections=corrections), registry)
        outcome = build_simulation(next(iter(study.cases())), registry).run(0.01, [0.01])
        assert outcome.status == "completed", outcome.reason
        runs.append(outcome.snapshots[-1][1])
    spacing = 1.0 / 16
    assert np.abs(runs[0].x - runs[1].x).max() < 1e-10 * spacing
    # the slow flow does deform the lattice (by U t ~ 1e-11 m), and the velocity carried to
    # the (tiny) shifted positions follows at that order, far below the velocity itself
    assert np.abs(runs[0].v - runs[1].v).max() < 1e-4 * np.abs(runs[0].v).max()


TANK = """
study: shifting_tank
scene: {name: hydrostatic_tank, dx: 0.1, wall_layers: 3}
scheme:
  kernel: cubic_spline
  h_factor: 1.3
  eos: {name: tait, c0: 40.0}
  formulation: symmetric
  viscosity: {name: monaghan_artificial, alpha: 0.1}
  corrections: [density_diffusion, {name: particle_shifting, mach: 0.1}]
  integrator: predictor_corrector
  timestep: {mode: adaptive, cfl: 0.3}
  boundaries: [dynamic_boundary]
  body_forces: [gravity]
variants: {a: {}}
run: {t_end: 0.5}
"""


def test_wall_particles_are_never_shifted_and_the_tank_stays_at_rest(registry):
    """Shifting every step (with a fixed prefactor, so it acts even at rest) in a tank with
    dynamic boundary particles: the wall particles keep their positions exactly, no fluid
    particle leaves, and the column stays at rest within the tolerances of the walls test."""
    study = load_study_text(TANK, registry)
    outcome = build_simulation(next(iter(study.cases())), registry).run(0.5, [0.0, 0.5])
    assert outcome.status == "completed", outcome.reason
    first, last = outcome.snapshots[0][1], outcome.snapshots[-1][1]
    assert first.walls is not None and last.walls is not None
    assert np.array_equal(first.walls.x, last.walls.x)
    assert outcome.series[-1]["lost"] == 0
    assert max(r["v_max"] for r in outcome.series[len(outcome.series) // 2 :]) < 0.02
    assert abs(outcome.series[-1]["p_bottom_error"]) < 0.05


BLOCK_AT_REST = """
study: shifting_block
scene: {{name: fluid_block, dim: {dim}, n_side: {n}, velocity: 0.0}}
scheme:
  kernel: cubic_spline
  eos: {{name: tait, c0: 10.0}}
  formulation: symmetric
  viscosity: {{name: monaghan_artificial, alpha: 0.1}}
  corrections: [{{name: particle_shifting, mach: 0.1}}]
  integrator: predictor_corrector
  timestep: {{mode: fixed, dt: 1.0e-9}}
variants: {{a: {{}}}}
run: {{t_end: 2.0e-8}}
outputs: {{snapshots: none}}
"""


@pytest.mark.parametrize(("dim", "n"), [(1, 40), (2, 20), (3, 10)])
def test_a_lattice_block_keeps_its_faces_in_every_dimension(registry, dim, n):
    """20 applications on a lattice block at rest, with free faces (and edges and corners)
    all round: the particles near the faces rearrange (by up to 0.1 dx) but the block's
    extent grows by less than 1 % of the spacing in every direction."""
    study = load_study_text(BLOCK_AT_REST.format(dim=dim, n=n), registry)
    outcome = build_simulation(next(iter(study.cases())), registry).run(2.0e-8, [0.0, 2.0e-8])
    assert outcome.status == "completed", outcome.reason
    first, last = outcome.snapshots[0][1], outcome.snapshots[-1][1]
    dx = 1.0 / n
    assert np.all(np.isfinite(last.x))
    moved = np.abs(last.x - first.x).max()
    assert 0.01 * dx < moved < 0.15 * dx
    growth = np.ptp(last.x, axis=0) - np.ptp(first.x, axis=0)
    assert np.all(np.abs(growth) < 0.01 * dx), growth / dx


def _smallest_moment_eigenvalues(x: np.ndarray, volume: np.ndarray, h: float, registry) -> np.ndarray:
    """lambda_i of every particle, by brute force over all pairs (the indicator the shift uses)."""
    from sphkit.numerics.kernel_eval import CompiledKernel

    kernel = CompiledKernel.build(registry.create("kernel", "cubic_spline"), x.shape[1])
    rij = x[:, None, :] - x[None, :, :]
    grad = kernel.gradients(rij.reshape(-1, x.shape[1]), h).reshape(rij.shape)  # grad_i W_ij
    M = np.einsum("j,ija,ijb->iab", volume, grad, -rij)
    return np.linalg.eigvalsh(0.5 * (M + M.transpose(0, 2, 1))).min(axis=1)


def test_free_surface_particles_can_be_left_where_they_are(registry):
    """With free_surface_lambda = 0.55, one application leaves every particle whose moment
    matrix has its smallest eigenvalue below 0.55 exactly where it was, and moves the others."""
    corrections = "[{name: particle_shifting, mach: 0.1, free_surface_lambda: 0.55}]"
    study = load_study_text(DROP_AT_REST.format(corrections=corrections), registry)
    sim = build_simulation(next(iter(study.cases())), registry)
    outcome = sim.run(1.0e-9, [0.0, 1.0e-9])
    assert outcome.steps == 1
    first, last = outcome.snapshots[0][1], outcome.snapshots[-1][1]
    lam = _smallest_moment_eigenvalues(first.x, first.m / first.rho, sim.h, registry)
    surface = lam < 0.55
    moved = np.linalg.norm(last.x - first.x, axis=1)
    assert 20 < surface.sum() < first.n // 2
    assert np.all(moved[surface] == 0.0)
    assert np.mean(moved[~surface] > 0.0) > 0.95
