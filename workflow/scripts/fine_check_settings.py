from analysis.pipeline.steps import log_to
from analysis.pipeline.steps.fine_check import write_fine_settings

log_to(snakemake.log[0])
write_fine_settings(snakemake.params.settings, snakemake.output[0])
