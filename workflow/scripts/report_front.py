from analysis.pipeline.steps import log_to
from analysis.pipeline.steps.summary import write_report_front

log_to(snakemake.log[0])
write_report_front(list(snakemake.input.summaries), snakemake.input.description, snakemake.output[0])
