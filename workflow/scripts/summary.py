from analysis.pipeline import log_to, write_run_summary

log_to(snakemake.log[0])
write_run_summary(snakemake.params.run, list(snakemake.input.features), list(snakemake.input.notes),
                  list(snakemake.input.metrics), snakemake.output.json, snakemake.output.md)
