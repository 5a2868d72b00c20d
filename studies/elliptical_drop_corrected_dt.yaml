# Is the corrected method's growing shape error on finer lattices a matter of the number of
# steps? The corrected method of studies/elliptical_drop_cost.yaml (same scene, scheme and
# outputs) on PySPH's nx = 40 and 80 lattices with the time step halved and quartered
# (CFL 0.05 and 0.025 against the cost study's 0.1): nx = 40 at CFL 0.025 takes as many steps
# as the cost study's nx = 160 case. Result (docs/benchmarks.md, "Speed round seven"): the
# errors do not change, so the growth comes with the spatial resolution.
#
#   sphkit study run studies/elliptical_drop_corrected_dt.yaml --workers 1
study: elliptical_drop_corrected_dt
description: >
  The corrected method on the 5025- and 20081-particle lattices with the time step halved
  and quartered: does its error at 8 ms depend on the number of steps?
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
  corrected:
    formulation: stress_divergence
    viscosity: {name: newtonian, mu: 1.0e-3}
    corrections: [kernel_renormalisation, gradient_correction]
sweep:
  product:
    scene.layout:
      - {kind: lattice, dx: 0.025}
      - {kind: lattice, dx: 0.0125}
    scheme.timestep.cfl: [0.05, 0.025]
run:
  t_end: 8.0e-3
  output_times: [2.0e-3, 8.0e-3]
  series_interval: 2.0e-4
outputs:
  dir: results/elliptical_drop_corrected_dt
  snapshots: none
