# Does the corrected method converge on the elliptical drop? The corrected method of Mosqueira
# et al. (2002) as the paper gives it (h = 1.3 dx, no dissipation) and the converging variant
# (h = 2 dx with delta-SPH density diffusion, delta = 0.1) on PySPH's lattice at nx = 20, 40, 80
# and 160 particles across the diameter (1257 to 80,381 particles), measured by the drop's
# Lagrangian map (the `lagrangian_map` metric): the error of ab from the least-squares affine
# map of all particles, the volume change sum(m/rho) beside it (the weakly compressible
# drop's breathing, which no refinement removes) and the map error beyond it; the particle
# noise (`particle_noise`), which explains why the literal method does not converge. The
# report's section "Convergence with resolution" gives the observed orders.
#
#   sphkit study run studies/elliptical_drop_convergence.yaml
#
# About 45 minutes on two cores, most of it the two nx = 160 cases (docs/validation.md).
study: elliptical_drop_convergence
description: >
  The corrected SPH method, literal and with h = 2 dx plus delta-SPH, on the lattice drop at
  nx = 20-160: the map error, its compressibility floor and the particle noise against resolution.
reference: "Mosqueira et al. (2002), section 5; Molteni & Colagrossi (2009), doi:10.1016/j.cpc.2008.12.004"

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
  formulation: stress_divergence
  viscosity: {name: newtonian, mu: 1.0e-3}
  corrections: [kernel_renormalisation, gradient_correction]
  integrator: predictor_corrector
  timestep: {mode: adaptive, cfl: 0.1, force_factor: 0.25, viscous_factor: 0.125}

variants:
  # the corrected method (section 3.2) as in the paper study
  corrected: {}
  # twice the smoothing length and delta-SPH's density diffusion: the particle-scale
  # instability of the literal method does not start (docs/validation.md)
  corrected_h2_delta:
    h_factor: 2.0
    corrections: [kernel_renormalisation, gradient_correction, {name: density_diffusion, delta: 0.1}]

sweep:
  product:
    scene.layout:
      - {kind: lattice, dx: 0.05}
      - {kind: lattice, dx: 0.025}
      - {kind: lattice, dx: 0.0125}
      - {kind: lattice, dx: 0.00625}

run:
  t_end: 8.0e-3
  output_times: [2.0e-3, 8.0e-3]
  series_interval: 2.0e-4

outputs:
  dir: results/elliptical_drop_convergence
  snapshots: vtu

report:
  title: "The elliptical drop: does the corrected method converge?"
