# The run summary over all iterations, and the sweep summary over all runs.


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
        md=report("results/{run}/summary.md", caption="../report/summary.rst", category="Summary",
                  subcategory="{run}"),
    params:
        run=lambda w: {k: run_cfg(w)[k] for k in ("run", "plant", "seed", "waveform", "optimisation")},
    log:
        "logs/{run}/summary.log",
    script:
        "../scripts/summary.py"


rule sweep_summary:
    input:
        expand("results/{run}/summary.json", run=RUNS),
    output:
        json="results/sweep_summary.json",
        md=report("results/sweep_summary.md", caption="../report/sweep.rst", category="Summary"),
    log:
        "logs/sweep_summary.log",
    script:
        "../scripts/sweep_summary.py"
