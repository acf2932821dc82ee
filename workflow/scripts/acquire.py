import sys

from analysis.optimise.objective import Objective
from analysis.pipeline.steps import log_to
from analysis.pipeline.steps.acquire import write_acquisition

log_to(snakemake.log[0])
p = snakemake.params
doc = write_acquisition(snakemake.input.model, snakemake.input.box, list(snakemake.input.verified),
                        Objective.from_mapping(p.objective), p.prior, p.prediction_cycles, p.waveform, p.schedule_cycles,
                        p.seed, snakemake.output.proposal, snakemake.output.schedule, region=p.region,
                        pending=list(snakemake.input.pending), sampled=list(snakemake.input.sampled))
# One console line per acquisition (the profile keeps Snakemake's per-job output quiet).
w = snakemake.wildcards
print(f"run {w.run} iteration {int(w.iter) + 1}: acquisition {int(w.sim[3:]) + 1}/{p.acquisitions} proposed "
      f"(expected improvement {doc.expected_improvement:.3g} over the best verified F {doc.best_F:.4f})",
      file=sys.stderr, flush=True)
