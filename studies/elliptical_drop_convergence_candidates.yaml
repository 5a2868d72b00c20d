# The cheapest corrected scheme that converges on the lattice drop: candidates beside the
# converging variant of studies/elliptical_drop_convergence.yaml (h = 2 dx with delta-SPH),
# on the lattices nx = 20, 40 and 80, by the same measures (the Lagrangian map, the volume
# change, the particle noise), and that variant with four times B (twice the sound speed),
# whose compressibility floor is four times smaller.
#
#   sphkit study run studies/elliptical_drop_convergence_candidates.yaml
study: elliptical_drop_convergence_candidates
description: >
  Corrected SPH on the lattice drop at nx = 20-80 with delta-SPH or a longer smoothing length
  alone, with h = 1.5 dx plus delta-SPH, and the converging variant with a stiffer fluid.
reference: "Mosqueira et al. (2002), section 5; Molteni & Colagrossi (2009), doi:10.1016/j.cpc.2008.12.004"

scene:
  name: elliptical_drop
  radius: 1.0
  omega: 100.0
  rho0: 1000.0
  layout: {kind: lattice, dx: 0.025}

scheme:
  kernel: cubic_spline
  h_factor: 2.0
  eos: {name: tait, B: 2.85714e+8, gamma: 7}
  formulation: stress_divergence
  viscosity: {name: newtonian, mu: 1.0e-3}
  corrections: [kernel_renormalisation, gradient_correction, {name: density_diffusion, delta: 0.1}]
  integrator: predictor_corrector
  timestep: {mode: adaptive, cfl: 0.1, force_factor: 0.25, viscous_factor: 0.125}

variants:
  # delta-SPH alone, at the paper's h = 1.3 dx
  corrected_delta:
    h_factor: 1.3
  # the longer smoothing length alone
  corrected_h2:
    corrections: [kernel_renormalisation, gradient_correction]
  # a cheaper middle: h = 1.5 dx with delta-SPH
  corrected_h15_delta:
    h_factor: 1.5
  # the converging variant with B four times larger (c0 = 2828 m/s): the breathing's floor
  corrected_h2_delta_4B:
    eos: {name: tait, B: 1.142856e+9, gamma: 7}

sweep:
  product:
    scene.layout:
      - {kind: lattice, dx: 0.05}
      - {kind: lattice, dx: 0.025}
      - {kind: lattice, dx: 0.0125}

run:
  t_end: 8.0e-3
  output_times: [2.0e-3, 8.0e-3]
  series_interval: 2.0e-4

outputs:
  dir: results/elliptical_drop_convergence_candidates
  snapshots: none

report:
  title: "The elliptical drop: which corrected scheme converges most cheaply?"
