from analysis.loop import write_periodic_schedule
from analysis.pipeline import log_to

log_to(snakemake.log[0])
write_periodic_schedule(snakemake.wildcards.which, snakemake.input[0], snakemake.params.waveform,
                        snakemake.params.warmup, snakemake.params.cycles, snakemake.output[0])
