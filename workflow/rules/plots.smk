# Figures of each run, also shown in `snakemake --report report.html`.

# The same names, in the same order, as analysis.report.plots.PLOT_NAMES (tests/workflow checks it).
PLOTS = ["cycles", "tube", "phase_error", "displacement", "box_and_optimum"]


rule plots:
    input:
        summary="results/{run}/summary.json",
        metrics=per_iteration("results/{run}/iter{iter}/metrics.json"),
        models=per_iteration("results/{run}/iter{iter}/model.h5"),
        features=lambda w: [
            f"results/{w.run}/iter{k}/features/{sim}.h5"
            for k in iterations(w.run)
            for sim in sims(w.run)
            if sim.startswith("train")
        ],
        first=lambda w: f"results/{w.run}/iter0/schedules/{sims(w.run)[0]}.json",
        optima=per_iteration("results/{run}/iter{iter}/schedules/optimum.json"),
    output:
        cycles=report("results/{run}/plots/cycles.png", caption="../report/cycles.rst", category="Plots",
                      subcategory="{run}"),
        tube=report("results/{run}/plots/tube.png", caption="../report/tube.rst", category="Plots",
                    subcategory="{run}"),
        phase_error=report("results/{run}/plots/phase_error.png", caption="../report/phase_error.rst",
                           category="Plots", subcategory="{run}"),
        displacement=report("results/{run}/plots/displacement.png", caption="../report/displacement.rst",
                            category="Plots", subcategory="{run}"),
        box_and_optimum=report("results/{run}/plots/box_and_optimum.png", caption="../report/box_and_optimum.rst",
                               category="Plots", subcategory="{run}"),
    params:
        full_ranges=lambda w: run_cfg(w)["waveform"]["full_ranges"],
    log:
        "logs/{run}/plots.log",
    script:
        "../scripts/plots.py"
