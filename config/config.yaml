# gelcrawl default configuration: the main job (`snakemake --workflow-profile workflow/profiles/default`),
# the FE hydrogel crawler (fea/plants/crawler.py, docs/crawler.md) on the dissertation's budget: 10 training
# and 2 held-out simulations of 10 cycles per iteration, 4 iterations, 35 % shrink, the six-parameter
# waveform. 26 min measured on 2 idle cores (53 simulations; about 3 s of CPU per default cycle; an hour
# on a host 2.3 times slower; README, "Measured timings").
# The analytic swimmer runs the same pipeline in a minute: add `--configfile config/swimmer.yaml`.
# Every key is described, with its default, in analysis/pipeline/config/config.schema.yaml (the plant
# sections are generated from each plant's settings: `python -m analysis schema` prints them all);
# unknown keys are rejected before any job runs.

plant: crawler            # simulator: crawler (FE, the default), swimmer (analytic three-link stand-in) or hydrogel
                          #   (one FE bilayer)
seed: 20261214            # run seed; iteration k samples from (seed, k, role, simulation index)
cache_dir: cache          # content-addressed simulation cache shared by every run (global only)
active_runs: []           # runs to execute; [] = every entry of `runs` (global only)

runs:                     # named runs; each deep-merges its overrides onto the keys below
  main: {}                # the default run: the base settings unchanged

waveform:
  parameterisation: six         # six (T_low, t_cool, eta_cool, T_high, t_heat, eta_heat) or symmetric (T_low, T_high, t_cycle, eta_ramp)
  initial_temperature_C: 50.0   # bath temperature at time 0, degC (as-cured state, T_cure = 50 C)
  full_ranges:                  # [low, high] of every parameter; no box ever leaves these
    T_low: [20.0, 41.0]         # cooling target, degC
    t_cool: [2.0, 8.0]          # cooling half-cycle, h (six)
    eta_cool: [0.03125, 1.0]    # fraction of t_cool spent ramping, in [1/32, 1] (six)
    T_high: [45.0, 65.0]        # heating target, degC
    t_heat: [0.5, 3.0]          # heating half-cycle, h (six)
    eta_heat: [0.03125, 1.0]    # fraction of t_heat spent ramping, in [1/32, 1] (six)
    t_cycle: [2.0, 8.0]         # cycle time, h (symmetric: each half is t_cycle / 2)
    eta_ramp: [0.03125, 1.0]    # ramp fraction of each half, in [1/32, 1] (symmetric)
  initial_box: {}               # iteration-0 box per parameter, e.g. {T_low: [25, 35]}; others use full_ranges

sampling:
  train_simulations: 10         # simulations fitted per iteration
  test_simulations: 2           # held-out simulations per iteration (metrics only)
  cycles_per_simulation: 10     # perturbed cycles per simulation, each drawn uniformly from the box
  warmup_cycles: 1              # leading cycles at the box centre, never fitted
  stop_at_gamma: null           # Gamma-gated sampling (needs model.estimator: rls; python -m analysis gated-loop)
  gate_min_cycles: 5            # fewest training cycles before the gate may stop an iteration

features:                       # feature extraction from every record
  cutoff_harmonics: 48.0        # low-pass cutoff before differentiating, harmonics of the shortest cycle
  filter_order: 4               # Butterworth order of one pass (run forward and backward)
  phase: input                  # input (input timing) or phaser (data-driven, offset-aligned to the input)
  phaser_order: 10              # Fourier order of the Phaser correction (phase: phaser only)

