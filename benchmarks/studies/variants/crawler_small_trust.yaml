# A small first design (4 training + 1 test simulations: 55 cycles), its optimum and centre verified, then
# acquisitions on a plain GP of the verified F, each looked for in a trust region around the best verified
# cycle, to the end of a 550-cycle budget (547 cycles).
sampling:
  train_simulations: 4
  test_simulations: 1
optimisation:
  iterations: 1
  acquisitions: 121
  acquisition_prior: none
  acquisition_region: trust_region
model:
  input_order_folds: 4  # folds of whole training simulations: at most 4 of them
