# Example sweep: `snakemake --workflow-profile workflow/profiles/default --configfile config/sweep.example.yaml`.
# --configfile deep-merges this file onto config/config.yaml: the runs below are
# added next to `main`, and `active_runs` selects which runs execute (list `main`
# too to keep it). All runs share one cache: these three differ from `main` only
# in modelling and optimisation settings, so their iteration-0 simulations are
# the same as main's and are computed once (cache hits after the first run).
active_runs: [lambda_low, lambda_high, windows_24]
runs:
  lambda_low:                   # a weaker penalty on cycle time: longer cycles pay off
    optimisation:
      lambda_percent_per_h: 0.02
  lambda_high:                  # a stronger penalty: shorter cycles
    optimisation:
      lambda_percent_per_h: 0.1
  windows_24:                   # a coarser phase resolution of the model
    model:
      n_windows: 24
      coefficient_order: 8
