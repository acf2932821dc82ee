from analysis.loop import write_optimum
from analysis.pipeline import log_to

log_to(snakemake.log[0])
write_optimum(snakemake.input.model, snakemake.input.box, list(snakemake.input.train), list(snakemake.input.test),
              snakemake.params.optimisation, snakemake.params.waveform, snakemake.params.seed,
              int(snakemake.wildcards.iter), snakemake.output[0])
