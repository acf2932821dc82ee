# gelcrawl workflow: the table of contents. Rules live in workflow/rules/.
#
#   snakemake --workflow-profile workflow/profiles/default            # main job
#   snakemake ... --configfile config/sweep.example.yaml              # a sweep
#
# The config is validated against analysis/pipeline/config/config.schema.yaml, whose plant
# keys come from the plant registry (analysis.pipeline.config.load_schema), and checked
# semantically here, before any rule is defined or any job runs.
import os
import sys

from analysis.pipeline.config import ConfigError, resolve_runs


configfile: "config/config.yaml"


try:
    RUNS = resolve_runs(config)
except ConfigError as exc:  # one line naming the key, not a traceback
    sys.exit(f"config error: {exc}")
PYTHON = sys.executable


# One rule file per step of the data flow (README, "Layout"): box -> sample -> simulate
# (schedule, record, features) -> fit -> optimise -> verify -> the next box; then summary, plots.
include: "workflow/rules/common.smk"
include: "workflow/rules/box.smk"
include: "workflow/rules/sample.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/fit.smk"
include: "workflow/rules/optimise.smk"
include: "workflow/rules/verify.smk"
include: "workflow/rules/acquire.smk"
include: "workflow/rules/fine_check.smk"
include: "workflow/rules/summary.smk"
include: "workflow/rules/plots.smk"


# The report's first page: each run's final optimum (results/report.rst, made by
# rule report_front) once the main job has run, else the workflow description.
REPORT_FRONT = report_front()


report: os.path.abspath(REPORT_FRONT) if os.path.exists(REPORT_FRONT) else "workflow/report/workflow.rst"


rule all:
    input:
        [layout(run).summary(ext) for run in RUNS for ext in ("json", "md", "html")],
        [layout(run).plot(plot) for run in RUNS for plot in PLOTS],
        [layout(run).plot(name) for run in RUNS if RUNS[run]["plant"] == "crawler" for name in CRAWLER_FIGURES],
        [layout(run).plot("crawler_animation", "gif") for run in RUNS if RUNS[run]["plant"] == "crawler"],
        sweep_summary("json"),
        sweep_summary("html"),
        REPORT_FRONT,
    default_target: True
