# The run summary over all iterations, the sweep summary over all runs, and the
# report's first page (results/report.rst: each run's final optimum), which the
# Snakefile's `report:` directive uses once it exists.


rule summary:
    input:
        features=iteration_files("features"),
        notes=iteration_files("note", verification=True),
        metrics=per_iteration("metrics"),
        boxes=per_iteration("box"),
        optima=per_iteration("optimum"),
        verifications=per_iteration("verify"),
        fine_check=fine_check_input,
    output:
        json=L.summary("json"),
        md=L.summary("md"),
        html=report(L.summary("html"), caption="../report/summary.rst", category="Summary",
                    subcategory="{run}"),
    params:
        run=lambda w: {k: run_cfg(w)[k] for k in ("run", "plant", "seed")},
        objective=objective,
    log:
        L.log("summary", None),
    script:
        "../scripts/summary.py"


rule sweep_summary:
    input:
        [layout(run).summary("json") for run in RUNS],
    output:
        json=sweep_summary("json"),
        md=sweep_summary("md"),
        html=report(sweep_summary("html"), caption="../report/sweep.rst", category="Summary"),
    log:
        "logs/sweep_summary.log",
    script:
        "../scripts/sweep_summary.py"


rule report_front:
    input:
        summaries=[layout(run).summary("json") for run in RUNS],
        description="workflow/report/workflow.rst",
    output:
        report_front(),
    log:
        "logs/report_front.log",
    script:
        "../scripts/report_front.py"
