# crawler_small_none.yaml (4 training + 1 test simulations, their optimum and centre verified, then
# acquisitions anywhere in the box on a zero-mean GP) with the sampled simulations' cycles as a second, noisy
# source of the process (optimisation.acquisition_sampled_cycles), to the end of a 550-cycle budget.
sampling:
  train_simulations: 4
  test_simulations: 1
optimisation:
  iterations: 1
  acquisitions: 121
  acquisition_prior: none
  acquisition_sampled_cycles: true
model:
  input_order_folds: 4  # folds of whole training simulations: at most 4 of them
