# gelcrawl workflow: the table of contents. Rules live in workflow/rules/.
#
#   snakemake --workflow-profile workflow/profiles/default            # main job
#   snakemake ... --configfile config/sweep.example.yaml              # a sweep
#
# The config is validated against workflow/schemas/config.schema.yaml (and
# checked semantically) here, before any rule is defined or any job runs.
import sys

from analysis.config import resolve_runs


configfile: "config/config.yaml"


RUNS = resolve_runs(config)
PYTHON = sys.executable


include: "workflow/rules/common.smk"
include: "workflow/rules/sample.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/features.smk"
include: "workflow/rules/fit.smk"
include: "workflow/rules/optimise.smk"
include: "workflow/rules/plots.smk"
include: "workflow/rules/summary.smk"


report: "workflow/report/workflow.rst"


rule all:
    input:
        expand("results/{run}/summary.json", run=RUNS),
        expand("results/{run}/summary.md", run=RUNS),
        expand("results/{run}/plots/{plot}.png", run=RUNS, plot=PLOTS),
        "results/sweep_summary.json",
    default_target: True
