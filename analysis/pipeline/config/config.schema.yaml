$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  gelcrawl workflow configuration. Every key has a default; unknown keys are
  rejected. Each entry of `runs` deep-merges its overrides onto the base keys
  (everything except cache_dir, active_runs and runs) and is validated again.
  Every number has a lower and an upper bound, each with its reason in the
  key's description. An integer key takes integers only: 2.0 is rejected
  (write 2). Beyond this schema, analysis/pipeline/config/checks.py checks (before any job):
  every number finite (no .nan or .inf); every range [low, high] with low <
  high; T_low's full range below T_high's; model.window_width <= n_windows and
  coefficient_order <= (n_windows - 1) / 2; an output grid with at least
  2 K + 1 samples in the shortest cycle for the Fourier orders K
  (model.limit_cycle_order, features.phaser_order with phase: phaser);
  simulations inside the schedule bounds of fea/core/schedule.py (duration,
  output points); and each simulation's estimated mesh unknowns and peak
  memory within `limits` (fea/core/resources.py). Note that YAML 1.1 reads
  1.0e6 as a string: write 1.0e+6.

  The plant keys are not written here: analysis.pipeline.config.load_schema adds the
  `plant` enum and one section per plant of fea/plants/registry.py (swimmer,
  hydrogel, crawler), each generated from the plant's settings dataclass
  (fields, types, bounds, defaults, docs), so a new setting is a config key
  at once; and the `limits` section (max_dofs, max_memory_gib), generated
  from fea/core/resources.py. `python -m analysis schema` prints the whole
  schema.
