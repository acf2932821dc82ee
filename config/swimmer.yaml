# The analytic swimmer on the default budget (config/config.yaml), about a minute and a half on 2 cores:
#   snakemake --workflow-profile workflow/profiles/default --configfile config/swimmer.yaml
# The three-link viscous swimmer with sluggish joints (fea/plants/swimmer.py) has a known ground truth
# (python -m benchmarks.studies.verify_swimmer_model), and the dissertation's first-order model fits it:
# the symmetric four-parameter waveform, first-order actuator terms, no trust region.
plant: swimmer
waveform:
  parameterisation: symmetric
model:
  window_width: 2.0
  coefficient_order: 16
  actuator_input_order: 1
  actuator_input_rate: false
  pool_iterations: false
optimisation:
  trust_radius: null
