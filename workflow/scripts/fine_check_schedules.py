from analysis.pipeline.steps import log_to
from analysis.pipeline.steps.fine_check import write_fine_schedules

log_to(snakemake.log[0])
p, o = snakemake.params, snakemake.output
write_fine_schedules(list(snakemake.input.verifications), snakemake.input.first_box, p.waveform, p.warmup, p.cycles,
                     o.final, o.centre, o.choice)
