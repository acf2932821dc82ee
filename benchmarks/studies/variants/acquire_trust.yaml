# The loop's one iteration, then 40 acquisitions on a plain GP of the verified F, each looked for in a trust
# region around the best verified cycle (300 cycles on the swimmer).
optimisation:
  iterations: 1
  acquisitions: 40
  acquisition_prior: none
  acquisition_region: trust_region
