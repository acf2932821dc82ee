# The loop's one iteration, then 40 acquisitions on a GP whose prior mean is the chained model scaled to the verified F (300 cycles on the swimmer).
optimisation:
  iterations: 1
  acquisitions: 40
  acquisition_prior: scaled_model
