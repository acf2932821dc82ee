from analysis.pipeline.steps import log_to
from analysis.pipeline.steps.summary import write_sweep_summary

log_to(snakemake.log[0])
write_sweep_summary(list(snakemake.input), snakemake.output.json, snakemake.output.md,
                    snakemake.output.html)