type: object
additionalProperties: false
properties:
  plant:
    description: >
      Simulator used for every simulation of a run: crawler (the finite-element hydrogel crawler,
      fea/plants/crawler.py), swimmer (the analytic three-link stand-in, fea/plants/swimmer.py;
      config/swimmer.yaml selects it with its model) or hydrogel (one finite-element gel test
      problem, fea/plants/hydrogel.py). Its values are the plants of fea/plants/registry.py (the
      enum is added at load time).
    type: string
    default: crawler
  seed:
    description: "Run seed; the samples of iteration k are drawn from (seed, k, role, simulation index). In [0, 2^53 - 1]: numpy's SeedSequence takes non-negative integers, and 2^53 - 1 is the largest every JSON reader keeps exactly (the resolved config and the samples are JSON)."
    type: integer
    minimum: 0
    maximum: 9007199254740991
    default: 20261214
  cache_dir:
    description: Folder of the content-addressed simulation cache, shared by all runs (global only).
    type: string
    minLength: 1
    default: cache
  active_runs:
    description: Names of the runs to execute; an empty list executes every entry of `runs` (global only).
    type: array
    items: {type: string}
    default: []
  runs:
    description: Named runs, each an independent optimisation; the value holds overrides of the base keys.
    type: object
    propertyNames: {pattern: "^[A-Za-z0-9][A-Za-z0-9_-]*$"}
    additionalProperties:
      type: [object, "null"]
    default: {main: {}}
  waveform:
    description: The temperature cycle parameterisation and its ranges.
    type: object
    additionalProperties: false
    default: {}
    properties:
      parameterisation:
        description: "six (T_low, t_cool, eta_cool, T_high, t_heat, eta_heat) or symmetric (T_low, T_high, t_cycle, eta_ramp)."
        type: string
        enum: [six, symmetric]
        default: six
      initial_temperature_C:
        description: Bath temperature at time 0, degC (the as-cured state is at T_cure = 50 C); inside the liquid bath, 0-100 C.
        type: number
        minimum: 0
        maximum: 100
        default: 50.0
      full_ranges:
        description: "Full range [low, high] of every parameter, in degC, h or ramp fraction; boxes never leave it."
        type: object
        additionalProperties: false
        default: {}
        properties:
          T_low: {description: "cooling target, degC, inside the bath (0-100 C) and below T_high's range", $ref: "#/$defs/temperature_range", default: [20.0, 41.0]}
          t_cool: {description: "cooling half-cycle, h, in [0.025, 100] h (see $defs/half_cycle_range)", $ref: "#/$defs/half_cycle_range", default: [2.0, 8.0]}
          eta_cool: {description: "cooling ramp fraction, in [1/32, 1] (see $defs/fraction_range)", $ref: "#/$defs/fraction_range", default: [0.03125, 1.0]}
          T_high: {description: "heating target, degC, inside the bath (0-100 C)", $ref: "#/$defs/temperature_range", default: [45.0, 65.0]}
          t_heat: {description: "heating half-cycle, h, in [0.025, 100] h (see $defs/half_cycle_range)", $ref: "#/$defs/half_cycle_range", default: [0.5, 3.0]}
          eta_heat: {description: "heating ramp fraction, in [1/32, 1] (see $defs/fraction_range)", $ref: "#/$defs/fraction_range", default: [0.03125, 1.0]}
          t_cycle: {description: "symmetric case: cycle time, h, in [0.05, 200] h (two half-cycles, see $defs/cycle_range)", $ref: "#/$defs/cycle_range", default: [2.0, 8.0]}
          eta_ramp: {description: "symmetric case: ramp fraction of each half, in [1/32, 1] (see $defs/fraction_range)", $ref: "#/$defs/fraction_range", default: [0.03125, 1.0]}
      initial_box:
        description: "Iteration-0 box per parameter; a parameter left out uses its full range. Must lie inside full_ranges."
        type: object
        additionalProperties: false
        default: {}
        properties:
          T_low: {$ref: "#/$defs/temperature_range"}
          t_cool: {$ref: "#/$defs/half_cycle_range"}
          eta_cool: {$ref: "#/$defs/fraction_range"}
          T_high: {$ref: "#/$defs/temperature_range"}
          t_heat: {$ref: "#/$defs/half_cycle_range"}
          eta_heat: {$ref: "#/$defs/fraction_range"}
          t_cycle: {$ref: "#/$defs/cycle_range"}
          eta_ramp: {$ref: "#/$defs/fraction_range"}
  sampling:
    description: Simulation budget of every iteration.
    type: object
    additionalProperties: false
    default: {}
    properties:
      train_simulations:
        description: "Simulations used for fitting, in [1, 1000]: at least one to fit on; 1000 per iteration is weeks of FE simulations."
        type: integer
        minimum: 1
        maximum: 1000
        default: 10
      test_simulations:
        description: "Held-out simulations, never fitted, used for the metrics, in [1, 1000]: at least one to score on; 1000 as train_simulations."
        type: integer
        minimum: 1
        maximum: 1000
        default: 2
      cycles_per_simulation:
        description: "Perturbed cycles per simulation after the warm-up, each drawn uniformly from the box, in [1, 1000] (the schedule's duration is bounded too, fea/core/schedule.py)."
        type: integer
        minimum: 1
        maximum: 1000
        default: 10
      warmup_cycles:
        description: "Leading cycles at the box centre, excluded from fitting (the body starts as cured), in [0, 100]: the gels settle to a periodic state in a few cycles."
        type: integer
        minimum: 0
        maximum: 100
        default: 1
      stop_at_gamma:
        description: >
          Gamma-gated sampling (off when null): an iteration simulates its planned training
          simulations in order and plans no more once the online Gamma (eq. 2.6) of both adaptive
          models, over the iteration's cycles so far, reaches this value, after at least
          gate_min_cycles cycles. Needs model.estimator rls; the workflow's checkpoint fit_adaptive
          streams the simulations (analysis/pipeline/steps/fit.py, docs/adaptive.md).
          In (0, 1]: Gamma is a coefficient of determination, at most 1.
        type: [number, "null"]
        exclusiveMinimum: 0
        maximum: 1
        default: null
      gate_min_cycles:
        description: "Fewest training cycles (after the warm-ups) an iteration samples before the Gamma gate may stop it, in [1, 100000] (100000 cycles never stop in any budget)."
        type: integer
        minimum: 1
        maximum: 100000
        default: 5
  features:
    description: Feature extraction from each record (analysis/features/extract.py, analysis/features/smoothing.py).
    type: object
    additionalProperties: false
    default: {}
    properties:
      cutoff_harmonics:
        description: "Low-pass cutoff before differentiating, in harmonics of the simulation's shortest cycle, in [1, 1000]: below one harmonic the filter removes the cycle itself; at 1000 it passes features of a thousandth of a cycle, finer than the output grid resolves (a cutoff at or above the grid's Nyquist frequency filters nothing)."
        type: number
        minimum: 1
        maximum: 1000
        default: 48.0
      filter_order:
        description: "Butterworth order of one pass of the zero-phase filter, in [1, 10]: above 10 the poles crowd the unit circle and the steeper edge only rings."
        type: integer
        minimum: 1
        maximum: 10
        default: 4
      phase:
        description: "Phase of each sample: input (input timing, exact for a known input) or phaser (data-driven, aligned to the input phase by a constant offset)."
        type: string
        enum: [input, phaser]
        default: input
      phaser_order:
        description: "Fourier order of the Phaser protophase correction, in [1, 1000]: at least the fundamental; at most 1000 harmonics (the output grid must give 2 K + 1 samples per cycle, checked)."
        type: integer
        minimum: 1
        maximum: 1000
        default: 10
  model:
    description: Chained data-driven model (analysis/model/local.py, analysis/model/chained.py).
    type: object
    additionalProperties: false
    default: {}
    properties:
      n_windows:
        description: "Number of equally spaced phase windows, in [3, 10000]: three resolve a cycle's phase at all; 10000 exceed the samples of a cycle on any usual grid."
        type: integer
        minimum: 3
        maximum: 10000
        default: 48
      window_width:
        description: "Full width of each window in window spacings (> 1 overlaps neighbours), in [1, n_windows] (checked in analysis/pipeline/config/checks.py; the schema's bound is n_windows' largest, 10000): narrower windows leave phases without data, and a window of n_windows spacings is the whole cycle. The default 4 suits the crawler's fast deswelling; config/swimmer.yaml sets 2."
        type: number
        minimum: 1
        maximum: 10000
        default: 4.0
      coefficient_order:
        description: "Fourier order of the smoothing of every coefficient across phase, in [0, (n_windows - 1) / 2] (checked in analysis/pipeline/config/checks.py; the schema's bound is that of n_windows' largest, 4999): 0 is constant coefficients, and above (n_windows - 1) / 2 the windows cannot determine the harmonics. The default 23 is the largest for 48 windows; config/swimmer.yaml sets 16."
        type: integer
        minimum: 0
        maximum: 4999
        default: 23
      limit_cycle_order:
        description: "Fourier order of the phase-averaged shape and input, in [1, 1000]: at least the fundamental; the output grid must give 2 K + 1 samples per cycle (checked)."
        type: integer
        minimum: 1
        maximum: 1000
        default: 10
      alphas:
        description: "Ridge penalties tried by grouped cross-validation (on standardised regressors), each in [0, 1e12]: 0 is least squares, and above 1e12 (against unit-variance regressors) every coefficient is zero to double precision."
        type: array
        items: {type: number, minimum: 0, maximum: 1.0e+12}
        minItems: 1
        default: [1.0e-8, 1.0e-6, 1.0e-4, 1.0e-3, 1.0e-2, 1.0e-1, 1.0, 10.0, 100.0]
      cv_folds:
        description: "Cross-validation folds; a cycle is never split across folds. In [2, 1000]: two folds to hold one out, and at most the training cycles (checked)."
        type: integer
        minimum: 2
        maximum: 1000
        default: 10
      actuator_input_order:
        description: "Total order of the actuator model's input terms (analysis/model/input_terms.py): 1 is the dissertation's first-order model (eq. 4.6); higher orders replace its E_u du by a polynomial in the input (and, with actuator_input_rate, the input rate times powers of the input); the shape term stays E_r dr. An integer fixes the order; a list of at least 2 distinct orders (e.g. [2, 3, 4]) is a set of candidates, chosen per iteration by input_order_folds-fold cross-validation over whole training simulations: the order with the highest min(mean CV Gamma r_dot, mean CV chained Gamma xi) wins, ties to the lower order (analysis/model/order_selection.py); metrics.json records the CV table and the choice under input_order_selection. Batch estimator only. The default [2, 3, 4] is the crawler's (docs/model.md, 'The actuator model on the crawler'); config/swimmer.yaml sets 1. Each order in [1, 4]: above 4 the polynomial's terms outnumber what a window's samples determine (analysis/model/input_terms.py)."
        type: [integer, array]
        minimum: 1
        maximum: 4
        items: {type: integer, minimum: 1, maximum: 4}
        minItems: 2
        uniqueItems: true
        default: [2, 3, 4]
      input_order_folds:
        description: "Folds of whole training simulations for the cross-validated choice of actuator_input_order (used only when it is a list), in [2, sampling.train_simulations] (checked; the schema's bound is train_simulations' largest, 1000); the simulations are split in order (numpy array_split), so the choice is deterministic."
        type: integer
        minimum: 2
        maximum: 1000
        default: 5
      pool_iterations:
        description: "Batch estimator: fit iteration k's model on the training simulations of iterations 0, 1, ..., k together (each shrunk box lies inside the earlier, wider ones, so their simulations add data around the new box instead of leaving the model to extrapolate from the new box alone); false fits on iteration k's training simulations only. The order CV (actuator_input_order a list) then folds over all pooled simulations; the held-out score, the best sampled cycle and the trust region stay on iteration k's own simulations. The default pools: fitted on a shrunk box alone, the crawler's model extrapolates from that box's few cycles; config/swimmer.yaml sets false. The adaptive (rls) estimator carries its model across iterations and rejects true."
        type: boolean
        default: true
      order_search_jobs:
        description: "Processes that fit the folds of the order search (actuator_input_order a list) side by side. A fold fitted in a worker process can differ from one fitted here in the last bits (see optimisation.parallel_starts), which could tip a near tie between orders; so the default 1 fits the folds one after the other. The fit rule asks Snakemake for this many threads (lowered to --cores). In [1, 1000]: 1000 processes are beyond any single host."
        type: integer
        minimum: 1
        maximum: 1000
        default: 1
      actuator_input_rate:
        description: "Whether the input rate u_dot (K/s) is an input variable of the actuator model besides u: a fast actuator (the crawler's deswelling takes minutes, its heating ramps hours) follows the ramp, so its shape rate is set by u_dot. The default true is the crawler's; config/swimmer.yaml sets false. Batch estimator only."
        type: boolean
        default: true
      locomotion_form:
        description: "kinematic (C and B derived from the connection, as in the dissertation) or free (all terms fitted)."
        type: string
        enum: [kinematic, free]
        default: kinematic
      steps_per_cycle:
        description: "RK4 steps per cycle of the chained prediction (even), in [4, 100000]: four steps resolve a cycle at all; beyond 100000 the prediction costs more than any error it removes."
        type: integer
        minimum: 4
        maximum: 100000
        multipleOf: 2
        default: 120
      estimator:
        description: "batch (ridge fit per phase window, analysis/model/local.py) or rls (one recursive least-squares filter per phase window and output, updated with every sample, analysis/model/adaptive.py)."
        type: string
        enum: [batch, rls]
        default: batch
      lambda_rls:
        description: "rls: forgetting factor of every filter, in (0, 1] (a weight per update: 1 never forgets, and a factor above 1 would grow old samples); 0.99 weighs a sample 100 window visits old by 1/e."
        type: number
        exclusiveMinimum: 0
        maximum: 1
        default: 0.99
      lambda_gamma:
        description: "rls: forgetting factor of the online Gamma (eq. 2.6), per sample, in (0, 1] (a weight per sample: 1 never forgets, above 1 old samples would grow)."
        type: number
        exclusiveMinimum: 0
        maximum: 1
        default: 0.999
      rebase:
        description: "rls, between iterations (analysis/pipeline/steps/fit.py): move each window's expansion to the nominal gait the model predicts for the new box centre: exact (re-expand the polynomial, predictions unchanged), zeroth (eq. 2.8: only the intercept, which leaves the slopes expanded about the old gait; docs/adaptive.md) or none (keep the first nominal gait)."
        type: string
        enum: [exact, zeroth, none]
        default: exact
      initial_covariance:
        description: "rls: delta of the initial covariance delta I, on regressors and targets scaled to unit RMS, in (0, 1e12]: 1 / delta acts as a ridge penalty (> 0), and above 1e12 the first updates of the covariance lose every digit in double precision."
        type: number
        exclusiveMinimum: 0
        maximum: 1.0e+12
        default: 100.0
      rls_samples_per_cycle:
        description: "rls: the data sampling rate in phase that feeds the filters: null (every sample of the record updates them, as many per cycle as its output grid gives) or N, an integer in [n_windows, 100000]: each cycle is resampled at the N phases 2 pi (j + 1/2) / N before it updates the filters, so a window of width w gets N w / n_windows updates per cycle (N a multiple of n_windows) and the memory is 1 / (1 - lambda_rls^(N w / n_windows)) cycles whatever the cycle's duration. The default 480 (10 per window spacing) gives 20 updates per window and cycle, so lambda_rls 0.99 forgets with an e-folding time of 5 cycles (docs/adaptive.md). The batch estimator ignores it. The schema's bounds [1, 100000]: n_windows is checked as the lower one; 100000 phases a cycle are beyond any record's samples."
        type: [integer, "null"]
        minimum: 1
        maximum: 100000
        default: 480
      phase_bins:
        description: "Phase bins of the per-phase error report, in [1, 10000]: one bin is the cycle's mean; 10000 exceed a cycle's samples."
        type: integer
        minimum: 1
        maximum: 10000
        default: 24
  optimisation:
    description: The shrinking-box optimisation loop (analysis/optimise/slsqp.py; the iterations are the workflow's rules).
    type: object
    additionalProperties: false
    default: {}
    properties:
      lambda_percent_per_h:
        description: "Penalty lambda on cycle time in F = dx - lambda t_cycle, % body length per hour, in [0, 100]: 0 is no penalty; at 100 % per hour a cycle of hours costs far more than any crawl (the crawler moves about 1 % of its length a cycle), so F is then the cycle time alone."
        type: number
        minimum: 0
        maximum: 100
        default: 0.05
      iterations:
        description: "Iterations of sample-simulate-fit-optimise; the first uses the initial box, each later one a shrunk box. In [1, 100]: at shrink 0.65, 100 iterations shrink a box by 1e-19, below double precision."
        type: integer
        minimum: 1
        maximum: 100
        default: 4
      shrink_factor:
        description: "New box width over old box width, per parameter, in (0, 1) (0 would be a point and 1 no shrink); 0.65 shrinks by 35 %."
        type: number
        exclusiveMinimum: 0
        exclusiveMaximum: 1
        default: 0.65
      random_starts:
        description: "Quasi-random (scrambled Halton) SLSQP starts, besides the box centre and the best sampled cycle, in [0, 1000] (1000 starts cover a six-dimensional box more densely than its training cycles)."
        type: integer
        minimum: 0
        maximum: 1000
        default: 4
      fd_step:
        description: "Finite-difference step of the gradient, as a fraction of the box width, in [1e-8, 0.5): below the square root of double precision, 1e-8, a forward difference is round-off; half the box or more is no derivative."
        type: number
        minimum: 1.0e-8
        exclusiveMaximum: 0.5
        default: 0.01
      prediction_cycles:
        description: "Cycles the model predicts per candidate (the first is a transient, excluded), in [2, 1000]: one transient and at least one scored cycle."
        type: integer
        minimum: 2
        maximum: 1000
        default: 4
      acquisitions:
        description: "Cycles verified per iteration after its optimum, one after the other: each is the point of the iteration's box with the highest expected improvement over the best verified F so far, on a Gaussian process of the verified F of every periodic verification run in the box (optimum, centre, earlier acquisitions) whose prior mean is set by acquisition_prior. Each costs warmup_cycles + verify_cycles. In [0, 1000]; 0: only the optimum (and the iteration-0 centre) is verified."
        type: integer
        minimum: 0
        maximum: 1000
        default: 0
      acquisition_prior:
        description: "Prior mean of the acquisitions' Gaussian process: model (the iteration's chained model predicts F; the process learns the model's error), scaled_model (a + b times the model's F, a and b >= 0 fitted to the verified F by least squares from 3 verified cycles on: for a model with the right landscape at the wrong size) or none (zero: the process learns F itself, as plain Bayesian optimisation)."
        enum: [model, scaled_model, none]
        default: model
      acquisition_region:
        description: "Where each acquisition is looked for: box (anywhere in the iteration's box) or trust_region (a rectangle of the box around the best verified cycle, its edge doubled after 3 successive improvements and halved after max(4, parameters) successive failures, each edge in proportion to the process's length scale; a pure function of the verified F in the order they ran)."
        enum: [box, trust_region]
        default: box
      acquisition_batch:
        description: "Acquisitions proposed together, whose simulations then run side by side (on as many cores): within a batch each proposal treats the earlier ones as verified at the Gaussian process's mean there (the kriging believer), so they spread out. In [1, 16]; 1: one after the other."
        type: integer
        minimum: 1
        maximum: 16
        default: 1
      acquisition_sampled_cycles:
        description: "Whether the acquisitions' Gaussian process also takes every cycle after the warm-up of the sampled (training and test) simulations of this and earlier iterations, inside the box, as a measured F: a second source with one extra variance that its marginal likelihood chooses (a perturbed cycle starts from the state the cycle before it left, so it is not a periodic F). The incumbent and the trust region stay those of the verified cycles. false: verified cycles only."
        type: boolean
        default: false
      box_centre:
        description: "Where each later iteration's box is centred: optimum (the previous iteration's model optimum) or incumbent (the best verified cycle of all earlier iterations: optimum, centre or acquisition)."
        enum: [optimum, incumbent]
        default: optimum
      verify_cycles:
        description: "Cycles simulated after the warm-up to verify each optimum (and the iteration-0 box centre), in [1, 1000] (the schedule's duration is bounded too)."
        type: integer
        minimum: 1
        maximum: 1000
        default: 3
      parallel_starts:
        description: "Processes that run the SLSQP starts of an optimisation side by side. The starts are independent, but a start run in a worker process agrees with the same start run here only to round-off (the worker's arrays and BLAS calls differ), and each later iteration's box, centred on an earlier optimum, carries such a difference on and can amplify it. So the default 1 runs the starts one after the other, and results do not depend on the cores; the optimise rule asks Snakemake for this many threads (lowered to --cores). In [1, 1000]: 1000 processes are beyond any single host."
        type: integer
        minimum: 1
        maximum: 1000
        default: 1
      maxiter:
        description: "SLSQP iteration limit per start, in [1, 100000] (SLSQP converges in tens of iterations on these smooth models; 100000 is a limit that never binds)."
        type: integer
        minimum: 1
        maximum: 100000
        default: 100
      ftol:
        description: "SLSQP tolerance on the objective (% body length), in [1e-15, 1e-2]: below 1e-15 no step of F (about 1) can meet it in double precision; above 1e-2 SLSQP stops on differences as large as the margins it is to find, a far worse optimum."
        type: number
        minimum: 1.0e-15
        maximum: 1.0e-2
        default: 1.0e-9
      trust_radius:
        description: "Trust region of the optimiser (analysis/optimise/trust.py), off when null: every candidate must lie within this radius of the sampled training cycles, measured as the smooth soft-minimum box-normalised distance d_h (Gaussian kernel of bandwidth trust_bandwidth) and given as a multiple of the median of that distance over the training cycles themselves (each to the others); 1.0 admits cycles as close to the data as the typical training cycle. SLSQP maximises F minus an exterior penalty (analysis.optimise.slsqp.TRUST_PENALTY times the squared excess distance) and an end point just outside is pulled back onto the boundary; optimum.json records it under trust_region. The default 1.0 keeps the crawler's optimum near its data; config/swimmer.yaml sets null. In (0, 100]: a radius of 0 admits no cycle at all, and at 100 times the median spacing the region holds the whole box."
        type: [number, "null"]
        exclusiveMinimum: 0
        maximum: 100
        default: 1.0
      trust_bandwidth:
        description: "Bandwidth h of the trust region's soft-minimum distance, in box-normalised units (trust_radius only): the nearest distance as h -> 0, an average over more training cycles as h grows; 0.2 weighs about the 5 nearest of 100 cycles in six dimensions. In [1e-3, 10]: at 1e-3 of the box the soft minimum is the nearest distance already (and h^2 underflows below 1e-154); at 10, four diagonals of a six-dimensional box, it weighs every training cycle alike."
        type: number
        minimum: 1.0e-3
        maximum: 10
        default: 0.2
  fine_check:
    description: >
      A check of the run's answer on finer plant settings (for the crawler finer meshes: docs/crawler.md,
      "Mesh convergence and the fine check"): after the last iteration the final answer and the iteration-0
      box centre are simulated again, periodically as they were verified, once per level of `levels`, each
      level's settings merged onto the plant's section; summary.md shows every displacement, and with two
      levels (three nested discretisations, the run's own the coarsest) their Richardson extrapolation and
      the run's error against it. It costs two periodic runs per level and does not change the answer.
    type: object
    additionalProperties: false
    default: {levels: null, refinement_ratio: 2}
    properties:
      levels:
        description: "The finer settings, coarse to fine, each a mapping of plant settings merged onto the run's plant section (e.g. [{element_length_m: 5.0e-5, elements_per_layer: 2}]); each is validated like the plant's own and its simulations must fit `limits`. At most 3: a fourth nested crawler mesh would exceed any affordable size. null (the default): the plant's own levels (fea/plants/registry.py: for the crawler 50 um along x with 2 elements per layer, then 25 um with 4; none for the swimmer and the hydrogel, which then run no check); []: no check."
        type: [array, "null"]
        items: {type: object}
        maxItems: 3
        default: null
      refinement_ratio:
        description: "The refinement ratio between consecutive discretisations (the run's and the levels), for the Richardson extrapolation of two levels: 2 for meshes halved in each direction. In (1, 16]: a ratio of 1 is no refinement, and above 16 three nested meshes could not fit `limits`."
        type: number
        exclusiveMinimum: 1
        maximum: 16
        default: 2
$defs:
  half_cycle_range:
    description: "[low, high] of a half-cycle in hours, low < high (checked in analysis/pipeline/config/checks.py), each in [0.025, 100] h (analysis.cycle.waveforms.HALF_CYCLE_RANGE_H): a stirred bath follows a set-point change no faster than about a minute, so a half-cycle under 90 s is not a temperature the body sees; 100 h is far beyond every gel's swelling time."
    type: array
    items: {type: number, minimum: 0.025, maximum: 100}
    minItems: 2
    maxItems: 2
  cycle_range:
    description: "[low, high] of a whole cycle (two half-cycles) in hours, low < high, each in [0.05, 200] h: twice the half-cycle bounds of half_cycle_range."
    type: array
    items: {type: number, minimum: 0.05, maximum: 200}
    minItems: 2
    maxItems: 2
  fraction_range:
    description: "[low, high] of a ramp fraction of a half-cycle, low < high, each in [1/32, 1] (analysis.cycle.waveforms.ETA_MIN): 1 ramps over the whole half, and below 1/32 the ramp is a step the bath cannot follow."
    type: array
    items: {type: number, minimum: 0.03125, maximum: 1}
    minItems: 2
    maxItems: 2
  temperature_range:
    description: "[low, high] in degC inside the liquid bath, 0-100 C (water freezes below and boils above), with low < high"
    type: array
    items: {type: number, minimum: 0, maximum: 100}
    minItems: 2
    maxItems: 2
