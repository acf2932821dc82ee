from analysis.pipeline.steps import log_to
from analysis.pipeline.steps.simulate import write_plant_settings

log_to(snakemake.log[0])
write_plant_settings(snakemake.params.settings, snakemake.output[0])
