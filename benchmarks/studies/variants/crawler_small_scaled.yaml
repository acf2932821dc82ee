# A small first design (4 training + 1 test simulations: 55 cycles), its optimum and centre verified, then
# acquisitions on a GP whose prior mean is the chained model scaled to the verified F, to the end of a 550-cycle budget (547 cycles).
sampling:
  train_simulations: 4
  test_simulations: 1
optimisation:
  iterations: 1
  acquisitions: 121
  acquisition_prior: scaled_model
model:
  input_order_folds: 4  # folds of whole training simulations: at most 4 of them
