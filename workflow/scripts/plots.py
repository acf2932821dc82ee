from analysis.pipeline.steps import log_to
from analysis.pipeline.steps.plots import write_plots

log_to(snakemake.log[0])
i = snakemake.input
write_plots(i.summary, list(i.metrics), list(i.models), list(i.features), i.first, list(i.optima),
            snakemake.params.full_ranges, dict(snakemake.output.items()))
