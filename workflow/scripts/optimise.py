from analysis.optimise.objective import Objective
from analysis.pipeline.steps import log_to
from analysis.pipeline.steps.optimise import write_optimum

log_to(snakemake.log[0])
write_optimum(snakemake.input.model, snakemake.input.box, list(snakemake.input.train), list(snakemake.input.test),
              snakemake.params.optimisation, Objective.from_mapping(snakemake.params.objective),
              snakemake.params.initial_temperature_C, snakemake.params.seed, int(snakemake.wildcards.iter),
              snakemake.output[0], workers=snakemake.threads)
