# The lid-driven cavity at Re = 100 (L = 1 m, U = 1 m/s, nu = 0.01 m^2/s, rho0 = 1) from rest
# to t = 10 L/U, against the centreline profiles of Ghia, Ghia & Shin (1982): u along x = L/2
# and v along y = L/2, interpolated from the fluid particles by a local quadratic fit at Ghia's
# 15 interior points of each line, their RMS deviation over U. The primary error is that of the
# profiles averaged over the last L/U (profile_error_avg: the larger of the two RMS), which the
# particle noise of a single output does not set.
#
#   sphkit study run studies/lid_driven_cavity.yaml --workers 2
#
# About 35 minutes on two cores (the two nx = 100 cases take most of it). The variants of
# studies/poiseuille.yaml: the transport-velocity formulation with Morris viscosity and
# summation density (PySPH's cavity.py scheme), with Adami's Shepard no-slip walls and with the
# fitted no-slip walls; the standard method with Morris and with artificial (all pairs, mapped
# to nu) viscosity; the corrected method with the Newtonian stress of eq. 16 and with artificial
# viscosity. The lid's particles (those above the side walls too, as in PySPH) carry (U, 0).
# c0 = 10 U, as PySPH. nx = 25, 50, 100.
study: lid_driven_cavity
description: >
  Lid-driven cavity at Re 100 to t = 10 L/U against Ghia et al. (1982): transport velocity
  with two no-slip walls, standard and corrected methods with Morris, artificial and Newtonian
  viscosity, nx 25, 50 and 100.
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
  transport_fit_wall:
    formulation: transport_velocity
    corrections: [summation_density]
    boundaries: [{name: generalised_wall, velocity: no_slip_fit}]
  standard_morris: {}
  standard_artificial:
    viscosity: {name: monaghan_artificial, pairs: all, nu: 0.01}
  corrected:
    formulation: stress_divergence
    viscosity: {name: newtonian, mu: 0.01}
    corrections: [kernel_renormalisation, gradient_correction]
  corrected_artificial:
    formulation: stress_divergence
    viscosity: {name: monaghan_artificial, pairs: all, nu: 0.01}
    corrections: [kernel_renormalisation, gradient_correction]

sweep:
  product:
    scene.nx: [25, 50, 100]

run:
  t_end: 10.0
  output_times: [2.0, 5.0, 10.0]
  series_interval: 0.1
  watchdog: {energy_growth: null}

outputs:
  dir: results/lid_driven_cavity
  snapshots: vtu

report:
  title: "Lid-driven cavity at Re 100 against Ghia, Ghia & Shin (1982)"
  # The paper's second conclusion on the cavity: the two viscosities of each method alike
  # (their time-averaged RMS deviations from Ghia within a quarter of each other).
  claim:
    - {rule: alike, method: corrected_artificial, other: corrected, measure: profile_error_avg, time: 10.0, within: 0.25, also: [profile_error]}
    - {rule: alike, method: standard_artificial, other: standard_morris, measure: profile_error_avg, time: 10.0, within: 0.25, also: [profile_error]}
