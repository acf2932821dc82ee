from analysis.pipeline.steps import log_to
from analysis.pipeline.steps.verify import write_periodic_schedule

log_to(snakemake.log[0])
write_periodic_schedule(snakemake.wildcards.which, snakemake.input[0], snakemake.params.waveform,
                        snakemake.params.warmup, snakemake.params.cycles, snakemake.output[0])
