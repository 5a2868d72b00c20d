# The lid-driven cavity at Re = 1000 (nu = 0.001 m^2/s; L = 1 m, U = 1 m/s, rho0 = 1) from rest
# to t = 30 L/U, against Ghia, Ghia & Shin (1982): the transport-velocity scheme of
# studies/lid_driven_cavity.yaml (Morris viscosity, summation density, generalised walls with
# Adami's Shepard no-slip), nx = 50 and 100. The thinner boundary layers and the slower
# spin-up make it the harder case; PySPH's example runs it with --re 1000 the same way.
#
#   sphkit study run studies/lid_driven_cavity_re1000.yaml --workers 2
#
# About 45 minutes on two cores (the nx = 100 case).
study: lid_driven_cavity_re1000
description: >
  Lid-driven cavity at Re 1000 to t = 30 L/U against Ghia et al. (1982): the transport-velocity
  scheme at nx 50 and 100.
reference: "Ghia, Ghia & Shin (1982), J. Comput. Phys. 48, 387, doi:10.1016/0021-9991(82)90058-4"

scene:
  name: lid_driven_cavity
  nx: 25
  re: 1000
  size: 1.0
  lid_speed: 1.0
  rho0: 1.0
  wall_layers: 4

scheme:
  kernel: cubic_spline
  h_factor: 1.3
  eos: {name: linear, c0: 10.0}
  formulation: symmetric
  viscosity: {name: morris_laminar, mu: 0.001}
  corrections: []
  integrator: predictor_corrector
  timestep: {mode: adaptive, cfl: 0.3}
  boundaries: [{name: generalised_wall, velocity: no_slip}]

variants:
  transport:
    formulation: transport_velocity
    corrections: [summation_density]

sweep:
  product:
    scene.nx: [50, 100]

run:
  t_end: 30.0
  output_times: [10.0, 20.0, 30.0]
  series_interval: 0.1
  watchdog: {energy_growth: null}

outputs:
  dir: results/lid_driven_cavity_re1000
  snapshots: vtu

report:
  title: "Lid-driven cavity at Re 1000 against Ghia, Ghia & Shin (1982)"
