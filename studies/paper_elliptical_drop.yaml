# The study of Mosqueira, Cueto-Felgueroso, Colominas, Navarrina & Casteleiro (2002),
# "Una formulación SPH para problemas de flujo de fluidos en aplicaciones en la ingeniería",
# section 5: an elliptical water drop computed with the standard, the corrected and the
# standard-corrected SPH methods, each assembled from registered components by this file alone.
#
#   sphkit study run studies/paper_elliptical_drop.yaml
#
# The paper places 1308 particles at random; it gives neither the smoothing length nor the time
# step. This study runs three layouts: uniformly random (the paper's words, literally), random
# with a minimum separation of half the mean spacing (no two particles almost on top of each
# other), each with 8 seeds, and PySPH's lattice (dx = 1/40, 5025 particles). All variants share h = 1.3 x spacing
# and the same adaptive time step (CFL 0.1: the gradient-corrected schemes are unstable on the
# random clouds at CFL 0.3, see docs/validation.md).
study: paper_elliptical_drop
description: >
  Elliptical water drop (unit circle, v0 = (-100 x, 100 y), water with gamma = 7 and
  B = 285.714 MPa): standard, corrected and standard-corrected SPH against the analytic
  incompressible solution, with output at t = 2 ms and 8 ms.
reference: "Mosqueira et al. (2002), section 5; Monaghan (1994), J. Comput. Phys. 110, 399"

scene:
  name: elliptical_drop
  radius: 1.0
  omega: 100.0
  rho0: 1000.0
  layout: {kind: random, n: 1308, seed: 1}

scheme:
  kernel: cubic_spline
  h_factor: 1.3
  eos: {name: tait, B: 2.85714e+8, gamma: 7}
  # the standard method (section 3.1): eq. (8) + artificial viscosity (9) + XSPH (10)
  formulation: {name: symmetric, continuity_weights: volume, continuity_velocity: filtered}
  viscosity: {name: monaghan_artificial, alpha: 0.01, beta: 0.0}
  corrections:
    - {name: xsph, eps: 0.5}
  integrator: predictor_corrector
  timestep: {mode: adaptive, cfl: 0.1, force_factor: 0.25, viscous_factor: 0.125}

variants:
  standard: {}
  # the standard method with the raw velocity v (not XSPH's v*) in the continuity equation:
  # the pressure work of eq. (8) then balances the internal energy exactly
  standard_raw_continuity:
    formulation: {name: symmetric, continuity_velocity: raw}
  # the corrected method (section 3.2): eq. (15) + Newtonian viscosity (16) + eqs. (11)-(14)
  corrected:
    formulation: stress_divergence
    viscosity: {name: newtonian, mu: 1.0e-3}
    corrections: [kernel_renormalisation, gradient_correction]
  # the corrected method with the standard method's artificial viscosity (eq. 9) in place of
  # the Newtonian stress of eq. (16): the paper's second conclusion compares the two
  corrected_artificial:
    formulation: stress_divergence
    corrections: [kernel_renormalisation, gradient_correction]
  # the paper's standard-corrected method (section 3.3): eq. (8) with the corrected gradient (14), no XSPH
  standard_corrected:
    corrections: [kernel_renormalisation, gradient_correction]
  # standard-corrected with the antisymmetrised corrected gradient (G_ij - G_ji)/2 in eq. (8),
  # which conserves linear momentum exactly (the literal reading above does not)
  standard_corrected_antisymmetric:
    formulation: {name: symmetric, corrected_pairing: antisymmetric}
    corrections: [kernel_renormalisation, gradient_correction]
  # what would make the hybrid work: eq. (8) with the corrected gradient, the momentum and the
  # continuity equation sharing the antisymmetric pair gradient (G_ij - G_ji)/2 with matching
  # (mass) weights, so that the pair work cancels exactly (Bonet & Lok 1999)
  standard_corrected_consistent:
    formulation: {name: symmetric, corrected_pairing: antisymmetric, continuity_gradient: momentum, continuity_weights: mass}
    corrections: [kernel_renormalisation, gradient_correction]

