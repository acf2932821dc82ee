from analysis.optimise.objective import Objective
from analysis.pipeline.steps import log_to
from analysis.pipeline.steps.summary import write_run_summary

log_to(snakemake.log[0])
i = snakemake.input
write_run_summary(snakemake.params.run, Objective.from_mapping(snakemake.params.objective), list(i.features),
                  list(i.notes), list(i.metrics), list(i.boxes), list(i.optima), list(i.verifications),
                  snakemake.output.json, snakemake.output.md, snakemake.output.html,
                  fine_check=i.fine_check[0] if i.fine_check else None)
