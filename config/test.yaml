# Tiny config for the test suite: use with `snakemake --configfile config/test.yaml`.
# It deep-merges onto config/config.yaml: the swimmer with its model (the keys of config/swimmer.yaml),
# a small budget, a small model and its own cache.
plant: swimmer
waveform:
  parameterisation: symmetric
cache_dir: .test-cache
sampling:
  train_simulations: 2
  test_simulations: 1
  cycles_per_simulation: 3
  warmup_cycles: 1
model:
  n_windows: 8
  window_width: 2.0
  coefficient_order: 3
  cv_folds: 3
  actuator_input_order: 1
  actuator_input_rate: false
  pool_iterations: false
optimisation:
  iterations: 2
  random_starts: 1
  verify_cycles: 2
  trust_radius: null
