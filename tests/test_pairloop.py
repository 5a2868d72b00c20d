"""The pair-once loop: the upper half of a list, the same rates on one and two threads,
PySPH's pair signal measured in the loop, and the particle loops' two versions."""

from __future__ import annotations

import numba
import numpy as np
import pytest

import sphkit.contract.jit
from sphkit.contract.jit import ParticleLoop, njit_particles, prange
from sphkit.numerics.neighbours import build_neighbours
from sphkit.numerics.pairloop import upper_half
from sphkit.run.case import build_simulation
from sphkit.study import load_study_text
from sphkit.numerics.timestep import _pair_signal

DROP = """\
study: pairloop
scene: {{name: elliptical_drop, radius: 1.0, rho0: 1.0, omega: 100.0, layout: {{kind: lattice, dx: 0.1}}}}
scheme:
  kernel: cubic_spline
  h_factor: 1.3
  eos: {{name: tait, c0: 1400.0, gamma: 7.0}}
  formulation: {{name: {formulation}}}
  viscosity: {viscosity}
  corrections: {corrections}
  integrator: midpoint
  timestep: {{mode: adaptive, cfl: 0.3, force_factor: 0.3, signal: pysph, ramp_steps: 50}}
run: {{t_end: 1.0e-4, output_times: [1.0e-4], series_interval: 1.0e-4}}
outputs: {{snapshots: none}}
"""

SCHEMES = {
    "standard": ("symmetric", "{name: monaghan_artificial, alpha: 0.1}", "[xsph]"),
    "corrected": ("stress_divergence", "{name: newtonian, mu: 0.001}", "[kernel_renormalisation, gradient_correction]"),
}


def _simulation(registry, scheme):
    formulation, viscosity, corrections = SCHEMES[scheme]
    text = DROP.format(formulation=formulation, viscosity=viscosity, corrections=corrections)
    (case,) = load_study_text(text, registry).cases()
    return case, build_simulation(case, registry)


def test_the_upper_half_lists_every_pair_once_with_the_particle_itself():
    rng = np.random.default_rng(3)
    x = rng.uniform(size=(400, 2))
    nl = build_neighbours(x, 0.12)
    offsets, indices = upper_half(nl.offsets, nl.indices)
    full = {(i, int(j)) for i in range(nl.n) for j in nl.row(i)}
    upper = {(i, int(j)) for i in range(nl.n) for j in indices[offsets[i] : offsets[i + 1]]}
    assert upper == {(i, j) for i, j in full if j >= i}
    assert all((i, i) in upper for i in range(nl.n))
    assert len(upper) == (len(full) + nl.n) // 2


@pytest.mark.parametrize("scheme", sorted(SCHEMES))
def test_one_and_two_threads_give_the_same_rates(registry, scheme, monkeypatch):
    """The chunks of a two-thread evaluation meet in the spill buffers: the sums are those
    of one thread up to their order."""
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("needs two numba threads")
    _, sim = _simulation(registry, scheme)
    # the drop is smaller than a simulation's threshold for threads (and the suite raises
    # it): the parallel loops only on request, and a record that they ran
    monkeypatch.setattr(sphkit.contract.jit, "PARALLEL_FROM_PAIRS", 0)
    seen: list[int] = []
    call = sphkit.contract.jit.ThreadedLoop.__call__

    def recording(loop, *args):
        seen.append(numba.get_num_threads())
        return call(loop, *args)

    monkeypatch.setattr(sphkit.contract.jit.ThreadedLoop, "__call__", recording)
    rng = np.random.default_rng(1)
    dim, lay = sim.dim, sim.layout
    ov, orho = lay.offset("v"), lay.offset("rho")
    sim.P[:, ov : ov + dim] += rng.normal(scale=0.5, size=(sim.setup.n, dim))
    sim.P[:, orho] *= 1.0 + 1e-3 * rng.normal(size=sim.setup.n)
    before = numba.get_num_threads()
    rates = []
    try:
        for threads in (1, 2):
            numba.set_num_threads(threads)
            sim.system.state_changed()
            rates.append(sim.system.evaluate().copy())
            if threads == 2:
                assert 2 in seen, "the two-thread evaluation ran no parallel loop"
            seen.clear()
    finally:
        numba.set_num_threads(before)
    one, two = rates
    scale = np.abs(one).max(axis=0)
    assert np.all(np.abs(one - two).max(axis=0) <= 1e-12 * scale)


def test_the_loop_measures_pysphs_pair_signal(registry):
    """The signal the formulation's loop returns is the pass over the pairs' at the same state."""
    case, sim = _simulation(registry, "standard")
    sim.P[:, sim.layout.offset("v") : sim.layout.offset("v") + 2] += np.random.default_rng(2).normal(size=(sim.setup.n, 2))
    sim.system.state_changed()
    sim.system.evaluate()
    measured = sim.timestep.c0 + sim.h * sim._approach
    offsets, indices = sim._pair_arrays()
    lay = sim.layout
    by_pass = _pair_signal(sim.P, offsets, indices, 2, lay.offset("x"), lay.offset("v"), sim.h, sim.timestep.support * sim.h, sim.timestep.c0)
    assert measured == pytest.approx(by_pass, rel=1e-12)
    assert measured > sim.timestep.c0
    out = sim.run(case.run.t_end, case.run.output_times, case.run.series_interval)
    assert out.status == "completed"


@njit_particles
def _scale(a, f):
    for i in prange(a.shape[0]):
        a[i] *= f


def test_a_particle_loop_runs_the_same_below_and_above_its_threshold(monkeypatch):
    import sphkit.contract.jit as jit

    assert isinstance(_scale, ParticleLoop)
    a = np.arange(10.0)
    monkeypatch.setattr(jit, "PARTICLE_LOOPS_PARALLEL_FROM", 100)
    _scale(a, 2.0)  # serial
    monkeypatch.setattr(jit, "PARTICLE_LOOPS_PARALLEL_FROM", 5)
    _scale(a, 0.5)  # parallel
    assert np.array_equal(a, np.arange(10.0))
    assert _scale.serial.signatures and _scale.parallel.signatures
