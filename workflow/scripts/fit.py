from analysis.steps import fit_iteration, log_to

log_to(snakemake.log[0])
fit_iteration(list(snakemake.input.train), list(snakemake.input.test), snakemake.params.model,
              snakemake.output.model, snakemake.output.metrics, workers=snakemake.threads)
