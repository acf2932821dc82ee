from analysis.pipeline.layout import RunLayout
from analysis.pipeline.steps import log_to
from analysis.pipeline.steps.fit import fit_adaptive_iteration

log_to(snakemake.log[0])
fit_adaptive_iteration(snakemake.params.run, RunLayout.of(snakemake.wildcards.run), int(snakemake.wildcards.iter))
