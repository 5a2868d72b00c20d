# The elliptical drop with the smoothing length swept: a study of a *scheme* parameter.
#
# scheme.h_factor is an axis of the study, not a seed: the report has one section for the
# layout (the lattice is not swept), ranks the methods at each h_factor, gives each value
# its own line style and marker in every figure and its own column in the tables, and the
# Pareto table keeps the values apart. A seed is only a parameter its component declares
# one (the random layout's seed). Four cases of 1257 particles: about 5 s with the compiled
# code in numba's cache, about 45 s the first time:
#
#   sphkit study run studies/elliptical_drop_h_factor.yaml
study: elliptical_drop_h_factor
scene: {name: elliptical_drop, layout: {kind: lattice, dx: 0.05}}
scheme:
  kernel: cubic_spline
  h_factor: 1.3
  eos: {name: tait, B: 2.85714e+8, gamma: 7}
  formulation: symmetric
  viscosity: {name: monaghan_artificial, alpha: 0.01}
  corrections: [xsph]
  integrator: predictor_corrector
variants:
  standard: {}
  corrected:
    formulation: stress_divergence
    viscosity: {name: newtonian, mu: 1.0e-3}
    corrections: [kernel_renormalisation, gradient_correction]
sweep: {product: {scheme.h_factor: [1.2, 1.5]}}
run: {t_end: 0.002, output_times: [0.002], series_interval: 0.0005}
outputs:
  dir: results/elliptical_drop_h_factor
  snapshots: vtu
