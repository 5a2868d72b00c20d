# Plane Poiseuille flow (Morris, Fox & Zhu 1997): a channel L = 1 mm wide, periodic in x,
# water (nu = 1e-6 m^2/s) at rest driven from t = 0 by a body force F = 1e-4 m/s^2, to
# steady state (u_max = F L^2 / (8 nu) = 1.25e-5 m/s, Re = 0.0125), against the exact
# series solution in time. Run to t = 1 s = one viscous time L^2/nu (the slowest mode has
# then decayed to 5e-5 of u_max):
#
#   sphkit study run studies/poiseuille.yaml
#
# The paper's methods with a viscous term each way: the standard method (eq. 8) with the
# artificial viscosity on every pair mapped to nu (the Monaghan-Cleary form) and with the
# Morris laminar viscosity; the corrected method (eqs. 11-16) with the Newtonian stress of
# eq. 16 and with the artificial viscosity; the transport-velocity formulation (Adami et al.
# 2013) with Morris viscosity. Walls: generalised_wall with the fitted no-slip velocity
# (Adami et al. 2012, the fluid's profile continued linearly through the wall face), and for
# the standard method with Morris viscosity also Adami's Shepard no-slip and dynamic
# boundary particles. c0 = 10 u_max (PySPH's poiseuille.py). n = 20, 40, 60 across.
study: poiseuille
description: >
  Plane Poiseuille flow (L = 1 mm, nu = 1e-6 m^2/s, F = 1e-4 m/s^2, Re = 0.0125) from rest to
  steady state against the series solution: standard and corrected methods with artificial,
  Morris and Newtonian viscosity, transport velocity, three wall treatments, 20-60 across.
reference: "Morris, Fox & Zhu (1997), J. Comput. Phys. 136, 214, doi:10.1006/jcph.1997.5776"

scene:
  name: poiseuille
  width: 1.0e-3
  n_across: 20
  nu: 1.0e-6
  force: 1.0e-4
  rho0: 1000.0
  wall_layers: 4

scheme:
  kernel: cubic_spline
  h_factor: 1.3
  eos: {name: linear, c0: 1.25e-4}
  formulation: symmetric
  viscosity: {name: morris_laminar, mu: 1.0e-3}
  corrections: []
  integrator: predictor_corrector
  timestep: {mode: adaptive, cfl: 0.3}
  boundaries: [{name: generalised_wall, velocity: no_slip_fit}]
  body_forces:
    - {name: gravity, g: [1.0e-4, 0.0]}

variants:
  standard_morris: {}
  standard_artificial:
    viscosity: {name: monaghan_artificial, pairs: all, nu: 1.0e-6}
  corrected:
    formulation: stress_divergence
    viscosity: {name: newtonian, mu: 1.0e-3}
    corrections: [kernel_renormalisation, gradient_correction]
  corrected_artificial:
    formulation: stress_divergence
    viscosity: {name: monaghan_artificial, pairs: all, nu: 1.0e-6}
    corrections: [kernel_renormalisation, gradient_correction]
  transport:
    formulation: transport_velocity
  standard_morris_shepard_wall:
    boundaries: [{name: generalised_wall, velocity: no_slip}]
  standard_morris_dynamic_wall:
    boundaries: [dynamic_boundary]

sweep:
  product:
    scene.n_across: [20, 40, 60]

run:
  t_end: 1.0
  output_times: [0.25, 0.5, 1.0]
  series_interval: 0.02
  watchdog: {energy_growth: null}

outputs:
  dir: results/poiseuille
  snapshots: none

report:
  title: "Plane Poiseuille flow against the series solution: viscous terms, walls and convergence"
  # The paper's second conclusion ("whether the viscosity is introduced artificially or the
  # viscous terms are solved barely matters for the accuracy"), decided per resolution by the
  # steady L-infinity velocity error: the two viscosities of each method alike within a quarter.
  claim:
    - {rule: alike, method: corrected_artificial, other: corrected, measure: u_error_linf, time: 1.0, within: 0.25, also: [u_error_rms]}
    - {rule: alike, method: standard_artificial, other: standard_morris, measure: u_error_linf, time: 1.0, within: 0.25, also: [u_error_rms]}
