# acquire_trust.yaml with the acquisitions proposed two at a time and simulated side by side (300 cycles on
# the swimmer).
optimisation:
  iterations: 1
  acquisitions: 40
  acquisition_prior: none
  acquisition_region: trust_region
  acquisition_batch: 2
