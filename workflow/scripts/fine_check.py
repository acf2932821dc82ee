from analysis.optimise.objective import Objective
from analysis.pipeline.steps import log_to
from analysis.pipeline.steps.fine_check import write_fine_check

log_to(snakemake.log[0])
i = snakemake.input
write_fine_check(list(i.verifications), i.first_box, i.final, i.centre, Objective.from_mapping(snakemake.params.objective),
                 snakemake.params.settings, snakemake.output[0])
