# The crawler main job: config/config.yaml's budget (the dissertation's: 10 training and 2 held-out
# simulations of 10 cycles per iteration, 4 iterations, 35 % shrink) on the default FE crawler
# (fea/plants/crawler.py, docs/crawler.md) with the six-parameter waveform:
#   snakemake --workflow-profile workflow/profiles/default --configfile config/crawler.yaml
# It merges onto config/config.yaml. About 2 h on 2 cores today (48 + 5 simulations, 11 and 4 cycles,
# about 25 s of CPU per default cycle); it becomes the default main job once the crawler meets the
# issue's speed target (45 min for the whole job). The crawler section takes any key of
# `python -m analysis schema`'s crawler part; the defaults are the design study's pick.
plant: crawler
waveform:
  parameterisation: six
crawler: {}
# The crawler's actuator is nonlinear in the temperature and fast when it deswells, so the first-order
# actuator model explains a quarter of the shape-rate variation (Gamma 0.27 on iteration 0's held-out
# simulations); second-order input terms with the input rate, in wider windows with finer smoothing,
# explain 0.64 there and on the first shrunk box (chosen by cross-validation on the training simulations
# of both: python benchmarks/actuator_terms.py results/main/iter0/features; docs/model.md, "The actuator
# model on the crawler").
model:
  actuator_input_order: 2
  actuator_input_rate: true
  window_width: 4.0
  coefficient_order: 23