# The lattice, and each random layout with 8 seeds (the report gives the mean and spread over
# them). The lattice comes first, so that its long cases do not run alone at the end.
sweep:
  product:
    scene.layout:
      - {kind: lattice, dx: 0.025}
      - {kind: random, n: 1308, seed: 1}
      - {kind: random, n: 1308, seed: 2}
      - {kind: random, n: 1308, seed: 3}
      - {kind: random, n: 1308, seed: 4}
      - {kind: random, n: 1308, seed: 5}
      - {kind: random, n: 1308, seed: 6}
      - {kind: random, n: 1308, seed: 7}
      - {kind: random, n: 1308, seed: 8}
      - {kind: random, n: 1308, seed: 1, min_separation: 0.5}
      - {kind: random, n: 1308, seed: 2, min_separation: 0.5}
      - {kind: random, n: 1308, seed: 3, min_separation: 0.5}
      - {kind: random, n: 1308, seed: 4, min_separation: 0.5}
      - {kind: random, n: 1308, seed: 5, min_separation: 0.5}
      - {kind: random, n: 1308, seed: 6, min_separation: 0.5}
      - {kind: random, n: 1308, seed: 7, min_separation: 0.5}
      - {kind: random, n: 1308, seed: 8, min_separation: 0.5}

run:
  t_end: 8.0e-3
  output_times: [2.0e-3, 8.0e-3]
  series_interval: 1.0e-4

outputs:
  dir: results/paper_elliptical_drop
  snapshots: vtu

report:
  title: "Mosqueira et al. (2002): the elliptical drop with standard, corrected and standard-corrected SPH"
  # The paper's claim, decided per layout by these rules (section "The paper's claim" of the report):
  # the corrected and standard-corrected methods have smaller errors than the standard one,
  # and behave alike. |ab - 1| is the paper's measure; it is taken from the drop's Lagrangian map
  # (the least-squares affine map of all particles: not set by one or two tip particles, as the
  # extents are, nor by the rim's mass deficit, as the fit is) as its largest value over the run
  # (ab_error_map_max: the value at one time is set by the phase of the drop's breathing, whose
  # errors cross zero); beside it the map's value at 8 ms, the extents (the measure of earlier
  # rounds) and the ellipse fit.
  claim:
    - {rule: beats, method: corrected, other: standard, measure: ab_error_map_max, time: 8.0e-3, at_least: 7, of: 8, also: [ab_error_map, ab_error_extent, ab_error_fit]}
    - {rule: beats, method: standard_corrected, other: standard, measure: ab_error_map_max, time: 8.0e-3, at_least: 7, of: 8, also: [ab_error_map, ab_error_extent, ab_error_fit]}
    - {rule: alike, method: standard_corrected, other: corrected, measure: ab_error_map_max, time: 8.0e-3, also: [ab_error_map, ab_error_extent, ab_error_fit]}
    # ... and against the standard method made energy-consistent (raw velocity in the continuity equation)
    - {rule: beats, method: corrected, other: standard_raw_continuity, measure: ab_error_map_max, time: 8.0e-3, at_least: 7, of: 8, also: [ab_error_map, ab_error_extent, ab_error_fit]}
    # the energy-consistent hybrid: does it behave like the corrected method, and beat the standard one?
    - {rule: alike, method: standard_corrected_consistent, other: corrected, measure: ab_error_map_max, time: 8.0e-3, also: [ab_error_map, ab_error_extent, ab_error_fit]}
    - {rule: beats, method: standard_corrected_consistent, other: standard, measure: ab_error_map_max, time: 8.0e-3, at_least: 7, of: 8, also: [ab_error_map, ab_error_extent, ab_error_fit]}
    # the paper's second conclusion: whether the viscosity is artificial (eq. 9) or the viscous
    # terms are solved (eq. 16) barely matters for the accuracy: alike within the seed spread,
    # and within a quarter of each other
    - {rule: alike, method: corrected_artificial, other: corrected, measure: ab_error_map_max, time: 8.0e-3, also: [ab_error_map, ab_error_extent]}
    - {rule: alike, method: corrected_artificial, other: corrected, measure: ab_error_map_max, time: 8.0e-3, within: 0.25, also: [ab_error_map, ab_error_extent]}
