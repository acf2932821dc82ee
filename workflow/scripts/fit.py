from analysis.pipeline.steps import log_to
from analysis.pipeline.steps.fit import fit_iteration

log_to(snakemake.log[0])
fit_iteration(list(snakemake.input.train), list(snakemake.input.test), snakemake.params.model,
              snakemake.output.model, snakemake.output.metrics, workers=snakemake.threads)
