import sys

from analysis.optimise.objective import Objective
from analysis.pipeline.steps import log_to
from analysis.pipeline.steps.verify import progress_line, write_verification

log_to(snakemake.log[0])
features = list(snakemake.input.features)
write_verification(snakemake.input.optimum, features[0], Objective.from_mapping(snakemake.params.objective),
                   snakemake.output[0], centre_features=features[1] if snakemake.wildcards.iter == "0" else None,
                   acquisitions=list(zip(snakemake.input.acquisitions, snakemake.input.acquired)))
# The one console line per iteration (the profile keeps Snakemake's per-job output quiet).
line = progress_line(snakemake.wildcards.run, int(snakemake.wildcards.iter), snakemake.params.iterations,
                     list(snakemake.input.notes), list(snakemake.input.earlier) + [snakemake.output[0]],
                     snakemake.params.total_simulations)
print(line, file=sys.stderr, flush=True)
