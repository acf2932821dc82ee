# acquire_trust.yaml (one iteration, then 40 trust-region acquisitions on a zero-mean GP) with the sampled
# simulations' cycles as a second, noisy source of the process (optimisation.acquisition_sampled_cycles).
optimisation:
  iterations: 1
  acquisitions: 40
  acquisition_prior: none
  acquisition_region: trust_region
  acquisition_sampled_cycles: true
