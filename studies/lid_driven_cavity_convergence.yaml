# The best scheme of studies/lid_driven_cavity.yaml (transport velocity, Morris viscosity,
# summation density, generalised walls with Shepard no-slip) at Re = 100 refined: nx = 25, 50, 100, to
# t = 10 L/U, for the observed order of the deviation from Ghia, Ghia & Shin (1982). The
# nx = 100 case takes about 20 minutes on two cores.
#
#   sphkit study run studies/lid_driven_cavity_convergence.yaml
study: lid_driven_cavity_convergence
description: >
  Lid-driven cavity at Re 100 to t = 10 L/U against Ghia et al. (1982): the transport-velocity
  scheme at nx 25, 50 and 100.
reference: "Ghia, Ghia & Shin (1982), J. Comput. Phys. 48, 387, doi:10.1016/0021-9991(82)90058-4"

scene:
  name: lid_driven_cavity
  nx: 25
  re: 100
  size: 1.0
  lid_speed: 1.0
  rho0: 1.0
  wall_layers: 4

scheme:
  kernel: cubic_spline
  h_factor: 1.3
  eos: {name: linear, c0: 10.0}
  formulation: symmetric
  viscosity: {name: morris_laminar, mu: 0.01}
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
    scene.nx: [25, 50, 100]

run:
  t_end: 10.0
  output_times: [2.0, 5.0, 10.0]
  series_interval: 0.1
  watchdog: {energy_growth: null}

outputs:
  dir: results/lid_driven_cavity_convergence
  snapshots: vtu

report:
  title: "Lid-driven cavity at Re 100: the transport-velocity scheme refined to nx 100 against Ghia et al. (1982)"
