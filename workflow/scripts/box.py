from analysis.pipeline.steps import log_to
from analysis.pipeline.steps.box import write_iteration_box

log_to(snakemake.log[0])
write_iteration_box(snakemake.params.waveform, int(snakemake.wildcards.iter), snakemake.output[0],
                    previous_box=snakemake.input.get("box"), previous_optimum=snakemake.input.get("optimum"),
                    previous_verified=list(snakemake.input.get("verified", [])), objective=snakemake.params.objective,
                    shrink_factor=snakemake.params.shrink_factor)
