# The search box of each iteration: the configured box at k = 0, then the previous box shrunk
# around the previous optimum.


rule box:
    localrule: True  # cheap: on a cluster, run it in the main Snakemake process
    input:
        unpack(previous_iteration),
    output:
        "results/{run}/iter{iter}/box.json",
    params:
        waveform=lambda w: run_cfg(w)["waveform"],
        shrink_factor=lambda w: run_cfg(w)["optimisation"]["shrink_factor"],
    log:
        "logs/{run}/iter{iter}/box.log",
    script:
        "../scripts/box.py"
