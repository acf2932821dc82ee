# Tiny config for the test suite: use with `snakemake --configfile config/test.yaml`.
# It deep-merges onto config/config.yaml, so only the budget and the cache change.
cache_dir: .test-cache
sampling:
  train_simulations: 2
  test_simulations: 1
  cycles_per_simulation: 2
  warmup_cycles: 1
