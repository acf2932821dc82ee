# The run summary over all iterations, the sweep summary over all runs, and the
# report's first page (results/report.rst: each run's final optimum), which the
# Snakefile's `report:` directive uses once it exists.


rule summary:
    input:
        features=iteration_files("results/{run}/iter{iter}/features/{sim}.h5"),
        notes=iteration_files("results/{run}/iter{iter}/records/{sim}.json", verification=True),
        metrics=per_iteration("results/{run}/iter{iter}/metrics.json"),
        boxes=per_iteration("results/{run}/iter{iter}/box.json"),
        optima=per_iteration("results/{run}/iter{iter}/optimum.json"),
        verifications=per_iteration("results/{run}/iter{iter}/verify.json"),
    output:
        json="results/{run}/summary.json",
        md="results/{run}/summary.md",
        html=report("results/{run}/summary.html", caption="../report/summary.rst", category="Summary",
                    subcategory="{run}"),
    params:
        run=lambda w: {k: run_cfg(w)[k] for k in ("run", "plant", "seed")},
        objective=objective,
    log:
        "logs/{run}/summary.log",
    script:
        "../scripts/summary.py"


rule sweep_summary:
    input:
        expand("results/{run}/summary.json", run=RUNS),
    output:
        json="results/sweep_summary.json",
        md="results/sweep_summary.md",
        html=report("results/sweep_summary.html", caption="../report/sweep.rst", category="Summary"),
    log:
        "logs/sweep_summary.log",
    script:
        "../scripts/sweep_summary.py"


rule report_front:
    input:
        summaries=expand("results/{run}/summary.json", run=RUNS),
        description="workflow/report/workflow.rst",
    output:
        "results/report.rst",
    log:
        "logs/report_front.log",
    script:
        "../scripts/report_front.py"
