# The run summary over all iterations.


rule summary:
    input:
        features=iteration_files("results/{run}/iter{iter}/features/{sim}.h5"),
        notes=iteration_files("results/{run}/iter{iter}/records/{sim}.json"),
        metrics=lambda w: [f"results/{w.run}/iter{k}/metrics.json" for k in iterations(w.run)],
    output:
        json="results/{run}/summary.json",
        md="results/{run}/summary.md",
    params:
        run=lambda w: {k: run_cfg(w)[k] for k in ("run", "plant", "seed", "waveform")},
        iterations=lambda w: iterations(w.run),
    log:
        "logs/{run}/summary.log",
    script:
        "../scripts/summary.py"
