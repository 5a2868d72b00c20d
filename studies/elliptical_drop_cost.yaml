# The cheapest scheme for a given error: the elliptical drop of Mosqueira et al. (2002) with the
# standard, corrected and standard-corrected methods (and the paper study's two added variants)
# across resolutions, the error |ab_error_extent| (|ab - 1|) at t = 8 ms against the wall time of
# each case, the Pareto front and, in the report, the cheapest variant that reaches |ab - 1| below
# 1 %, 0.5 % and 0.1 % (sphkit.results.pareto).
#
#   sphkit study run studies/elliptical_drop_cost.yaml
#
# Layouts: PySPH's lattice with nx = 20, 40, 80 and 160 particles across the diameter
# (dx = 1/nx: 1257 to about 80,000 particles) and the paper's uniformly random cloud of
# n = 1308 particles and its multiples 2616 and 5232, each with three seeds. The schemes are the
# paper study's (studies/paper_elliptical_drop.yaml), with its time step (CFL 0.1).
#
# Wall times are what the machine gave each case: on a shared machine they carry the other
# processes' load (run with --workers 1 for the steadiest costs). The nx = 160 cases take most
# of the time (about 15,000 steps each).
study: elliptical_drop_cost
description: >
  Error of the product of the semi-axes at t = 8 ms against wall time for the standard,
  corrected and standard-corrected SPH methods on lattices and random clouds of several sizes:
  the cheapest scheme for a given error.
reference: "Mosqueira et al. (2002), section 5"

scene:
  name: elliptical_drop
  radius: 1.0
  omega: 100.0
  rho0: 1000.0
  layout: {kind: lattice, dx: 0.025}

scheme:
  kernel: cubic_spline
  h_factor: 1.3
  eos: {name: tait, B: 2.85714e+8, gamma: 7}
  formulation: {name: symmetric, continuity_weights: volume, continuity_velocity: filtered}
  viscosity: {name: monaghan_artificial, alpha: 0.01, beta: 0.0}
  corrections:
    - {name: xsph, eps: 0.5}
  integrator: predictor_corrector
  timestep: {mode: adaptive, cfl: 0.1, force_factor: 0.25, viscous_factor: 0.125}

variants:
  standard: {}
  corrected:
    formulation: stress_divergence
    viscosity: {name: newtonian, mu: 1.0e-3}
    corrections: [kernel_renormalisation, gradient_correction]
  standard_corrected:
    corrections: [kernel_renormalisation, gradient_correction]
  # the two variants the paper study adds: the raw velocity in the continuity equation, and
  # the energy-consistent standard-corrected method (docs/validation.md)
  standard_raw_continuity:
    formulation: {name: symmetric, continuity_velocity: raw}
  standard_corrected_consistent:
    formulation: {name: symmetric, corrected_pairing: antisymmetric, continuity_gradient: momentum, continuity_weights: mass}
    corrections: [kernel_renormalisation, gradient_correction]

sweep:
  product:
    scene.layout:
      - {kind: lattice, dx: 0.05}
      - {kind: lattice, dx: 0.025}
      - {kind: lattice, dx: 0.0125}
      - {kind: lattice, dx: 0.00625}
      - {kind: random, n: 1308, seed: 1}
      - {kind: random, n: 1308, seed: 2}
      - {kind: random, n: 1308, seed: 3}
      - {kind: random, n: 2616, seed: 1}
      - {kind: random, n: 2616, seed: 2}
      - {kind: random, n: 2616, seed: 3}
      - {kind: random, n: 5232, seed: 1}
      - {kind: random, n: 5232, seed: 2}
      - {kind: random, n: 5232, seed: 3}

run:
  t_end: 8.0e-3
  output_times: [2.0e-3, 8.0e-3]
  series_interval: 2.0e-4

outputs:
  dir: results/elliptical_drop_cost
  snapshots: none

report:
  title: "The elliptical drop: the cheapest scheme for a given error"
  # PySPH's runs of the same drop, drawn as crosses on the error-cost figure and listed with
  # the cheapest configuration here below each one's error. Made, where PySPH is installed, by
  #   python benchmarks/pysph_pareto_points.py --pysph-python /path/to/pysph-venv/bin/python
  # (the report says so when the file is not there).
  reference_points: results/pysph_drop_points.csv
