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
# The order that holds depends on the box, so it is chosen per iteration by 5-fold cross-validation over
# the training simulations (max of min(CV Gamma r_dot, CV chained Gamma xi)): order 4 on iteration 0
# (CV 0.739 / 0.512; held out 0.762 / 0.542, where a fixed order 2 gave 0.635 / 0.479) and order 2 on the
# first shrunk box (CV 0.631 / 0.492; order 4 there: 0.429 / 0.329) (docs/model.md, "The input order
# chosen per iteration"; python benchmarks/model_input_order.py results/main/iterN/features).
model:
  actuator_input_order: [2, 3, 4]
  input_order_folds: 5
  actuator_input_rate: true
  window_width: 4.0
  coefficient_order: 23
# Without a trust region iteration 0's optimum sat on four bounds, far from the sampled cycles (1.27 x the
# median distance of a training cycle to the others), and its predicted dx was 44 % too high (2.69 against
# 1.86 %BL verified); the box centre, inside the data, was predicted within 1 %. Candidates stay within the
# typical training cycle's distance of the data: there the same order-2 model's optimum verified within 5 %
# (dx 2.10 predicted, 2.00 verified; F 1.72 / 1.62). At 1.2 the order-4 model's optimum missed by 16 %
# (dx 2.99 / 2.59) and the order-2 model's returned next to its 44 % miss
# (docs/model.md, "The optimiser's trust region"; python benchmarks/optimiser_trust.py results/main/iter0).
optimisation:
  trust_radius: 1.0
  trust_bandwidth: 0.2
