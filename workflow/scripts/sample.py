from analysis.pipeline.steps import log_to
from analysis.pipeline.steps.sample import write_samples

log_to(snakemake.log[0])
write_samples(snakemake.input.box, snakemake.output[0], seed=snakemake.params.seed,
              sampling=snakemake.params.sampling, waveform=snakemake.params.waveform,
              iteration=int(snakemake.wildcards.iter), run=snakemake.wildcards.run)
