# gelcrawl's main job (`snakemake --workflow-profile workflow/profiles/default`): the FE hydrogel crawler
# (fea/plants/crawler.py, docs/crawler.md) on the dissertation's budget: 10 training and 2 held-out
# simulations of 10 cycles per iteration, 4 iterations, 35 % shrink, the six-parameter waveform. 26 min on
# 2 idle cores (53 simulations; README, "Measured timings").
# The analytic swimmer runs the same pipeline in a minute: add `--configfile config/swimmer.yaml`.
#
# The main job is the schema's defaults: every key not written here has its default from
# analysis/pipeline/config/config.schema.yaml, and the plant sections' from each plant's settings
# dataclass (fea/plants/). config/README.md lists every key with its default and range (its tables
# are generated: `python -m analysis config-docs`);
# `python -m analysis check-config config/config.yaml` prints the resolved run. The keys below are the ones a job is usually changed by;
# each holds its default (tests/analysis/pipeline/test_config_defaults.py checks it). To change the job,
# pass an overlay (`--configfile my.yaml`) rather than editing this file.

plant: crawler            # simulator: crawler (FE), swimmer (analytic three-link stand-in) or hydrogel (one FE gel)
seed: 20261214            # run seed; iteration k samples from (seed, k, role, simulation index)
cache_dir: cache          # content-addressed simulation cache shared by every run (global only)
active_runs: []           # runs to execute; [] = every entry of `runs` (global only)

runs:                     # named runs; each deep-merges its overrides onto the keys below
  main: {}                # the default run: the base settings unchanged

waveform:
  parameterisation: six         # six (T_low, t_cool, eta_cool, T_high, t_heat, eta_heat) or symmetric
                                #   (T_low, T_high, t_cycle, eta_ramp)

sampling:
  train_simulations: 10         # simulations fitted per iteration
  test_simulations: 2           # held-out simulations per iteration (metrics only)
  cycles_per_simulation: 10     # perturbed cycles per simulation, each drawn uniformly from the box
  warmup_cycles: 1              # leading cycles at the box centre, never fitted

optimisation:
  lambda_percent_per_h: 0.05    # F = dx - lambda t_cycle: penalty on cycle time, %BL per hour
  iterations: 4                 # iterations: the full box, then three shrinks
  shrink_factor: 0.65           # new box width / old box width per parameter, in (0, 1)
