from analysis.pipeline import log_to, write_box

log_to(snakemake.log[0])
write_box(snakemake.params.waveform, int(snakemake.wildcards.iter), snakemake.output[0])
