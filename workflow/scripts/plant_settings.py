from analysis.steps import log_to, write_plant_settings

log_to(snakemake.log[0])
write_plant_settings(snakemake.params.settings, snakemake.output[0])