# The crawler's actuator is nonlinear in the temperature and fast when it deswells: the first-order model
# explained a quarter of the shape-rate variation on held-out data (Gamma 0.27). Input terms of higher order
# with the input rate, in wider windows with finer smoothing, explain more; the order that holds depends on
# the box, so it is chosen per iteration by 5-fold cross-validation over the training simulations: order 4
# on iteration 0 (held out 0.762 / 0.542, where a fixed order 2 gave 0.635 / 0.479), order 2 on the first
# shrunk box (docs/model.md, "The actuator model on the crawler" and "The input order chosen per iteration";
# python benchmarks/model_input_order.py results/main/iterN/features).
model:                          # chained data-driven model
  n_windows: 48                 # equally spaced phase windows
  window_width: 4.0             # window width in window spacings (> 1: windows overlap; the swimmer: 2)
  coefficient_order: 23         # Fourier order of each coefficient across phase, <= (n_windows - 1) / 2 (swimmer: 16)
  limit_cycle_order: 10         # Fourier order of the phase-averaged shape and input
  alphas: [1.0e-8, 1.0e-6, 1.0e-4, 1.0e-3, 1.0e-2, 1.0e-1, 1.0, 10.0, 100.0]  # ridge penalties for grouped CV
  cv_folds: 10                  # cross-validation folds, grouped by cycle
  actuator_input_order: [2, 3, 4]  # total order of the actuator's input terms (1: eq. 4.6, the swimmer's), or a
                                #   list of candidate orders chosen per iteration by CV over whole simulations
  input_order_folds: 5          # folds of whole training simulations for that choice (list only)
  order_search_jobs: 1          # processes fitting those folds side by side (>1: equal to round-off only)
  actuator_input_rate: true     # input rate u_dot as an actuator input (batch only; the swimmer: false)
  pool_iterations: true         # fit iteration k on the training simulations of iterations 0..k (batch only;
                                #   the swimmer: false)
  locomotion_form: kinematic    # kinematic (C, B from the connection) or free (all terms fitted)
  steps_per_cycle: 120          # RK4 steps per cycle of the chained prediction (even)
  phase_bins: 24                # phase bins of the per-phase error report
  estimator: batch              # batch (ridge per window) or rls (one RLS filter per window and output)
  lambda_rls: 0.99              # rls: forgetting factor of the filters, per update, (0, 1]
  lambda_gamma: 0.999           # rls: forgetting factor of the online Gamma, per (resampled) sample, (0, 1]
  initial_covariance: 100.0     # rls: P_0 = delta I on RMS-scaled regressors (> 0)
  # rls_samples_per_cycle: 480  # rls (schema default): each cycle resampled at 480 phases before it updates the filters
                                #   (20 updates per window and cycle; lambda_rls 0.99 forgets by 1/e in 5 cycles); null: raw samples
  rebase: exact                 # rls, gated loop: exact, zeroth (eq. 2.8) or none

optimisation:                   # shrinking-box optimisation loop
  lambda_percent_per_h: 0.05    # F = dx - lambda t_cycle: penalty on cycle time, %BL per hour (>= 0)
  iterations: 4                 # iterations: the full box, then three shrinks
  shrink_factor: 0.65           # new box width / old box width per parameter, in (0, 1)
  random_starts: 4              # quasi-random SLSQP starts besides the box centre and the best sampled cycle
  fd_step: 0.01                 # finite-difference step, fraction of the box width
  prediction_cycles: 4          # cycles predicted per candidate (the first is a transient)
  verify_cycles: 3              # simulated cycles after the warm-up to verify each optimum
  maxiter: 100                  # SLSQP iteration limit per start
  parallel_starts: 1            # processes running the starts side by side (>1: equal to round-off only,
                                #   which later iterations amplify; 1 keeps results independent of the cores)
  ftol: 1.0e-9                  # SLSQP objective tolerance
  trust_radius: 1.0             # trust region (null: off, the swimmer's): a candidate's soft-min box-normalised
                                #   distance to the training cycles <= this x the median of theirs to each other.
                                #   Without it iteration 0's optimum sat on four bounds, far from the data, and
                                #   its predicted dx was 44 % too high (docs/model.md, "The optimiser's trust
                                #   region"; python benchmarks/optimiser_trust.py results/main/iter0)
  trust_bandwidth: 0.2          # kernel bandwidth of that distance, box-normalised

limits:                         # resource limits of every simulation, checked on an estimate before any job
  max_dofs: 25000               # most unknowns of a finite-element mesh (the default crawler has 1,242)
  max_memory_gib: 1.5           # most estimated peak memory of one simulation process, GiB (docs/fea.md, "Memory")

crawler: {}                     # FE crawler settings (fea/plants/crawler.py, CrawlerSettings; `python -m analysis
                                #   schema` lists every key); the defaults are the design study's pick

swimmer:                        # analytic swimmer settings (fea/plants/swimmer.py, SwimmerSettings)
  drag_ratio: 2.0               # lateral / longitudinal drag per unit length
  joint_rate_per_h: [4.0, 1.0]  # joint relaxation rates c_1, c_2, 1/h
  gain_rad_per_C: [0.02, -0.02] # steady-state joint angle per degC, rad/C
  reference_C: 50.0             # input at which both steady-state angles are zero, degC
  output_dt_s: 120.0            # output grid spacing, s
  substeps: 4                   # RK4 pose steps per output interval
# hydrogel: {}                  # FE plant settings (fea/plants/hydrogel.py, HydrogelSettings), with plant: hydrogel
