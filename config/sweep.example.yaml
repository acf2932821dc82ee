# Example sweep: `snakemake --workflow-profile workflow/profiles/default --configfile config/sweep.example.yaml`.
# --configfile deep-merges this file onto config/config.yaml: the runs below are
# added next to `main`, and `active_runs` selects which runs execute (list `main`
# too to keep it). All runs share one cache, so a simulation two runs both need
# is computed once.
active_runs: [slow_joint, fast_joint, narrow_box]
runs:
  slow_joint:                   # a more sluggish second joint
    swimmer:
      joint_rate_per_h: [4.0, 0.5]
  fast_joint:                   # a quicker second joint
    swimmer:
      joint_rate_per_h: [4.0, 2.0]
  narrow_box:                   # start from a smaller box
    waveform:
      initial_box:
        t_cycle: [3.0, 6.0]
        eta_ramp: [0.25, 0.75]
