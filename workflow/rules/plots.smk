# Figures of each run, also shown in `snakemake --report report.html`.

# The same names, in the same order, as analysis.report.plots.PLOT_NAMES (tests/workflow checks it).
PLOTS = ["cycles", "tube", "phase_error", "displacement", "box_and_optimum"]


rule plots:
    input:
        summary=L.summary("json"),
        metrics=per_iteration("metrics"),
        models=per_iteration("model"),
        features=lambda w: [layout(w.run).features(k, sim) for k in iterations(w.run) for sim in trained(w.run, k)],
        first=lambda w: layout(w.run).schedule(0, sampled_sims(run_cfg(w)["sampling"])[0]),
        optima=lambda w: [layout(w.run).schedule(k, sim) for k in iterations(w.run)
                          for sim in ["optimum"] + acquisition_sims(run_cfg(w))],
    output:
        cycles=report(L.plot("cycles"), caption="../report/cycles.rst", category="Plots",
                      subcategory="{run}"),
        tube=report(L.plot("tube"), caption="../report/tube.rst", category="Plots",
                    subcategory="{run}"),
        phase_error=report(L.plot("phase_error"), caption="../report/phase_error.rst",
                           category="Plots", subcategory="{run}"),
        displacement=report(L.plot("displacement"), caption="../report/displacement.rst",
                            category="Plots", subcategory="{run}"),
        box_and_optimum=report(L.plot("box_and_optimum"), caption="../report/box_and_optimum.rst",
                               category="Plots", subcategory="{run}"),
    params:
        full_ranges=lambda w: run_cfg(w)["waveform"]["full_ranges"],
    log:
        L.log("plots", None),
    script:
        "../scripts/plots.py"


# The crawler's pictures of its final answer (the same names as analysis.pipeline.steps.plots.CRAWLER_FIGURES),
# and an animation of its last cycle: crawler runs only (rule all asks for them).
CRAWLER_FIGURES = ["crawler_snapshots", "crawler_area_loop", "crawler_displacement", "crawler_gait"]


rule crawler_figures:
    input:
        summary=L.summary("json"),
        records=lambda w: [layout(w.run).record(k, sim) for k in iterations(w.run)
                           for sim in ["optimum"] + acquisition_sims(run_cfg(w))],
    output:
        crawler_snapshots=report(L.plot("crawler_snapshots"), caption="../report/crawler_snapshots.rst",
                                 category="Crawler", subcategory="{run}"),
        crawler_area_loop=report(L.plot("crawler_area_loop"), caption="../report/crawler_area_loop.rst",
                                 category="Crawler", subcategory="{run}"),
        crawler_displacement=report(L.plot("crawler_displacement"), caption="../report/crawler_displacement.rst",
                                    category="Crawler", subcategory="{run}"),
        crawler_gait=report(L.plot("crawler_gait"), caption="../report/crawler_gait.rst",
                            category="Crawler", subcategory="{run}"),
        crawler_animation=report(L.plot("crawler_animation", "gif"), caption="../report/crawler_animation.rst",
                                 category="Crawler", subcategory="{run}"),
    log:
        L.log("crawler_figures", None),
    script:
        "../scripts/crawler_figures.py"
