# Tiny config for the test suite: use with `snakemake --configfile config/test.yaml`.
# It deep-merges onto config/config.yaml, so only the budget, the model size and the cache change.
cache_dir: .test-cache
sampling:
  train_simulations: 2
  test_simulations: 1
  cycles_per_simulation: 3
  warmup_cycles: 1
model:
  n_windows: 8
  coefficient_order: 3
  cv_folds: 3
optimisation:
  iterations: 2
  random_starts: 1
  verify_cycles: 2
