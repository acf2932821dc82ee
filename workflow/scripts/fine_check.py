from analysis.optimise.objective import Objective
from analysis.pipeline.steps import log_to
from analysis.pipeline.steps.fine_check import write_fine_check

log_to(snakemake.log[0])
i, p = snakemake.input, snakemake.params
write_fine_check(list(i.verifications), i.first_box, list(i.final), list(i.centre), Objective.from_mapping(p.objective),
                 p.levels, p.ratio, snakemake.output[0])
