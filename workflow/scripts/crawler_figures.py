from analysis.pipeline.steps import log_to
from analysis.pipeline.steps.plots import write_crawler_figures

log_to(snakemake.log[0])
write_crawler_figures(snakemake.input.summary, list(snakemake.input.records), dict(snakemake.output.items()))
