from analysis.loop import write_verification
from analysis.pipeline import log_to

log_to(snakemake.log[0])
features = list(snakemake.input.features)
write_verification(snakemake.input.optimum, features[0], snakemake.params.optimisation, snakemake.params.waveform,
                   snakemake.output[0], centre_features=features[1] if len(features) > 1 else None)
